// SPDX-License-Identifier: Apache-2.0
#pragma once
// The HEHPA protocol over any CanController, both ends of it:
//   plant -> controller: every control period the Reference messages (the profile's targets), then
//                        the sensor messages of step k, then Status(step = k) closing the sample
//                        (with CAN FD packing the reference and the sensors in one frame each);
//                        Diagnostics (rejection counters) every 10 ms.
//   controller -> plant: ValveCommand (applied from the plant's next step boundary, or in lockstep
//                        from t_k), or ValveSetpoint instead for valves with their own electronics,
//                        Tick(step = k) in lockstep, Control (start, stop, reset) on events.
// Each signal's scaling comes from the bus schema; which field of the plant's data types a signal
// carries is the one table in protocol.cpp.

#include <chrono>
#include <cstdint>
#include <optional>
#include <vector>

#include "hehpa/emulator/channels.h"
#include "hehpa/emulator/signals.h"
#include "hehpa/io_bridge/bus_schema.h"
#include "hehpa/io_bridge/can_bus.h"
#include "hehpa/io_bridge/codec.h"

namespace hehpa::io_bridge {

inline constexpr const char* kPlantNode = "HEHPA_Plant";
inline constexpr const char* kControllerNode = "HEHPA_Controller";

enum class RunMode : int { kFree = 0, kRealtime = 1, kLockstep = 2 };
enum class PlantRunState : int { kWaiting = 0, kRunning = 1, kSafe = 2, kStopped = 3 };
enum class ControlCommand : int { kStart = 1, kStop = 2, kReset = 3 };

/// FaultCommand: start or stop fault `fault` of the plant's scenario (a fault with trigger: bus).
struct FaultCommand {
  int fault = 0;
  bool start = true;
  bool operator==(const FaultCommand&) const = default;
};

struct PlantStatus {
  std::uint32_t step = 0;
  RunMode mode = RunMode::kFree;
  PlantRunState state = PlantRunState::kWaiting;
  bool watchdog_tripped = false;
  bool overrun = false;
  bool fault_active = false;
  bool reference_sent = false;    ///< the sample's Reference went out before its sensors
  bool accuracy_warning = false;  ///< a plant step since the last sample exceeded solver.accuracy_limit
  bool corner_crossed = false;    ///< a plant step since the last sample crossed a model corner
};

/// Round-trip measurement of a controller: Mark() just before sending a command, Arrived() on each
/// valid sensor reading; Take() gives the time between the mark and the first arrival after it [us].
class RoundTripTimer {
 public:
  void Mark() {
    start_ = std::chrono::steady_clock::now();
    end_.reset();
  }
  void Arrived() {
    if (start_ && !end_) end_ = std::chrono::steady_clock::now();
  }
  std::optional<double> TakeUs() {
    if (!start_ || !end_) return std::nullopt;
    const double us = std::chrono::duration<double, std::micro>(*end_ - *start_).count();
    start_.reset();
    end_.reset();
    return us;
  }

 private:
  std::optional<std::chrono::steady_clock::time_point> start_, end_;
};

/// What the bus does to values: the codec's scaling and saturation of every sensor and command
/// signal. `sim --bus-quantization` applies it in-process.
class BusQuantizer {
 public:
  explicit BusQuantizer(const BusSchema& schema = BusSchema::Builtin());
  emulator::PlantMeasurement Measurement(const emulator::PlantMeasurement& y) const;
  emulator::ValveInputs Command(const emulator::ValveInputs& u) const;
  emulator::ReferenceSample Reference(const emulator::ReferenceSample& r) const;
  emulator::SpoolSetpoints Setpoints(const emulator::SpoolSetpoints& s) const;

 private:
  std::vector<std::pair<const SignalSpec*, double emulator::SpoolSetpoints::*>> setpoints_;
  std::vector<std::pair<const SignalSpec*, double emulator::PlantMeasurement::*>> sensors_;
  std::vector<std::pair<const SignalSpec*, double emulator::ReferenceSample::*>> reference_;
  std::vector<std::pair<const SignalSpec*, double emulator::ValveInputs::*>> commands_;
};

/// The plant's end: sends sensors, status and diagnostics; receives and validates commands, ticks and
/// control messages (frames from the controller's node only).
class PlantBusEndpoint {
 public:
  /// With `fd_packing` the sensors and the reference go out in the schema's CAN FD frames (SensorsFd,
  /// ReferenceFd: one frame each) instead of the classic ones.
  explicit PlantBusEndpoint(CanController& can, bool fd_packing = false,
                            const BusSchema& schema = BusSchema::Builtin());

