// SPDX-License-Identifier: Apache-2.0
#pragma once
// The HEHPA protocol on DDS topics (Cyclone DDS, C API), behind the PlantLink and ControllerLink
// ports that the CAN transport also implements. Types: io_bridge/hehpa.idl through idlc.
//
// Topics (default name / with ros2_names), one per IDL struct:
//   hehpa/reference    rt/hehpa/reference    Reference_     plant -> controller, every control period
//   hehpa/sensors      rt/hehpa/sensors      Sensors_       plant -> controller, every step
//   hehpa/status       rt/hehpa/status       Status_        plant -> controller, every step
//   hehpa/diagnostics  rt/hehpa/diagnostics  Diagnostics_   plant -> controller, every 10 ms
//   hehpa/valve_command ...                  ValveCommand_  controller -> plant, every sample
//   hehpa/valve_setpoint                     ValveSetpoint_ instead, with valve electronics (same QoS)
//   hehpa/tick, hehpa/control                Tick_, Control_  controller -> plant
// Type names are hehpa::<Name> (hehpa::Sensors), or with ros2_names hehpa::msg::dds_::<Name>_, the
// names rmw_cyclonedds gives the ROS 2 message hehpa/msg/<Name>.
//
// QoS, and why:
//   Sensors_       best effort, keep last 1 in realtime: a late reading is worthless, the newest one
//                  replaces it, and nothing waits on a retransmission. Reliable in lockstep, where
//                  the controller must see every sample (virtual time waits anyway), with a history
//                  of kLockstepDepth so that a monitor that falls behind still sees every sample.
//   Reference_     as Sensors_ (it belongs to the same sample).
//   Status_        reliable (the run state must arrive): keep last 1 in realtime, kLockstepDepth in
//                  lockstep, as Sensors_. The controller's reader keeps kLockstepDepth either way (it
//                  reads before it knows the mode) and in realtime acts on the newest sample only.
//   Diagnostics_   reliable, keep last 1: only the newest counts matter.
//   ValveCommand_  reliable, keep last 1. In realtime the plant's reader requests a deadline of the
//                  watchdog period (the controller's writer offers its sample period); a missed
//                  deadline trips the command watchdog. Liveliness automatic: the plant requests a
//                  lease of lease_s, the controller offers half; when the lease of every command
//                  writer lapses (a controller killed or hung) the plant goes to its safe state.
//   Tick_, Control_  reliable, keep last 16: events, none may be lost.
//   Status_ carries the same liveliness the other way, so a controller sees a lost plant.
//   Durability is volatile throughout: a late joiner starts from the next sample.
//
// What the transport adds to the protocol: values are quantized to the bus schema's resolution and
// range before they are written (the same numbers as on CAN: lockstep over DDS reproduces
// `sim --bus-quantization`); every sample is validated on receipt (a repeated counter, a value that
// is not finite or outside the schema's min..max, an unknown enum: rejected and counted, never
// applied); a Sensors_ sample (and the Reference_ when the Status_ announces one) is paired with the
// Status_ of its step; in lockstep a Tick is held
// back (up to kTickHoldMs) until the command sent before it has arrived, since DDS does not order
// samples of different topics. Run DDS participants only under the loopback configuration (the
// default) or inside a private network namespace.

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hehpa/io_bridge/message_gate.h"
#include "hehpa/io_bridge/dds_options.h"
#include "hehpa/io_bridge/links.h"

namespace hehpa::io_bridge {

inline constexpr int kTickHoldMs = 50;
/// The same for sample 0, whose command comes right after the endpoints matched (a slow machine has
/// been seen to take more than 50 ms there).
inline constexpr int kFirstTickHoldMs = 1000;
/// How long the plant waits, once the rest has matched, for a Reference_ reader before it starts
/// without one (a controller that does not subscribe the reference).
inline constexpr int kReferenceGraceMs = 1000;
inline constexpr int kLockstepDepth = 256;
inline constexpr int kStatusHoldMs = 5;  ///< how long a Status waits for its Sensors_ sample
/// The same in lockstep, where the plant waits for the answer: long enough for any scheduling delay
/// of a loaded machine (a sanitizer build, a shared CI runner), so the sample is complete at any speed;
/// it only elapses when the sample was lost (a bus fault).
inline constexpr int kLockstepStatusHoldMs = 250;

class DdsEntities;

/// Puts these links into RegisteredDdsTransport(): programs linked with the DDS transport call it
/// first thing in main.
void RegisterDdsTransport();

class DdsPlantLink final : public PlantLink {
 public:
  /// `command_deadline_s`: the deadline requested of ValveCommand_ in realtime (the watchdog period).
  /// Throws TransportError when DDS cannot be set up.
  DdsPlantLink(const DdsOptions& options, RunMode mode, double command_deadline_s);
  ~DdsPlantLink() override;
  std::string name() const override;
  void SendMeasurement(std::uint32_t step, const emulator::PlantMeasurement& y, emulator::ChannelMask dropped) override;
  bool SendReference(std::uint32_t step, const emulator::ReferenceSample& r) override;
  void SendStatus(const PlantStatus& status) override;
  void SendDiagnostics(std::uint64_t overruns) override;
  PlantInbox Poll(std::chrono::microseconds timeout) override;
  bool ReadyToStart() override;
  std::string Problems() const override;
  const RejectionCounts& rejections() const override { return rejections_; }
  LinkCounters counters() const override;
  void SetFaultGate(MessageGate* gate) override { gate_ = gate; }

