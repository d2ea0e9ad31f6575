// SPDX-License-Identifier: Apache-2.0
#pragma once
// The two ends of the plant-controller protocol as narrow ports, whatever carries them: CAN frames
// (CanPlantLink, CanControllerLink over any CanController) or DDS samples (dds_links.h). The plant's
// bus node and the controller node (hil/) are written against these, so every transport gets the same
// lockstep, real time, watchdog and rejection rules.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hehpa/io_bridge/protocol.h"

namespace hehpa::io_bridge {

class MessageGate;

/// What reached the plant since its last Poll.
struct PlantInbox {
  std::optional<emulator::ValveInputs> command;       ///< the latest valid command (voltages)
  std::optional<emulator::SpoolSetpoints> setpoints;  ///< the latest valid spool setpoints
  std::vector<std::uint32_t> ticks;
  std::vector<ControlCommand> controls;
  std::vector<FaultCommand> faults;   ///< fault commands (scenario faults with trigger: bus)
  bool controller_lost = false;       ///< the transport saw the controller go (DDS liveliness)
  std::uint64_t deadline_missed = 0;  ///< command deadlines the transport saw missed (DDS)
};

/// Named counters for summary.json ("sent", "rx_queue_overflows", ...).
using LinkCounters = std::vector<std::pair<std::string, std::uint64_t>>;

class PlantLink {
 public:
  virtual ~PlantLink() = default;
  virtual std::string name() const = 0;
  /// The sensor readings of sample `step` (a transport without cross-message order carries the step),
  /// but for the `dropped` channels (a sensor dropout): no frame or sample carrying one goes out.
  virtual void SendMeasurement(std::uint32_t step, const emulator::PlantMeasurement& y,
                               emulator::ChannelMask dropped) = 0;
  /// The reference of control sample `step`, before its sensors; false if it could not be sent (NaN),
  /// so that the Status does not announce it.
  virtual bool SendReference(std::uint32_t step, const emulator::ReferenceSample& r) = 0;
  virtual void SendStatus(const PlantStatus& status) = 0;
  virtual void SendDiagnostics(std::uint64_t overruns) = 0;
  /// Waits up to `timeout` for anything from the controller; returns what arrived.
  virtual PlantInbox Poll(std::chrono::microseconds timeout) = 0;
  /// After Control(start): true once the transport delivers the plant's samples to the controller
  /// (DDS: the readers and writers have matched; a CAN bus always does).
  virtual bool ReadyToStart() { return true; }
  /// What the transport detected that keeps the controller from being heard (incompatible QoS), for
  /// error messages; empty if nothing.
  virtual std::string Problems() const { return {}; }
  virtual const RejectionCounts& rejections() const = 0;
  virtual LinkCounters counters() const = 0;
  /// Bus faults of a scenario on this link's samples (DDS); a CAN link gets them from a faulty
  /// CanController instead (WithMessageGate), at the frame level. The gate must outlive the link.
  virtual void SetFaultGate(MessageGate* /*gate*/) {}
};

struct ControllerSample {
  PlantStatus status;
  emulator::PlantMeasurement measurement;
  /// The plant's reference for this sample, when its Status announced one and it arrived valid.
  std::optional<emulator::ReferenceSample> reference;
  bool complete = false;  ///< the readings (and the announced reference) belong to status.step and arrived valid
};

class ControllerLink {
 public:
  virtual ~ControllerLink() = default;
  virtual std::string name() const = 0;
  virtual void SendCommand(const emulator::ValveInputs& u) = 0;
  /// Spool setpoints instead of voltages, for valves with their own electronics.
  virtual void SendSetpoints(const emulator::SpoolSetpoints& s) = 0;
  virtual void SendTick(std::uint32_t step) = 0;
  virtual void SendControl(ControlCommand command) = 0;
  virtual void SendFaultCommand(const FaultCommand& command) = 0;
  /// Waits up to `timeout`; returns the samples the plant closed since the last call, oldest first.
  virtual std::vector<ControllerSample> Poll(std::chrono::microseconds timeout) = 0;
  /// The transport saw the plant go (DDS liveliness); a CAN bus cannot tell.
  virtual bool peer_lost() const { return false; }
  /// A controller that stays up, before the plant's next run: the plant restarts its sequence
  /// counters, so this side forgets the last run's (and any half-received sample).
  virtual void ResetForNextRun() {}
  virtual const RejectionCounts& rejections() const = 0;
  virtual LinkCounters counters() const = 0;
  /// Round trip: MarkRoundTrip() just before sending a command; the time to the next sensor reading.
  virtual void MarkRoundTrip() = 0;
  virtual std::optional<double> TakeRoundTripUs() = 0;
};

/// The protocol in CAN frames over a CanController (which it starts).
class CanPlantLink final : public PlantLink {
 public:
  /// `fd_packing`: sensors and reference in one CAN FD frame each (--can-fd).
  explicit CanPlantLink(CanController& can, bool fd_packing = false) : can_(can), endpoint_(can, fd_packing) {}
  std::string name() const override { return "can:" + can_.name(); }
  void SendMeasurement(std::uint32_t /*step*/, const emulator::PlantMeasurement& y,
                       emulator::ChannelMask dropped) override {
    endpoint_.SendMeasurement(y, dropped);
  }
  bool SendReference(std::uint32_t /*step*/, const emulator::ReferenceSample& r) override {
    return endpoint_.SendReference(r);
  }
  void SendStatus(const PlantStatus& status) override { endpoint_.SendStatus(status); }
  void SendDiagnostics(std::uint64_t overruns) override { endpoint_.SendDiagnostics(overruns); }
  PlantInbox Poll(std::chrono::microseconds timeout) override;
  const RejectionCounts& rejections() const override { return endpoint_.rejections(); }
  LinkCounters counters() const override;

