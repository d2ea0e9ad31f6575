// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/plant_integrator.h"

#include <cmath>
#include <cstdlib>
#include <string>

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "eigen_dense_solver.h"
#include "fast_serial_vector.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "rosenbrock_w.h"

namespace hehpa::emulator {

struct PlantIntegrator::Impl {
  explicit Impl(const PlantParameters& parameters) : model(parameters) {}
  PlantModel model;
  SolverParameters solver;
  const ExternalForce* disturbance = nullptr;
  ValveInputs held_valves;
  double t = 0;
  PlantState x;
  std::string last_message;
  PlantJacobian saved_jacobian = PlantJacobian::Zero();  // for the Eigen linear system
  // CVODE's counters restart with each (re)initialization, the linear solver's only at the first CVode
  // call after it: sum the finished lives, and count the current one once it has stepped.
  SolverStatistics totals_before_reinit;
  bool life_has_stepped = false;

  // ros34pw2: the method, its per-state error scale, and its counters (no SUNDIALS objects).
  detail::Ros34pw2 rosenbrock;
  PlantState absolute_tolerance = PlantState::Zero();
  SolverStatistics fixed_step;

  SUNContext context = nullptr;
  N_Vector y = nullptr;
  N_Vector abstol = nullptr;
  SUNMatrix jacobian = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  void* cvode = nullptr;

  ~Impl() {
    if (cvode != nullptr) CVodeFree(&cvode);
    if (linear_solver != nullptr) SUNLinSolFree(linear_solver);
    if (jacobian != nullptr) SUNMatDestroy(jacobian);
    if (abstol != nullptr) N_VDestroy(abstol);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);
  }

  double DisturbanceAt(double time) const { return disturbance ? disturbance->ForceAt(time) : 0.0; }

  SolverStatistics CurrentLifeStatistics() const {
    SolverStatistics s;
    CVodeGetNumSteps(cvode, &s.steps);
    CVodeGetNumRhsEvals(cvode, &s.rhs_evaluations);
    CVodeGetNumJacEvals(cvode, &s.jacobian_evaluations);
    CVodeGetNumLinSolvSetups(cvode, &s.linear_solver_setups);
    CVodeGetNumNonlinSolvIters(cvode, &s.nonlinear_iterations);
    CVodeGetNumErrTestFails(cvode, &s.error_test_failures);
    CVodeGetNumNonlinSolvConvFails(cvode, &s.nonlinear_convergence_failures);
    return s;
  }

  AdvanceStatus AdvanceCvode(double t_next);
  AdvanceStatus AdvanceFixedStep(double t_next);
  void Count(const AdvanceStatus& status);
};

namespace {

// Right-hand side for CVODE: 0 success, > 0 recoverable (CVODE retries with a smaller step),
// < 0 fatal.
int PlantRhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  const auto& impl = *static_cast<const PlantIntegrator::Impl*>(user_data);
  const Eigen::Map<const PlantState> x(N_VGetArrayPointer(y));
  if (!x.allFinite()) return 1;
  PlantInputs inputs{impl.held_valves, impl.DisturbanceAt(t)};
  if (!std::isfinite(inputs.Phi_D)) return -1;  // a broken force source: no step size fixes it
  Eigen::Map<PlantState> dxdt(N_VGetArrayPointer(ydot));
  dxdt = impl.model.Derivatives(t, x, inputs);
  return dxdt.allFinite() ? 0 : 1;
}

int PlantJacobianFn(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jacobian, void* user_data, N_Vector /*tmp1*/,
                    N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
  const auto& impl = *static_cast<const PlantIntegrator::Impl*>(user_data);
  const Eigen::Map<const PlantState> x(N_VGetArrayPointer(y));
  PlantInputs inputs{impl.held_valves, impl.DisturbanceAt(t)};
  Eigen::Map<PlantJacobian> J(SUNDenseMatrix_Data(jacobian));  // column-major, like SUNDIALS dense
  J = impl.model.Jacobian(t, x, inputs);
  return J.allFinite() ? 0 : 1;
}

