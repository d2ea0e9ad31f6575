// SPDX-License-Identifier: Apache-2.0
#pragma once
// One run of the plant from t = 0 (the HIL step loop). The plant integrates at its step; the I/O
// cycle (sensors sampled, frames exchanged, commands applied) is a whole number of steps, the step
// by default. At each step t_k:
//
//   1. the fault binding moves the scenario to step k (plant parameters, forces, bus-fault rules);
//   2. at an I/O instant the plant's state is measured, the sensor bank reads it, the injector applies
//      the sensor faults (a dropped channel holds its last delivered reading and is flagged in the
//      cycle's mask), and the ValveSource (the in-process controller, a recorded schedule, or the
//      plant's bus node, which publishes the cycle's sensors and takes the command from the bus)
//      chooses the inputs held over the cycle; between I/O instants readings and inputs are held;
//   3. every TraceSink receives the row (one per plant step); fault commands the source received
//      reach the binding;
//   4. with valve electronics, the valves' spool loops turn the held setpoints into the step's voltages
//      (every plant step, on the valves' own transducers: the true spool states);
//   5. the runtime integrates the step. In real time the deadlines are the I/O instants: what the
//      plant computes between two of them is seen by nobody before the next, so the steps of a cycle
//      run back to back and the pacer holds the I/O exchange to the wall clock.
//
// See docs/architecture.md for the three data paths through it.

#include <csignal>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/emulator/channels.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/io_bridge/protocol.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa::hil {

using controller_ref::ControllerTargets;
using emulator::PlantMeasurement;
using emulator::ValveInputs;

inline constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Targets of a run without a controller: every field NaN, written as "nan".
ControllerTargets NoTargets();

/// Something that happened during a run, for summary.json and the log (watchdog trips, resets, ...).
struct SessionEvent {
  double t = 0;
  std::int64_t step = 0;
  std::string what;
};

/// One trace row: the state at t_k and the inputs applied from t_k on.
struct TraceRow {
  std::int64_t k = 0;
  double t = 0;
  emulator::PlantState x = emulator::PlantState::Zero();
  emulator::PlantOutputs outputs;
  emulator::PlantMeasurement measurement;  ///< what the sensors delivered at t_k (the truth when they are ideal)
  emulator::ValveInputs valves;
  double Phi_D = 0;
  emulator::ReferenceSample reference;
  ControllerTargets targets;
  std::uint64_t faults = 0;  ///< bit i: the scenario's fault i acts over this step
};

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void Append(const TraceRow& row) = 0;
};

/// What a valve source sees of I/O cycle k.
struct StepInput {
  std::int64_t k = 0;  ///< the I/O cycle (the plant's step, when the cycle is one step)
  double t = 0;
  const emulator::PlantMeasurement* measurement =
      nullptr;                        ///< the delivered readings (dropped channels hold their last)
  emulator::ChannelMask dropped = 0;  ///< channels that delivered nothing this step
  std::uint64_t active_faults = 0;    ///< bit i: the scenario's fault i acts
  bool bus_faults_active = false;     ///< some bus-fault rule acts
  const emulator::ReferenceSample* reference = nullptr;
  std::uint64_t overruns = 0;     ///< real-time deadlines missed so far
  bool accuracy_warning = false;  ///< a plant step since the last cycle exceeded solver.accuracy_limit
  bool corner_crossed = false;    ///< a plant step since the last cycle crossed a model corner
};

/// The inputs a source chose, and the controller's internal targets (NoTargets() if it has none).
struct StepOutput {
  emulator::ValveInputs valves;  ///< the voltages, unless the valves close their own spool loops
  ControllerTargets targets = NoTargets();
  /// With valve electronics (SessionConfig::valve_electronics): the spool setpoints the valves track.
  emulator::SpoolSetpoints setpoints = {};
  /// With valve electronics: the valves' electronics are off (the safe state), both voltages zero.
  bool de_energised = false;
};

/// The session's side of a run, as a valve source sees it: the log, an early stop, and the fault
/// commands it received (they start or stop the scenario's bus-triggered faults from the next step).
class RunContext {
 public:
  /// An event of I/O cycle k (logged at its plant step).
  void Log(std::int64_t k, double t, std::string what) { events_.push_back({t, k * io_steps_, std::move(what)}); }
  /// Ends the run after this cycle; the first reason stands (and is logged).
  void Stop(std::int64_t k, double t, const std::string& reason);
  void ReceivedFaultCommand(const io_bridge::FaultCommand& command) { fault_commands_.push_back(command); }
  const std::string& stop_reason() const { return stop_reason_; }
  /// A SIGINT or SIGTERM asked the run to end (SessionConfig::interrupt): a source waiting on its
  /// peer stops waiting; the run ends at this cycle.
  bool interrupted() const { return interrupt_ != nullptr && *interrupt_ != 0; }

 private:
  friend class SessionLoop;
  const volatile std::sig_atomic_t* interrupt_ = nullptr;
  std::vector<SessionEvent> events_;
  std::vector<io_bridge::FaultCommand> fault_commands_;
  std::string stop_reason_;
  std::int64_t io_steps_ = 1;
};

/// What a source counts of its peer, for the live view: a bus node's rejected frames and watchdog
/// trips; nothing for an in-process controller.
struct SourceCounters {
  bool on_bus = false;
  io_bridge::RejectionCounts rejections;
  std::uint64_t watchdog_trips = 0;
};