 private:
  CanController& can_;
  PlantBusEndpoint endpoint_;
};

class CanControllerLink final : public ControllerLink {
 public:
  explicit CanControllerLink(CanController& can, bool fd_packing = false) : can_(can), endpoint_(can, fd_packing) {}
  std::string name() const override { return "can:" + can_.name(); }
  void SendCommand(const emulator::ValveInputs& u) override { endpoint_.SendCommand(u); }
  void SendSetpoints(const emulator::SpoolSetpoints& s) override { endpoint_.SendSetpoints(s); }
  void SendTick(std::uint32_t step) override { endpoint_.SendTick(step); }
  void SendControl(ControlCommand command) override { endpoint_.SendControl(command); }
  void SendFaultCommand(const FaultCommand& command) override { endpoint_.SendFaultCommand(command); }
  std::vector<ControllerSample> Poll(std::chrono::microseconds timeout) override;
  void ResetForNextRun() override { endpoint_.ResetForNextRun(); }
  const RejectionCounts& rejections() const override { return endpoint_.rejections(); }
  LinkCounters counters() const override;
  void MarkRoundTrip() override { endpoint_.MarkRoundTrip(); }
  std::optional<double> TakeRoundTripUs() override { return endpoint_.TakeRoundTripUs(); }

 private:
  CanController& can_;
  ControllerBusEndpoint endpoint_;
};

/// Several plant links at once: the first carries the controller (commands are taken from it only),
/// the others are for monitoring (they receive everything the plant sends; what they receive is
/// drained and ignored).
class PlantLinkGroup final : public PlantLink {
 public:
  explicit PlantLinkGroup(std::vector<PlantLink*> links) : links_(std::move(links)) {}
  std::string name() const override;
  void SendMeasurement(std::uint32_t step, const emulator::PlantMeasurement& y,
                       emulator::ChannelMask dropped) override {
    for (PlantLink* l : links_) l->SendMeasurement(step, y, dropped);
  }
  /// Announced in the Status if the controller's link sent it.
  bool SendReference(std::uint32_t step, const emulator::ReferenceSample& r) override {
    bool sent = true;
    for (std::size_t i = 0; i < links_.size(); ++i) {
      const bool ok = links_[i]->SendReference(step, r);
      if (i == 0) sent = ok;
    }
    return sent;
  }
  void SendStatus(const PlantStatus& status) override {
    for (PlantLink* l : links_) l->SendStatus(status);
  }
  void SendDiagnostics(std::uint64_t overruns) override {
    for (PlantLink* l : links_) l->SendDiagnostics(overruns);
  }
  PlantInbox Poll(std::chrono::microseconds timeout) override;
  bool ReadyToStart() override { return links_.front()->ReadyToStart(); }
  void SetFaultGate(MessageGate* gate) override { links_.front()->SetFaultGate(gate); }
  std::string Problems() const override { return links_.front()->Problems(); }
  const RejectionCounts& rejections() const override { return links_.front()->rejections(); }
  LinkCounters counters() const override;

 private:
  std::vector<PlantLink*> links_;
};

}  // namespace hehpa::io_bridge