// A = I - gamma J for the Eigen linear solver; J is the analytic Jacobian, re-evaluated when CVODE
// says the saved one is stale (jok false: first step after a (re)init, convergence trouble, age).
int PlantLinearSystem(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix A, sunbooleantype jok, sunbooleantype* jcur,
                      sunrealtype gamma, void* user_data, N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) {
  auto& impl = *static_cast<PlantIntegrator::Impl*>(user_data);
  if (!jok) {
    const Eigen::Map<const PlantState> x(N_VGetArrayPointer(y));
    impl.saved_jacobian = impl.model.Jacobian(t, x, PlantInputs{impl.held_valves, impl.DisturbanceAt(t)});
    if (!impl.saved_jacobian.allFinite()) return 1;
  }
  *jcur = jok ? SUNFALSE : SUNTRUE;
  detail::EigenMatrixData(A) = PlantJacobian::Identity() - gamma * impl.saved_jacobian;
  return 0;
}

// CVODE reports failures through this instead of printing to stderr; AdvanceTo returns the text.
void CaptureCvodeError(int /*error_code*/, const char* module, const char* function, char* message, void* user_data) {
  auto& impl = *static_cast<PlantIntegrator::Impl*>(user_data);
  impl.last_message = std::string(module) + "::" + function + ": " + message;
}

std::string CvodeFlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'd by SUNDIALS
  std::string result = name ? name : "unknown CVODE flag";
  free(name);
  return result;
}

void Check(int flag, const char* call, const PlantIntegrator::Impl& impl) {
  if (flag < 0) {
    throw SolverSetupError(std::string(call) + " failed with " + CvodeFlagName(flag) +
                           (impl.last_message.empty() ? "" : ": " + impl.last_message));
  }
}

void CheckAllocation(const void* pointer, const char* call) {
  if (pointer == nullptr) throw SolverSetupError(std::string(call) + " returned no memory");
}

}  // namespace

std::string AdvanceStatus::FlagName() const {
  return flag == kFixedStepNotFinite ? "ROS34PW2_NOT_FINITE" : CvodeFlagName(flag);
}

SolverStatistics& SolverStatistics::operator+=(const SolverStatistics& other) {
  steps += other.steps;
  rhs_evaluations += other.rhs_evaluations;
  jacobian_evaluations += other.jacobian_evaluations;
  linear_solver_setups += other.linear_solver_setups;
  nonlinear_iterations += other.nonlinear_iterations;
  error_test_failures += other.error_test_failures;
  nonlinear_convergence_failures += other.nonlinear_convergence_failures;
  reinitializations += other.reinitializations;
  accuracy.warnings += other.accuracy.warnings;
  if (other.accuracy.worst_estimate > accuracy.worst_estimate) {
    accuracy.worst_estimate = other.accuracy.worst_estimate;
    accuracy.worst_estimate_t = other.accuracy.worst_estimate_t;
    accuracy.worst_state = other.accuracy.worst_state;
  }
  accuracy.spool_zero_crossings += other.accuracy.spool_zero_crossings;
  accuracy.spool_stroke_limits += other.accuracy.spool_stroke_limits;
  accuracy.piston_reversals += other.accuracy.piston_reversals;
  return *this;
}