/// Chooses the valve inputs at each I/O cycle.
class ValveSource {
 public:
  virtual ~ValveSource() = default;
  /// Before step 0 (the bus node waits for the controller's start here). Throws SetupError to abort.
  virtual void BeforeRun(RunContext& /*context*/) {}
  virtual StepOutput Step(const StepInput& step, RunContext& context) = 0;
  /// After the last step (`overruns`: the run's missed deadlines).
  virtual void AfterRun(std::int64_t /*last_step*/, std::uint64_t /*overruns*/, RunContext& /*context*/) {}
  virtual SourceCounters Counters() const { return {}; }
};

/// The reference controller in-process, sampled every T_s (a whole number of I/O cycles) and held in
/// between; with `outer_loops_only`, for valves with their own electronics, it gives spool setpoints.
class ControllerSource final : public ValveSource {
 public:
  /// `io_ns`: the I/O cycle. Throws ConfigError if T_s is not a whole multiple of it.
  ControllerSource(controller_ref::ControllerKind kind, const ParameterSet& parameters, std::int64_t io_ns,
                   bool outer_loops_only = false);
  StepOutput Step(const StepInput& step, RunContext& context) override;

 private:
  controller_ref::ReferenceController controller_;
  std::int64_t steps_per_sample_;
  bool outer_loops_only_;
  controller_ref::ControllerOutput held_;
};

/// Recorded inputs replayed open loop (zero inputs when the schedule is empty).
class ScheduleSource final : public ValveSource {
 public:
  explicit ScheduleSource(const profiles::ValveInputSchedule* schedule) : schedule_(schedule) {}
  StepOutput Step(const StepInput& step, RunContext& context) override;

 private:
  const profiles::ValveInputSchedule* schedule_;
};

/// Wraps another source with what the bus does to values (`sim --bus-quantization`): the measurement
/// and reference it sees and the command it returns pass through the codec's scaling and saturation,
/// as for a controller on the bus that tracks the plant's Reference (hehpa-ctrl --reference bus).
class QuantizingSource final : public ValveSource {
 public:
  explicit QuantizingSource(ValveSource& inner) : inner_(inner) {}
  StepOutput Step(const StepInput& step, RunContext& context) override;

 private:
  ValveSource& inner_;
  io_bridge::BusQuantizer quantizer_;
};

enum class OverrunPolicy {
  kHalt,  ///< a late plant is a wrong plant: end the run at the first missed deadline
  kWarn,  ///< count it, report it, carry on
};

class ScenarioBinding;
class LiveTap;

struct SessionConfig {
  std::int64_t step_ns = 100'000;  ///< the plant's integration step
  std::int64_t io_steps = 1;       ///< plant steps per I/O cycle (`--io-us` / `--step-us`)
  double duration_s = 0.1;
  bool disturbance = true;
  bool realtime = false;     ///< pace the steps by the wall clock
  std::int64_t spin_ns = 0;  ///< realtime: spin this long before each deadline instead of sleeping
  int cpu = -1;              ///< realtime: pin the plant's thread to this CPU (-1: wherever the kernel puts it)
  /// The valves close their own spool position loops at the plant's step (controller_ref's
  /// ValveElectronics on the true spool states): the source gives setpoints, not voltages.
  bool valve_electronics = false;
  OverrunPolicy on_overrun = OverrunPolicy::kHalt;
  ScenarioBinding* faults = nullptr;  ///< a fault scenario bound to this run, if any (must outlive it)
  /// A live view (`--live`), if any (must outlive the run): samples of the cycles it shows, and the
  /// fault commands its clients send, which reach the binding as a bus FaultCommand would.
  LiveTap* live = nullptr;
  /// Set to a signal's number by its handler (apps' SIGINT/SIGTERM): the run ends at the next I/O
  /// instant, the source's AfterRun still runs (a bus node sends Status(stopped)), the rows up to it
  /// are kept. Null: not interruptible.
  const volatile std::sig_atomic_t* interrupt = nullptr;
  double step_s() const { return emulator::StepSeconds(step_ns); }
  std::int64_t io_ns() const { return step_ns * io_steps; }
};

struct SessionResult {
  bool solver_failed = false;
  emulator::AdvanceStatus failure;  ///< when solver_failed
  emulator::SolverStatistics solver;
  std::int64_t rows = 0;
  double wall_time_s = 0;
  bool overrun_halted = false;  ///< realtime with OverrunPolicy::kHalt missed a deadline
  std::string stop_reason;      ///< the source ended the run early, or a signal did
  int interrupted_by = 0;       ///< the signal (SessionConfig::interrupt) that ended the run, 0: none
  std::optional<emulator::RealtimePacer::Statistics> realtime;
  std::optional<emulator::RealtimeEnvironment> realtime_environment;
  std::vector<SessionEvent> events;
};

/// Runs from t = 0, as fast as possible or paced by the wall clock. Throws ConfigError unless the
/// duration is a whole number of I/O cycles, SetupError before the first step; a solver failure, a halting overrun or
/// the source's stop ends the run and is reported in the result (the rows up to it have reached every sink).
SessionResult RunSession(const ParameterSet& parameters, const SessionConfig& config,
                         const profiles::AccelerationProfile& profile, ValveSource& source,
                         const std::vector<TraceSink*>& sinks);

}  // namespace hehpa::hil
