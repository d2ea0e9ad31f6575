// SPDX-License-Identifier: Apache-2.0
#pragma once
// SUNDIALS CVODE (BDF, Newton, dense direct linear solver, analytic Jacobian, per-state absolute
// tolerances) integrating the plant model from one I/O step boundary to the next. The solver is
// created once and kept across steps; the valve inputs are held over each step and the disturbance
// force is evaluated inside the integration. A discontinuity (a fault onset, a parameter change) is
// handled the way SUNDIALS' examples do: stop exactly at the boundary, then Reinitialize there.

#include <memory>
#include <string>

#include "hehpa/emulator/plant_model.h"

namespace hehpa::emulator {

/// A force on the piston as a function of time [N]; enters eq. 1 as Phi_D. Must be smooth within a
/// step; a jump is a discontinuity and needs PlantIntegrator::Reinitialize at the step boundary.
class ExternalForce {
 public:
  virtual ~ExternalForce() = default;
  virtual double ForceAt(double t) const = 0;
};

/// CVODE's counters since construction (summed over reinitializations).
struct SolverStatistics {
  long steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long linear_solver_setups = 0;
  long nonlinear_iterations = 0;
  long error_test_failures = 0;
  long nonlinear_convergence_failures = 0;
  long reinitializations = 0;

  SolverStatistics& operator+=(const SolverStatistics& other);
};

/// Outcome of one AdvanceTo. `flag` is CVODE's return flag: >= 0 success, < 0 failure.
struct AdvanceStatus {
  int flag = 0;
  double t = 0;               ///< time the solver reached [s]
  double last_step_size = 0;  ///< last internal step size attempted [s]
  std::string message;        ///< CVODE's message, on failure
  bool ok() const { return flag >= 0; }
  std::string FlagName() const;
};

class PlantIntegrator {
 public:
  /// Throws SolverSetupError if SUNDIALS cannot be set up. `disturbance` may be null (Phi_D = 0); it
  /// must outlive the integrator.
  PlantIntegrator(const PlantParameters& plant, const SolverParameters& solver, double t0, const PlantState& x0,
                  const ExternalForce* disturbance);
  ~PlantIntegrator();
  PlantIntegrator(const PlantIntegrator&) = delete;
  PlantIntegrator& operator=(const PlantIntegrator&) = delete;

  /// Integrates from time() to t_next (> time()) with `valves` held, landing exactly on t_next.
  AdvanceStatus AdvanceTo(double t_next, const ValveInputs& valves);

  /// Restarts CVODE at (t, x), discarding its history: the step after a discontinuity.
  void Reinitialize(double t, const PlantState& x);

  /// New plant parameters from time() on; reinitializes the solver at time().
  void SetPlantParameters(const PlantParameters& plant);

  double time() const;
  const PlantState& state() const;
  const PlantModel& model() const;
  SolverStatistics statistics() const;

  struct Impl;  // opaque; public only so the CVODE callbacks can name it

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hehpa::emulator
