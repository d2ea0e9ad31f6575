#pragma once
// One run of the plant from t = 0: at each I/O step t_k the state is measured, a ValveDriver (the
// in-process controller, a recorded schedule; later a bus) chooses the inputs held over
// [t_k, t_k+1), every TraceSink receives the row, and the runtime integrates the step.

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa {

inline constexpr double kNoValue = std::numeric_limits<double>::quiet_NaN();

/// Targets of a run without a controller: every field NaN, written as "nan".
ControllerTargets NoTargets();

/// One trace row: the state at t_k and the inputs applied from t_k on.
struct TraceRow {
  std::int64_t k = 0;
  double t = 0;
  PlantState x = PlantState::Zero();
  PlantOutputs outputs;
  ValveInputs valves;
  double Phi_D = 0;
  ReferenceSample reference;
  ControllerTargets targets;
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
  /// Called at t_k; returns the inputs to hold from t_k on and sets `targets` (NoTargets() if none).
  virtual ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement,
                            const ReferenceSample& reference, ControllerTargets& targets) = 0;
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

struct SessionConfig {
  std::int64_t step_ns = 100'000;
  double duration_s = 0.1;
  bool disturbance = true;
  double step_s() const { return static_cast<double>(step_ns) / 1e9; }
};

struct SessionResult {
  bool solver_failed = false;
  AdvanceStatus failure;  ///< when solver_failed
  SolverStatistics solver;
  std::int64_t rows = 0;
  double wall_time_s = 0;
};

/// Number of I/O steps in `duration_s`; throws ConfigError unless it is a whole number of steps.
std::int64_t StepCount(double duration_s, std::int64_t step_ns);

/// Runs as fast as possible. Throws SetupError before the first step; a solver failure ends the run
/// and is reported in the result (the rows up to it have reached every sink).
SessionResult RunSession(const ParameterSet& parameters, const SessionConfig& config,
                         const AccelerationProfile& profile, ValveDriver& driver,
                         const std::vector<TraceSink*>& sinks);

}  // namespace hehpa