 private:
  void Take(PlantInbox& inbox);
  template <class T>
  void Emit(MessageClass kind, std::int32_t writer, const T& sample);  // writer: a dds_entity_t
  MessageGate* gate_ = nullptr;
  std::optional<emulator::ValveInputs> gated_command_;       ///< a command the fault gate let through
  std::optional<emulator::SpoolSetpoints> gated_setpoints_;  ///< the same, with valve electronics
  DdsOptions options_;
  RunMode mode_;
  BusQuantizer quantizer_;
  std::unique_ptr<DdsEntities> dds_;
  RejectionCounts rejections_;
  std::uint32_t sensors_counter_ = 0, reference_counter_ = 0, status_counter_ = 0, diagnostics_counter_ = 0;
  std::optional<std::uint32_t> last_command_counter_, last_tick_counter_, last_control_counter_,
      last_fault_command_counter_;
  bool fresh_command_ = false;  ///< a command arrived since the last tick was released
  std::vector<std::pair<std::uint32_t, std::chrono::steady_clock::time_point>> held_ticks_;
  bool controller_alive_ = false;
  std::optional<std::chrono::steady_clock::time_point> core_matched_since_;  ///< ReadyToStart's grace
  struct Counts {
    std::uint64_t written = 0, write_failures = 0, unsent_not_finite = 0, received = 0, skipped_counters = 0,
                  deadline_missed = 0, liveliness_lost = 0, incompatible_qos = 0, ticks_held = 0;
  } counts_;
  std::string incompatible_policy_;
};

class DdsControllerLink final : public ControllerLink {
 public:
  /// `step_ns`: the plant's I/O step, the period the command writer offers in realtime.
  DdsControllerLink(const DdsOptions& options, std::int64_t step_ns);
  ~DdsControllerLink() override;
  std::string name() const override;
  void SendCommand(const emulator::ValveInputs& u) override;
  /// ValveSetpoint_ when the options say valve_electronics, else throws TransportError (and SendCommand
  /// the other way round): a DDS link carries one contract.
  void SendSetpoints(const emulator::SpoolSetpoints& s) override;
  void SendTick(std::uint32_t step) override;
  void SendControl(ControlCommand command) override;
  void SendFaultCommand(const FaultCommand& command) override;
  std::vector<ControllerSample> Poll(std::chrono::microseconds timeout) override;
  bool peer_lost() const override { return plant_lost_; }
  const RejectionCounts& rejections() const override { return rejections_; }
  void MarkRoundTrip() override { round_trip_.Mark(); }
  std::optional<double> TakeRoundTripUs() override { return round_trip_.TakeUs(); }
  LinkCounters counters() const override;

 private:
  void CreateModeEntities(RunMode mode);
  bool Ready();
  void Take();
  void Emit(std::vector<ControllerSample>& out);

  DdsOptions options_;
  std::int64_t step_ns_;
  BusQuantizer quantizer_;
  std::unique_ptr<DdsEntities> dds_;
  std::optional<RunMode> mode_;
  RejectionCounts rejections_;
  std::uint32_t command_counter_ = 0, tick_counter_ = 0, control_counter_ = 0, fault_command_counter_ = 0;
  std::optional<std::uint32_t> last_status_counter_, last_sensors_counter_, last_reference_counter_;
  struct PendingStatus {
    PlantStatus status;
    std::chrono::steady_clock::time_point since;
  };
  std::vector<PendingStatus> pending_;
  std::map<std::uint32_t, emulator::PlantMeasurement> readings_;   ///< the newest valid readings, by step
  std::map<std::uint32_t, emulator::ReferenceSample> references_;  ///< the valid references, by step
  emulator::PlantMeasurement last_reading_;                        ///< what an incomplete sample carries
  RoundTripTimer round_trip_;
  bool plant_alive_ = false, plant_lost_ = false;
  std::uint64_t unsent_not_finite_ = 0, skipped_counters_ = 0;
};

/// Writes controller-side samples exactly as given: no quantization, no checks, the caller's
/// counter. For tests of the plant's receive checks and for injecting bus faults.
class DdsRawControllerWriter {
 public:
  explicit DdsRawControllerWriter(const DdsOptions& options);
  ~DdsRawControllerWriter();
  DdsRawControllerWriter(const DdsRawControllerWriter&) = delete;
  DdsRawControllerWriter& operator=(const DdsRawControllerWriter&) = delete;
  /// True once every writer has matched a plant's reader.
  bool Matched() const;
  void WriteCommand(std::uint32_t counter, double u_s, double u_PC);
  void WriteTick(std::uint32_t counter, std::uint32_t step);
  void WriteControl(std::uint32_t counter, std::uint8_t command);

 private:
  std::unique_ptr<DdsEntities> dds_;
};

}  // namespace hehpa::io_bridge
