// SPDX-License-Identifier: Apache-2.0
#pragma once
// The plant integrated from one plant step boundary to the next, the valve inputs held over each step
// and the disturbance force evaluated inside it. Two methods (solver.method):
//  - ros34pw2 (default): a fixed-step Rosenbrock-W method (rosenbrock_w.h) with a fixed number of
//    substeps, the analytic Jacobian and W^-1 once per step: the same work every step, a bounded cost
//    for real time and campaigns. Its embedded error estimate is the accuracy monitor; a one-step
//    method carries no history, so a discontinuity at a step boundary needs nothing.
//  - cvode: SUNDIALS CVODE (BDF, Newton, dense direct linear solver, analytic Jacobian, per-state
//    absolute tolerances), created once and kept across steps: the offline reference. A discontinuity
//    (a fault onset, a parameter change) is handled the way SUNDIALS' examples do: stop exactly at the
//    boundary, then Reinitialize there.
// docs/solver.md has the accuracy, the cost and what a fixed step does at the model's corners.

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

/// Non-smooth corners of the model crossed within a plant step: the error estimate under-reads a step
/// that straddles one (docs/solver.md).
enum CornerEvent : unsigned {
  kSpoolZeroCrossing = 1u << 0,  ///< x_SV or x_PC changed sign: the orifice flow switched sides
  kSpoolStrokeLimit = 1u << 1,   ///< |x_SV| or |x_PC| crossed its metering stroke: a flow saturated
  kPistonReversal = 1u << 2,     ///< v_P changed sign: the stick-slip band |v_P| < v_eps
};

/// The fixed-step method's accuracy monitor since construction (all zero with cvode).
struct AccuracyStatistics {
  long warnings = 0;              ///< plant steps whose estimate exceeded solver.accuracy_limit
  double worst_estimate = 0;      ///< the largest estimate [tolerances]
  double worst_estimate_t = 0;    ///< the start of its step [s]
  int worst_state = 0;            ///< its state (StateIndex)
  long spool_zero_crossings = 0;  ///< plant steps with kSpoolZeroCrossing
  long spool_stroke_limits = 0;   ///< plant steps with kSpoolStrokeLimit
  long piston_reversals = 0;      ///< plant steps with kPistonReversal
};

/// The integrator's counters since construction (CVODE's summed over reinitializations). With
/// ros34pw2 a step is a substep, a linear solver setup the inversion of W.
struct SolverStatistics {
  IntegrationMethod method = IntegrationMethod::kRos34pw2;  ///< whose counters these are
  int substeps = 0;                                         ///< ros34pw2: substeps per plant step
  double accuracy_limit = 0;                                ///< ros34pw2: solver.accuracy_limit
  long steps = 0;
  long rhs_evaluations = 0;
  long jacobian_evaluations = 0;
  long linear_solver_setups = 0;
  long nonlinear_iterations = 0;
  long error_test_failures = 0;
  long nonlinear_convergence_failures = 0;
  long reinitializations = 0;
  AccuracyStatistics accuracy;

  SolverStatistics& operator+=(const SolverStatistics& other);
};

/// AdvanceStatus::flag of a ros34pw2 step whose state came out non-finite (a force or right-hand
/// side gave nan or inf); the state stays at the step's start.
inline constexpr int kFixedStepNotFinite = -1000;

/// Outcome of one AdvanceTo. `flag` is >= 0 on success, < 0 on failure: CVODE's return flags, or
/// kFixedStepNotFinite.
struct AdvanceStatus {
  int flag = 0;
  double t = 0;                   ///< time the solver reached [s]
  double last_step_size = 0;      ///< last internal step size attempted [s]
  std::string message;            ///< the solver's message, on failure
  double error_estimate = 0;      ///< ros34pw2: this step's error estimate [tolerances] (0 with cvode)
  bool accuracy_warning = false;  ///< the estimate exceeded solver.accuracy_limit
  unsigned corners = 0;           ///< CornerEvent bits crossed in this step
  bool ok() const { return flag >= 0; }
  std::string FlagName() const;
};

class PlantIntegrator {
 public:
  /// Throws SolverSetupError if the method cannot be set up. `disturbance` may be null (Phi_D = 0); it
  /// must outlive the integrator.
  PlantIntegrator(const PlantParameters& plant, const SolverParameters& solver, double t0, const PlantState& x0,
                  const ExternalForce* disturbance);
  ~PlantIntegrator();
  PlantIntegrator(const PlantIntegrator&) = delete;
  PlantIntegrator& operator=(const PlantIntegrator&) = delete;

  /// Integrates from time() to t_next (> time()) with `valves` held, landing exactly on t_next.
  AdvanceStatus AdvanceTo(double t_next, const ValveInputs& valves);

  /// Restarts at (t, x), discarding CVODE's history: the step after a discontinuity.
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
