#pragma once
// One run of the plant from t = 0: at each I/O step t_k the state is measured, a ValveDriver (the
// in-process controller, a recorded schedule; later a bus) chooses the inputs held over
// [t_k, t_k+1), every TraceSink receives the row, and the runtime integrates the step.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/emulator/sensors.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/io_bridge/protocol.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa {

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
  PlantState x = PlantState::Zero();
  PlantOutputs outputs;
  PlantMeasurement measurement;  ///< what the sensors report at t_k (the truth when they are ideal)
  ValveInputs valves;
  double Phi_D = 0;
  ReferenceSample reference;
  ControllerTargets targets;
  std::uint64_t faults = 0;  ///< bit i: the scenario's fault i acts over this step
};

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void Append(const TraceRow& row) = 0;
};

/// Chooses the valve inputs at each I/O step.
class ValveDriver {
 public:
  virtual ~ValveDriver() = default;
  /// Before step 0 (a bus driver waits for the controller's start here). Throws SetupError to abort.
  virtual void BeforeRun() {}
  /// Called at t_k; returns the inputs to hold from t_k on and sets `targets` (NoTargets() if none).
  virtual ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement,
                            const ReferenceSample& reference, ControllerTargets& targets) = 0;
  /// Non-empty once the driver wants the run to end (a stop message, a lost controller): the reason.
  virtual std::string stop_reason() const { return {}; }
  /// Events since the last call.
  virtual std::vector<SessionEvent> TakeEvents() { return {}; }
  /// Before Drive, with a scenario: the faults acting at this step (bit i: fault i) and the sensor
  /// channels that deliver nothing (bit i: kSensorChannelNames[i]; `measurement` holds their last
  /// delivered value, and a bus driver sends no frame carrying them).
  virtual void SetFaultState(std::uint64_t /*active_faults*/, std::uint32_t /*dropped_channels*/) {}
  /// FaultCommands received since the last call (a bus driver); the session starts or stops the
  /// scenario's bus-triggered faults with them from the next step.
  virtual std::vector<bus::FaultCommand> TakeFaultCommands() { return {}; }
  /// Step k missed its real-time deadline (a bus driver flags it in Status and counts it).
  virtual void NoteOverrun(std::int64_t /*k*/) {}
  /// After the last step.
  virtual void AfterRun(std::int64_t /*last_step*/) {}
};

/// The reference controller in-process, sampled every T_s (a whole number of I/O steps) and held in
/// between.
class InProcessControllerDriver final : public ValveDriver {
 public:
  /// Throws ConfigError if T_s is not a whole multiple of step_s.
  InProcessControllerDriver(ControllerKind kind, const ParameterSet& parameters, std::int64_t step_ns);
  ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement, const ReferenceSample& reference,
                    ControllerTargets& targets) override;

 private:
  ReferenceController controller_;
  std::int64_t steps_per_sample_;
  ControllerOutput held_;
};

/// Recorded inputs replayed open loop (or zero inputs when the schedule is empty).
class ScheduleDriver final : public ValveDriver {
 public:
  explicit ScheduleDriver(std::shared_ptr<const ValveInputSchedule> schedule) : schedule_(std::move(schedule)) {}
  ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement, const ReferenceSample& reference,
                    ControllerTargets& targets) override;

 private:
  std::shared_ptr<const ValveInputSchedule> schedule_;
};

/// Wraps another driver with what the bus does to values (`sim --bus-quantization`): the measurement
/// it sees and the command it returns pass through the codec's scaling and saturation.
class BusQuantizingDriver final : public ValveDriver {
 public:
  explicit BusQuantizingDriver(ValveDriver& inner) : inner_(inner) {}
  ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement, const ReferenceSample& reference,
                    ControllerTargets& targets) override {
    return quantizer_.Command(inner_.Drive(k, t, quantizer_.Measurement(measurement), reference, targets));
  }

 private:
  ValveDriver& inner_;
  bus::BusQuantizer quantizer_;
};

enum class OverrunPolicy {
  kHalt,  ///< a late plant is a wrong plant: end the run at the first missed deadline
  kWarn,  ///< count it, report it, carry on
};

struct SessionConfig {
  std::int64_t step_ns = 100'000;
  double duration_s = 0.1;
  bool disturbance = true;
  bool realtime = false;  ///< pace the steps by the wall clock
  std::int64_t spin_ns = 0;  ///< realtime: spin this long before each deadline instead of sleeping
  OverrunPolicy on_overrun = OverrunPolicy::kHalt;
  const faults::Scenario* scenario = nullptr;  ///< faults to inject, if any (must outlive the run)
  double step_s() const { return static_cast<double>(step_ns) / 1e9; }
};

struct SessionResult {
  bool solver_failed = false;
  AdvanceStatus failure;  ///< when solver_failed
  SolverStatistics solver;
  std::int64_t rows = 0;
  double wall_time_s = 0;
  bool overrun_halted = false;  ///< realtime with OverrunPolicy::kHalt missed a deadline
  std::string stop_reason;      ///< the driver ended the run early
  std::optional<RealtimePacer::Statistics> realtime;
  std::optional<RealtimeEnvironment> realtime_environment;
  std::vector<SessionEvent> events;
};

/// Number of I/O steps in `duration_s`; throws ConfigError unless it is a whole number of steps.
std::int64_t StepCount(double duration_s, std::int64_t step_ns);

/// Runs from t = 0, as fast as possible or paced by the wall clock. Throws SetupError before the
/// first step; a solver failure, a halting overrun or the driver's stop ends the run and is reported
/// in the result (the rows up to it have reached every sink).
SessionResult RunSession(const ParameterSet& parameters, const SessionConfig& config,
                         const AccelerationProfile& profile, ValveDriver& driver,
                         const std::vector<TraceSink*>& sinks);

}  // namespace hehpa
