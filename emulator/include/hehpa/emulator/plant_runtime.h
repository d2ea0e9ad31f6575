// SPDX-License-Identifier: Apache-2.0
#pragma once
// The deterministic fixed-step runtime around the plant: time advances in I/O steps t_k = k * step,
// the valve inputs set before Step() are held over [t_k, t_k+1), and the forces acting as Phi_D are
// evaluated inside the integration. Transports set inputs and read the state through it; faults
// change parameters or add forces at a step boundary, where the solver is reinitialized.

#include <cstdint>
#include <memory>
#include <vector>

#include "hehpa/emulator/plant_integrator.h"
#include "hehpa/emulator/step_clock.h"

namespace hehpa::emulator {

/// Phi_D as the sum of every force source (scenario disturbance, fault pulses, ...).
class ForceSum final : public ExternalForce {
 public:
  void Add(std::shared_ptr<const ExternalForce> force) { forces_.push_back(std::move(force)); }
  double ForceAt(double t) const override {
    double total = 0;
    for (const auto& force : forces_) total += force->ForceAt(t);
    return total;
  }

 private:
  std::vector<std::shared_ptr<const ExternalForce>> forces_;
};

class PlantRuntime {
 public:
  /// The step is a whole number of nanoseconds, so t_k = k * step is exact and correctly rounded to
  /// seconds. Throws ConfigError for a step that is not positive, SolverSetupError from CVODE.
  PlantRuntime(const PlantParameters& plant, const SolverParameters& solver, std::int64_t step_ns,
               const PlantState& x0);

  std::int64_t step_ns() const { return step_ns_; }
  double step_s() const { return StepSeconds(step_ns_); }
  std::int64_t step_index() const { return step_index_; }
  /// t_k [s], computed from the index so it never drifts.
  double time() const { return TimeOfStep(step_index_); }
  double TimeOfStep(std::int64_t k) const { return emulator::TimeOfStep(k, step_ns_); }
  const PlantState& state() const { return integrator_.state(); }
  const PlantModel& model() const { return integrator_.model(); }

  /// Valve voltages applied from t_k on (held until changed).
  void SetValveInputs(const ValveInputs& valves) { valves_ = valves; }

  /// Adds a force to Phi_D from t_k on. The solver is reinitialized at t_k.
  void AddForce(std::shared_ptr<const ExternalForce> force);
  /// Replaces the plant parameters from t_k on. The solver is reinitialized at t_k.
  void SetPlantParameters(const PlantParameters& plant) { integrator_.SetPlantParameters(plant); }

  /// Restarts the solver at t_k: a force source changed discontinuously at this step boundary.
  void Reinitialize();

  /// Phi_D(t) [N].
  double DisturbanceForceAt(double t) const { return forces_.ForceAt(t); }
  /// Derived outputs at t_k with the current inputs.
  PlantOutputs Outputs() const;

  /// Integrates [t_k, t_k+1]. On failure the index stays at k and the state is CVODE's last
  /// successful internal step.
  AdvanceStatus Step();

  SolverStatistics solver_statistics() const { return integrator_.statistics(); }

 private:
  std::int64_t step_ns_;
  std::int64_t step_index_ = 0;
  ValveInputs valves_;
  ForceSum forces_;
  PlantIntegrator integrator_;
};

}  // namespace hehpa::emulator