PlantIntegrator::PlantIntegrator(const PlantParameters& plant, const SolverParameters& solver, double t0,
                                 const PlantState& x0, const ExternalForce* disturbance)
    : impl_(std::make_unique<Impl>(plant)) {
  Impl& s = *impl_;
  s.solver = solver;
  s.disturbance = disturbance;
  s.t = t0;
  s.x = x0;
  s.absolute_tolerance << solver.abstol_x_P, solver.abstol_v_P, solver.abstol_x_SV, solver.abstol_dx_SV,
      solver.abstol_p_B, solver.abstol_p_S, solver.abstol_x_PC, solver.abstol_dx_PC;
  if (solver.method == IntegrationMethod::kRos34pw2) {
    if (solver.substeps < 1) {
      throw SolverSetupError("solver.substeps = " + std::to_string(solver.substeps) + " must be at least 1");
    }
    return;  // no SUNDIALS objects
  }

  if (SUNContext_Create(nullptr, &s.context) != 0) throw SolverSetupError("SUNContext_Create failed");
  s.y = detail::NewFastSerialVector(kStateSize, s.context);  // CVODE clones its work vectors from y
  CheckAllocation(s.y, "NewFastSerialVector");
  Eigen::Map<PlantState>(N_VGetArrayPointer(s.y)) = x0;
  s.abstol = N_VNew_Serial(kStateSize, s.context);
  CheckAllocation(s.abstol, "N_VNew_Serial");
  double* atol = N_VGetArrayPointer(s.abstol);
  atol[kPistonPosition] = solver.abstol_x_P;
  atol[kPistonVelocity] = solver.abstol_v_P;
  atol[kServoSpoolPosition] = solver.abstol_x_SV;
  atol[kServoSpoolVelocity] = solver.abstol_dx_SV;
  atol[kBrakeChamberPressure] = solver.abstol_p_B;
  atol[kSupplyPressure] = solver.abstol_p_S;
  atol[kPressureControlSpoolPosition] = solver.abstol_x_PC;
  atol[kPressureControlSpoolVelocity] = solver.abstol_dx_PC;

  s.cvode = CVodeCreate(CV_BDF, s.context);
  CheckAllocation(s.cvode, "CVodeCreate");
  Check(CVodeSetErrHandlerFn(s.cvode, CaptureCvodeError, &s), "CVodeSetErrHandlerFn", s);
  Check(CVodeInit(s.cvode, PlantRhs, t0, s.y), "CVodeInit", s);
  Check(CVodeSetUserData(s.cvode, &s), "CVodeSetUserData", s);
  Check(CVodeSVtolerances(s.cvode, solver.reltol, s.abstol), "CVodeSVtolerances", s);
  if (solver.linear_solver == LinearSolverKind::kEigenDense) {
    s.jacobian = detail::NewEigenMatrix(s.context);
    CheckAllocation(s.jacobian, "NewEigenMatrix");
    s.linear_solver = detail::NewEigenLuSolver(s.context);
    CheckAllocation(s.linear_solver, "NewEigenLuSolver");
    Check(CVodeSetLinearSolver(s.cvode, s.linear_solver, s.jacobian), "CVodeSetLinearSolver", s);
    Check(CVodeSetLinSysFn(s.cvode, PlantLinearSystem), "CVodeSetLinSysFn", s);
  } else {
    s.jacobian = SUNDenseMatrix(kStateSize, kStateSize, s.context);
    CheckAllocation(s.jacobian, "SUNDenseMatrix");
    s.linear_solver = SUNLinSol_Dense(s.y, s.jacobian, s.context);
    CheckAllocation(s.linear_solver, "SUNLinSol_Dense");
    Check(CVodeSetLinearSolver(s.cvode, s.linear_solver, s.jacobian), "CVodeSetLinearSolver", s);
    Check(CVodeSetJacFn(s.cvode, PlantJacobianFn), "CVodeSetJacFn", s);
  }
  Check(CVodeSetMaxNumSteps(s.cvode, solver.max_internal_steps), "CVodeSetMaxNumSteps", s);
  Check(CVodeSetMaxOrd(s.cvode, solver.max_order), "CVodeSetMaxOrd", s);
}

PlantIntegrator::~PlantIntegrator() = default;

AdvanceStatus PlantIntegrator::AdvanceTo(double t_next, const ValveInputs& valves) {
  Impl& s = *impl_;
  if (!(t_next > s.t)) {
    AdvanceStatus status;
    status.t = s.t;
    status.flag = CV_ILL_INPUT;
    status.message = "AdvanceTo: t_next must be after the current time";
    return status;
  }
  const bool cvode = s.solver.method == IntegrationMethod::kCvode;
  // CVODE: a changed input makes the right-hand side jump: restart there (stop time, then reinit, as
  // for any discontinuity), so no BDF history straddles the jump.
  const bool inputs_changed = valves.u_s != s.held_valves.u_s || valves.u_PC != s.held_valves.u_PC;
  if (cvode && s.solver.restart_on_input_change && inputs_changed && s.life_has_stepped) Reinitialize(s.t, s.x);
  s.held_valves = valves;
  AdvanceStatus status = cvode ? s.AdvanceCvode(t_next) : s.AdvanceFixedStep(t_next);
  if (status.ok()) s.Count(status);
  return status;
}

AdvanceStatus PlantIntegrator::Impl::AdvanceCvode(double t_next) {
  AdvanceStatus status;
  last_message.clear();
  life_has_stepped = true;
  double t_reached = t;
  int flag = CVodeSetStopTime(cvode, t_next);
  if (flag >= 0) flag = CVode(cvode, t_next, y, &t_reached, CV_NORMAL);
  status.flag = flag;
  CVodeGetLastStep(cvode, &status.last_step_size);
  if (flag < 0) {
    // CVODE leaves y at the last successful internal step; keep that as the state.
    CVodeGetCurrentTime(cvode, &t_reached);
    status.message = last_message;
  } else {
    t_reached = t_next;  // CV_TSTOP_RETURN lands on t_next exactly
  }
  const PlantState reached = Eigen::Map<const PlantState>(N_VGetArrayPointer(y));
  if (flag >= 0) status.corners = detail::CornersCrossed(model.parameters(), x, reached);
  t = t_reached;
  x = reached;
  status.t = t;
  return status;
}