  /// The sensor messages of one sample, but those carrying a `dropped` channel (a sensor dropout). A
  /// value that cannot be encoded (NaN) leaves its frame unsent too.
  void SendMeasurement(const emulator::PlantMeasurement& y, emulator::ChannelMask dropped = 0);
  /// The Reference messages of the coming control sample; false (nothing sent) if a target is NaN.
  bool SendReference(const emulator::ReferenceSample& r);
  void SendStatus(const PlantStatus& status);
  void SendDiagnostics(std::uint64_t overruns);

  struct Received {
    std::optional<emulator::ValveInputs> command;       ///< the latest valid ValveCommand
    std::optional<emulator::SpoolSetpoints> setpoints;  ///< the latest valid ValveSetpoint
    std::vector<std::uint32_t> ticks;
    std::vector<ControlCommand> controls;
    std::vector<FaultCommand> faults;
  };
  /// What has been handled since the last call (frames arrive through the controller's Poll).
  Received Take();

  const RejectionCounts& rejections() const { return validator_.rejections(); }
  std::uint64_t unsent_frames() const { return unsent_; }
  std::uint64_t send_drops() const { return send_drops_; }

 private:
  void OnFrame(const CanFrame& frame);
  void Send(MessageSender& sender, CanFrame& frame);

  CanController& can_;
  FrameValidator validator_;
  struct SensorMessage {
    MessageSender sender;
    std::vector<std::pair<int, double emulator::PlantMeasurement::*>> fields;
    emulator::ChannelMask channels = 0;  ///< the channels it carries
  };
  std::vector<SensorMessage> sensors_;
  struct ReferenceMessage {
    MessageSender sender;
    std::vector<std::pair<int, double emulator::ReferenceSample::*>> fields;
  };
  std::vector<ReferenceMessage> references_;
  MessageSender status_, diagnostics_;
  const MessageSpec &command_, &setpoint_, &tick_, &control_, &fault_command_;
  Received received_;
  std::uint64_t unsent_ = 0;
  std::uint64_t send_drops_ = 0;
};

/// The controller's end: assembles samples from the sensor messages and the closing Status; sends
/// commands, ticks and control messages (frames from the plant's node only).
class ControllerBusEndpoint {
 public:
  /// `fd_packing`: the plant sends the CAN FD frames (its --can-fd).
  explicit ControllerBusEndpoint(CanController& can, bool fd_packing = false,
                                 const BusSchema& schema = BusSchema::Builtin());

  /// A command that cannot be encoded (NaN) is not sent: the plant's watchdog sees it missing.
  void SendCommand(const emulator::ValveInputs& u);
  /// The same for valves with their own electronics.
  void SendSetpoints(const emulator::SpoolSetpoints& s);
  void SendTick(std::uint32_t step);
  void SendControl(ControlCommand command);
  void SendFaultCommand(const FaultCommand& command);

  struct Sample {
    PlantStatus status;
    emulator::PlantMeasurement measurement;
    /// The sample's reference, when the Status announced one and all its messages arrived valid.
    std::optional<emulator::ReferenceSample> reference;
    bool complete = false;  ///< every sensor message (and the announced reference) arrived valid
  };
  /// Samples closed by a Status frame since the last call, oldest first.
  std::vector<Sample> TakeSamples();
  /// Before the next run of a plant that restarted: its counters begin anew, no sample is half-read.
  void ResetForNextRun();

  const RejectionCounts& rejections() const { return validator_.rejections(); }
  std::uint64_t send_drops() const { return send_drops_; }
  std::uint64_t unsent_frames() const { return unsent_; }

  /// Round-trip measurement: the time from MarkRoundTrip() (call it just before sending the command)
  /// to the handling of the next valid sensor frame [us], once that frame has arrived.
  void MarkRoundTrip() { round_trip_.Mark(); }
  std::optional<double> TakeRoundTripUs() { return round_trip_.TakeUs(); }

 private:
  void OnFrame(const CanFrame& frame);
  void Send(MessageSender& sender, CanFrame& frame);
  template <class T, class Table>
  void SendValues(MessageSender& sender, const T& values, const Table& table);

  CanController& can_;
  FrameValidator validator_;
  RoundTripTimer round_trip_;
  struct SensorMessage {
    const MessageSpec* spec;
    std::vector<std::pair<int, double emulator::PlantMeasurement::*>> fields;
  };
  std::vector<SensorMessage> sensors_;
  struct ReferenceMessage {
    const MessageSpec* spec;
    std::vector<std::pair<int, double emulator::ReferenceSample::*>> fields;
  };
  std::vector<ReferenceMessage> references_;
  const MessageSpec& status_;
  MessageSender command_, setpoint_, tick_, control_, fault_command_;
  emulator::PlantMeasurement current_;
  emulator::ReferenceSample current_reference_;
  std::uint32_t received_mask_ = 0;
  std::uint32_t reference_mask_ = 0;
  std::vector<Sample> samples_;
  std::uint64_t send_drops_ = 0;
  std::uint64_t unsent_ = 0;
};

}  // namespace hehpa::io_bridge
