// SPDX-License-Identifier: Apache-2.0
// The CVODE integrator and the fixed-step runtime: accuracy against an independent tight solution,
// exact step landing, stiff corners, discontinuities, and failure reporting.
#include <gtest/gtest.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <limits>

#include "hehpa/hil/session.h"
#include "hehpa/emulator/plant_runtime.h"
#include "test_support.h"

namespace hehpa {
namespace {

// Records what a session applied and reached, so the same inputs can be replayed elsewhere.
struct Recorder final : TraceSink {
  std::vector<double> t;
  std::vector<ValveInputs> valves;
  std::vector<PlantState> states;
  void Append(const TraceRow& row) override {
    t.push_back(row.t);
    valves.push_back(row.valves);
    states.push_back(row.x);
  }
};

Recorder RecordClosedLoopRun(const ParameterSet& set) {
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  ControllerSource controller(ControllerKind::kFtsmc, set, config.step_ns);
  SinusoidProfile profile(set.scenario);
  Recorder recorder;
  const SessionResult result = RunSession(set, config, profile, controller, {&recorder});
  EXPECT_FALSE(result.solver_failed);
  return recorder;
}

// The reference: ARKODE's explicit Fehlberg 7(8) pair at 1e-12, reset at every step boundary (one-step
// methods carry no history across the input jump), on the same model, inputs and disturbance.
struct ErkReference {
  PlantModel model;
  ValveInputs valves;
  TrapezoidDisturbance disturbance;
  static int Rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* data) {
    auto& self = *static_cast<ErkReference*>(data);
    const Eigen::Map<const PlantState> x(N_VGetArrayPointer(y));
    Eigen::Map<PlantState>(N_VGetArrayPointer(ydot)) =
        self.model.Derivatives(t, x, PlantInputs{self.valves, self.disturbance.ForceAt(t)});
    return 0;
  }
};

std::vector<PlantState> ReplayWithErk(const ParameterSet& set, const Recorder& recorded) {
  SUNContext context = nullptr;
  EXPECT_EQ(SUNContext_Create(nullptr, &context), 0);
  ErkReference reference{PlantModel(set.plant), {}, TrapezoidDisturbance(set.scenario)};
  N_Vector y = N_VNew_Serial(kStateSize, context);
  Eigen::Map<PlantState>(N_VGetArrayPointer(y)) = recorded.states.front();
  void* erk = ERKStepCreate(ErkReference::Rhs, 0.0, y, context);
  EXPECT_NE(erk, nullptr);
  N_Vector abstol = N_VNew_Serial(kStateSize, context);
  Eigen::Map<PlantState>(N_VGetArrayPointer(abstol)) =
      (PlantState() << 1e-12, 1e-12, 1e-15, 1e-12, 1e-5, 1e-5, 1e-15, 1e-12).finished();
  EXPECT_EQ(ERKStepSVtolerances(erk, 1e-12, abstol), 0);
  EXPECT_EQ(ERKStepSetTableNum(erk, ARKODE_FEHLBERG_13_7_8), 0);
  EXPECT_EQ(ERKStepSetUserData(erk, &reference), 0);
  EXPECT_EQ(ERKStepSetMaxNumSteps(erk, 1'000'000), 0);
  std::vector<PlantState> states = {recorded.states.front()};
  for (std::size_t k = 0; k + 1 < recorded.t.size(); ++k) {
    reference.valves = recorded.valves[k];
    EXPECT_EQ(ERKStepReset(erk, recorded.t[k], y), 0);
    EXPECT_EQ(ERKStepSetStopTime(erk, recorded.t[k + 1]), 0);
    double t = 0;
    EXPECT_GE(ERKStepEvolve(erk, recorded.t[k + 1], y, &t, ARK_NORMAL), 0);
    states.emplace_back(Eigen::Map<const PlantState>(N_VGetArrayPointer(y)));
  }
  ERKStepFree(&erk);
  N_VDestroy(abstol);
  N_VDestroy(y);
  SUNContext_Free(&context);
  return states;
}

// Replays recorded inputs through the product's runtime (CVODE) with `set`'s solver settings.
std::vector<PlantState> ReplayWithRuntime(const ParameterSet& set, const Recorder& recorded) {
  PlantRuntime runtime(set.plant, set.solver, 100'000, recorded.states.front());
  runtime.AddForce(std::make_shared<TrapezoidDisturbance>(set.scenario));
  std::vector<PlantState> states = {runtime.state()};
  for (std::size_t k = 0; k + 1 < recorded.t.size(); ++k) {
    runtime.SetValveInputs(recorded.valves[k]);
    const AdvanceStatus status = runtime.Step();
    EXPECT_TRUE(status.ok()) << status.FlagName() << " " << status.message;
    states.push_back(runtime.state());
  }
  return states;
}

// max over rows of |a - b|, per state, divided by the state's largest magnitude over the run.
PlantState WorstRelativeError(const std::vector<PlantState>& a, const std::vector<PlantState>& b) {
  PlantState worst = PlantState::Zero(), scale = PlantState::Zero();
  for (const PlantState& x : b) scale = scale.cwiseMax(x.cwiseAbs());
  for (std::size_t k = 0; k < a.size(); ++k) worst = worst.cwiseMax((a[k] - b[k]).cwiseAbs().cwiseQuotient(scale));
  return worst;
}

TEST(IntegratorTest, DefaultTolerancesTrackAnIndependentTightSolution) {
  // The inputs of a closed-loop sine run with the disturbance, replayed open loop (no feedback hides
  // integration error). Bound: every state within 1e-3 of its range over the run, the accuracy the
  // default tolerances are chosen for (params/hehpa_reference.json, solver.reltol).
  const ParameterSet set = ReferenceParameters();
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> tight = ReplayWithErk(set, recorded);
  const std::vector<PlantState> product = ReplayWithRuntime(set, recorded);
  ASSERT_EQ(tight.size(), 1001u);
  const PlantState error = WorstRelativeError(product, tight);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(error[i], 1e-3) << kStateNames[i];
  // The same run with tight CVODE tolerances agrees with the reference far better: the error above is
  // the tolerance's, not the formulation's.
  ParameterSet tight_cvode = set;
  tight_cvode.solver.reltol = 1e-10;
  tight_cvode.solver.abstol_x_P = tight_cvode.solver.abstol_v_P = 1e-12;
  tight_cvode.solver.abstol_x_SV = tight_cvode.solver.abstol_x_PC = 1e-15;
  tight_cvode.solver.abstol_dx_SV = tight_cvode.solver.abstol_dx_PC = 1e-12;
  tight_cvode.solver.abstol_p_B = tight_cvode.solver.abstol_p_S = 1e-4;
  tight_cvode.solver.max_internal_steps = 100000;
  const PlantState tight_error = WorstRelativeError(ReplayWithRuntime(tight_cvode, recorded), tight);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(tight_error[i], 2e-6) << kStateNames[i];
}

TEST(IntegratorTest, EigenAndSundialsDenseSolversGiveTheSameSolution) {
  ParameterSet set = ReferenceParameters();
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> eigen = ReplayWithRuntime(set, recorded);
  set.solver.linear_solver = LinearSolverKind::kSundialsDense;
  const std::vector<PlantState> sundials = ReplayWithRuntime(set, recorded);
  // Same method, same steps; only the rounding of the Newton solves differs.
  const PlantState difference = WorstRelativeError(eigen, sundials);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(difference[i], 1e-9) << kStateNames[i];
}

TEST(IntegratorTest, RestartAtInputChangesIsMoreAccurateThanCarryingHistoryAcrossThem) {
  ParameterSet set = ReferenceParameters();
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> tight = ReplayWithErk(set, recorded);
  const double restart = WorstRelativeError(ReplayWithRuntime(set, recorded), tight).maxCoeff();
  set.solver.restart_on_input_change = false;
  const double carried = WorstRelativeError(ReplayWithRuntime(set, recorded), tight).maxCoeff();
  EXPECT_LT(restart, carried);
}

TEST(IntegratorTest, LandsExactlyOnEveryStepBoundary) {
  const ParameterSet set = ReferenceParameters();
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  for (int k = 1; k <= 200; ++k) {
    runtime.SetValveInputs({std::sin(k * 0.1), 5.0});
    ASSERT_TRUE(runtime.Step().ok());
    EXPECT_EQ(runtime.step_index(), k);
    EXPECT_EQ(runtime.time(), k / 1e4);  // t_k = k * 100 us correctly rounded: no drift, no accumulation
  }
}

TEST(IntegratorTest, StuckPistonCornerIntegratesStiffly) {
  // Piston at rest under a brake far stronger than the drive: it stays stuck, and the fast mode
  // (about -7e4 1/s) costs BDF a few steps per I/O step, not thousands.
  ParameterSet set = ReferenceParameters();
  set.scenario.v0 = 0;
  set.scenario.pB0 = 80e5;
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  runtime.SetValveInputs({0.0, 5.0});
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(runtime.Step().ok()) << k;
  EXPECT_LT(std::abs(runtime.state()[kPistonVelocity]), 2 * set.plant.v_eps);
  EXPECT_LT(runtime.solver_statistics().steps, 20'000);
}

TEST(IntegratorTest, ParameterChangeAtAStepBoundaryReinitializes) {
  const ParameterSet set = ReferenceParameters();
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  runtime.SetValveInputs({1.0, 5.0});
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(runtime.Step().ok());
  const long before = runtime.solver_statistics().reinitializations;
  const double a_nominal = runtime.Outputs().a_P;
  PlantParameters worn = set.plant;
  worn.mu_d0 = 0.3;  // brake pad fade
  runtime.SetPlantParameters(worn);
  EXPECT_EQ(runtime.solver_statistics().reinitializations, before + 1);
  EXPECT_EQ(runtime.model().parameters().mu_d0, 0.3);
  // Same state, weaker pads: less brake force, more acceleration, from this boundary on.
  EXPECT_GT(runtime.Outputs().a_P, a_nominal + 1.0);
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(runtime.Step().ok());
}

TEST(IntegratorTest, TooMuchWorkIsReportedWithFlagTimeAndStep) {
  ParameterSet set = ReferenceParameters();
  set.solver.max_internal_steps = 1;
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  const AdvanceStatus status = runtime.Step();
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.FlagName(), "CV_TOO_MUCH_WORK");
  EXPECT_GT(status.t, 0);
  EXPECT_LT(status.t, 1e-4);
  EXPECT_GT(status.last_step_size, 0);
  EXPECT_NE(status.message.find("mxstep"), std::string::npos) << status.message;
  EXPECT_EQ(runtime.step_index(), 0);  // the step did not complete
}

struct BrokenForce final : ExternalForce {
  double ForceAt(double t) const override { return t > 5e-3 ? std::numeric_limits<double>::quiet_NaN() : 0.0; }
};

TEST(IntegratorTest, BrokenForceSourceFailsFatallyNotSilently) {
  const ParameterSet set = ReferenceParameters();
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  runtime.AddForce(std::make_shared<BrokenForce>());
  AdvanceStatus status;
  while ((status = runtime.Step()).ok()) ASSERT_LT(runtime.step_index(), 1000);
  EXPECT_EQ(status.FlagName(), "CV_RHSFUNC_FAIL");
  EXPECT_EQ(runtime.step_index(), 50);  // failed in the step from 5.0 to 5.1 ms
}

TEST(IntegratorTest, NonFiniteValveInputIsRejectedByName) {
  const ParameterSet set = ReferenceParameters();
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  runtime.SetValveInputs({1.0, std::numeric_limits<double>::quiet_NaN()});
  const AdvanceStatus status = runtime.Step();
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message.find("u_PC = nan"), std::string::npos) << status.message;
}

// A valve source whose firmware breaks at 5 ms.
struct FailingSource final : ValveSource {
  StepOutput Step(const StepInput& step, RunContext& /*context*/) override {
    return {{step.k >= 50 ? std::numeric_limits<double>::infinity() : 0.0, 5.0}};
  }
};

TEST(IntegratorTest, SessionKeepsEveryRowUpToASolverFailure) {
  const ParameterSet set = ReferenceParameters();
  SessionConfig config;
  SinusoidProfile profile(set.scenario);
  FailingSource source;
  Recorder recorder;
  const SessionResult result = RunSession(set, config, profile, source, {&recorder});
  EXPECT_TRUE(result.solver_failed);
  EXPECT_EQ(result.rows, 51);  // t = 0 .. 5.0 ms; the row of 5.0 ms holds the input that failed
  EXPECT_EQ(recorder.t.size(), 51u);
  EXPECT_NE(result.failure.message.find("u_s = inf"), std::string::npos);
}

}  // namespace
}  // namespace hehpa