AdvanceStatus PlantIntegrator::Impl::AdvanceFixedStep(double t_next) {
  AdvanceStatus status;
  const PlantState weights = (absolute_tolerance + solver.reltol * x.cwiseAbs()).cwiseInverse();
  const detail::FixedStepResult step =
      rosenbrock.Advance(model, disturbance, held_valves, t, t_next - t, solver.substeps, weights, x);
  status.last_step_size = (t_next - t) / solver.substeps;
  fixed_step.steps += solver.substeps;
  fixed_step.rhs_evaluations += static_cast<long>(detail::Ros34pw2::kStages) * solver.substeps;
  ++fixed_step.jacobian_evaluations;
  ++fixed_step.linear_solver_setups;
  if (!step.finite) {
    status.flag = kFixedStepNotFinite;
    status.t = t;
    status.message = "ros34pw2: the state after the step from t = " + FormatNumber(t) +
                     " s is not finite (a force or the right-hand side gave nan or inf); the state stays at the "
                     "step's start";
    return status;
  }
  if (step.error_estimate > fixed_step.accuracy.worst_estimate) {
    fixed_step.accuracy.worst_estimate = step.error_estimate;
    fixed_step.accuracy.worst_estimate_t = t;
    fixed_step.accuracy.worst_state = step.worst_state;
  }
  t = t_next;
  status.t = t;
  status.error_estimate = step.error_estimate;
  status.corners = step.corners;
  status.accuracy_warning = step.error_estimate > solver.accuracy_limit;
  return status;
}

// The monitor's counts, for either method (CVODE has no estimate: only the corners count).
void PlantIntegrator::Impl::Count(const AdvanceStatus& status) {
  AccuracyStatistics& a = fixed_step.accuracy;
  a.warnings += status.accuracy_warning ? 1 : 0;
  a.spool_zero_crossings += (status.corners & kSpoolZeroCrossing) != 0 ? 1 : 0;
  a.spool_stroke_limits += (status.corners & kSpoolStrokeLimit) != 0 ? 1 : 0;
  a.piston_reversals += (status.corners & kPistonReversal) != 0 ? 1 : 0;
}

void PlantIntegrator::Reinitialize(double t, const PlantState& x) {
  Impl& s = *impl_;
  if (s.solver.method == IntegrationMethod::kRos34pw2) {  // a one-step method: nothing to restart
    ++s.fixed_step.reinitializations;
    s.t = t;
    s.x = x;
    return;
  }
  if (s.life_has_stepped) s.totals_before_reinit += s.CurrentLifeStatistics();
  s.life_has_stepped = false;
  ++s.totals_before_reinit.reinitializations;
  s.t = t;
  s.x = x;
  Eigen::Map<PlantState>(N_VGetArrayPointer(s.y)) = x;
  Check(CVodeReInit(s.cvode, t, s.y), "CVodeReInit", s);
}

void PlantIntegrator::SetPlantParameters(const PlantParameters& plant) {
  impl_->model = PlantModel(plant);
  Reinitialize(impl_->t, impl_->x);
}

double PlantIntegrator::time() const { return impl_->t; }
const PlantState& PlantIntegrator::state() const { return impl_->x; }
const PlantModel& PlantIntegrator::model() const { return impl_->model; }

SolverStatistics PlantIntegrator::statistics() const {
  SolverStatistics s =
      impl_->solver.method == IntegrationMethod::kRos34pw2 ? impl_->fixed_step : impl_->totals_before_reinit;
  s.method = impl_->solver.method;
  if (s.method == IntegrationMethod::kRos34pw2) {
    s.substeps = impl_->solver.substeps;
    s.accuracy_limit = impl_->solver.accuracy_limit;
    return s;
  }
  s.accuracy = impl_->fixed_step.accuracy;
  if (impl_->life_has_stepped) s += impl_->CurrentLifeStatistics();
  return s;
}

}  // namespace hehpa::emulator
