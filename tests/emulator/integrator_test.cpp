// SPDX-License-Identifier: Apache-2.0
// The integrators (ROS34PW2, the default, and CVODE) and the fixed-step runtime: accuracy against an
// independent tight solution open and closed loop, the accuracy monitor, exact step landing, stiff
// corners, discontinuities, and failure reporting.
#include <gtest/gtest.h>

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cmath>
#include <limits>

#include "hehpa/hil/run_summary.h"
#include "hehpa/hil/session.h"
#include "hehpa/emulator/plant_runtime.h"
#include "rosenbrock_w.h"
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

ParameterSet WithMethod(ParameterSet set, IntegrationMethod method) {
  set.solver.method = method;
  return set;
}

// CVODE at tolerances far tighter than any default: the closed-loop reference.
ParameterSet TightCvode(ParameterSet set) {
  set.solver.method = IntegrationMethod::kCvode;
  set.solver.reltol = 1e-10;
  set.solver.abstol_x_P = set.solver.abstol_v_P = 1e-12;
  set.solver.abstol_x_SV = set.solver.abstol_x_PC = 1e-15;
  set.solver.abstol_dx_SV = set.solver.abstol_dx_PC = 1e-12;
  set.solver.abstol_p_B = set.solver.abstol_p_S = 1e-4;
  set.solver.max_internal_steps = 100000;
  return set;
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

// max over rows of |a - b|, per state, divided by the state's range (max - min) in `b` over the run:
// the stricter measure for states that move little about a large value (p_S moves 0.15 bar at 40 bar).
PlantState WorstErrorOfRange(const std::vector<PlantState>& a, const std::vector<PlantState>& b) {
  PlantState low = b.front(), high = b.front(), worst = PlantState::Zero();
  for (const PlantState& x : b) {
    low = low.cwiseMin(x);
    high = high.cwiseMax(x);
  }
  const PlantState range = high - low;
  for (std::size_t k = 0; k < a.size(); ++k) worst = worst.cwiseMax((a[k] - b[k]).cwiseAbs().cwiseQuotient(range));
  return worst;
}

TEST(IntegratorTest, DefaultFixedStepTracksAnIndependentTightSolution) {
  // The inputs of a closed-loop sine run with the disturbance, replayed open loop (no feedback hides
  // integration error). Bound: every state within 1e-3 of its range over the run, the accuracy the
  // default substeps are chosen for (params/hehpa_reference.json, solver.substeps).
  const ParameterSet set = ReferenceParameters();
  ASSERT_EQ(set.solver.method, IntegrationMethod::kRos34pw2);
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> tight = ReplayWithErk(set, recorded);
  const std::vector<PlantState> product = ReplayWithRuntime(set, recorded);
  ASSERT_EQ(tight.size(), 1001u);
  const PlantState error = WorstErrorOfRange(product, tight);
  for (int i = 0; i < kStateSize; ++i) {
    EXPECT_LT(error[i], 1e-3) << kStateNames[i];
    std::printf("open loop %s: %.3g of range\n", std::string(kStateNames[i]).c_str(), error[i]);
  }
  // A third of the substep, a third of the error at least. Not 1/27 (third order): the worst error is
  // made in the step where the servo spool crosses zero, a corner where even the two tight solutions
  // (this ERK at 1e-12 and CVODE at 1e-10) differ by about 1e-4 of p_S's range (docs/solver.md).
  ParameterSet finer = set;
  finer.solver.substeps = 3 * set.solver.substeps;
  const PlantState finer_error = WorstErrorOfRange(ReplayWithRuntime(finer, recorded), tight);
  EXPECT_LT(finer_error.maxCoeff(), error.maxCoeff() / 3);
  // Away from that corner the states converge as third order: x_P and v_P (no corner of their own).
  EXPECT_LT(finer_error[kPistonPosition], error[kPistonPosition] / 8);
  EXPECT_LT(finer_error[kPistonVelocity], error[kPistonVelocity] / 8);
}

TEST(IntegratorTest, CvodeDefaultTolerancesTrackAnIndependentTightSolution) {
  // As above with CVODE: within 1e-3 of each state's magnitude (its tolerances' accuracy).
  const ParameterSet set = WithMethod(ReferenceParameters(), IntegrationMethod::kCvode);
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> tight = ReplayWithErk(set, recorded);
  const PlantState error = WorstRelativeError(ReplayWithRuntime(set, recorded), tight);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(error[i], 1e-3) << kStateNames[i];
  // The same run with tight CVODE tolerances agrees with the reference far better: the error above is
  // the tolerance's, not the formulation's.
  const PlantState tight_error = WorstRelativeError(ReplayWithRuntime(TightCvode(set), recorded), tight);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(tight_error[i], 2e-6) << kStateNames[i];
}

struct ClosedLoopRun {
  std::vector<PlantState> states;
  RunFigures figures;
  SolverStatistics solver;
};

ClosedLoopRun RunClosedLoop(const ParameterSet& set, ControllerKind kind, bool pulse) {
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  ControllerSource controller(kind, set, config.step_ns);
  const SinusoidProfile sine(set.scenario);
  const PulseProfile pulse_profile(set.scenario);
  const profiles::AccelerationProfile& profile =
      pulse ? static_cast<const profiles::AccelerationProfile&>(pulse_profile) : sine;
  Recorder recorder;
  MetricsRecorder metrics(PlanMetrics(set, config.step_ns, config.disturbance));
  const SessionResult result = RunSession(set, config, profile, controller, {&recorder, &metrics});
  EXPECT_FALSE(result.solver_failed);
  return {recorder.states, ComputeRunFigures(metrics), result.solver};
}

TEST(IntegratorTest, ClosedLoopRunsAtTheDefaultsMatchATightCvodeSolution) {
  // Sine and pulse, FTSMC and SMC, disturbance on: the default fixed-step run against the same
  // controller on a tight CVODE solution. Feedback amplifies integration error in the nearly constant
  // loops (p_S, x_PC), so the bound is 1e-2 of each state's range; the controller's figures, what a
  // user reads, within 1 %.
  const ParameterSet set = ReferenceParameters();
  for (const ControllerKind kind : {ControllerKind::kFtsmc, ControllerKind::kSmc}) {
    for (const bool pulse : {false, true}) {
      SCOPED_TRACE(std::string(controller_ref::ToString(kind)) + (pulse ? " pulse" : " sine"));
      const ClosedLoopRun product = RunClosedLoop(set, kind, pulse);
      const ClosedLoopRun tight = RunClosedLoop(TightCvode(set), kind, pulse);
      ASSERT_EQ(product.states.size(), tight.states.size());
      const PlantState error = WorstErrorOfRange(product.states, tight.states);
      for (int i = 0; i < kStateSize; ++i) EXPECT_LT(error[i], 1e-2) << kStateNames[i];
      double worst_figure = 0;
      for (const LoopFigures& loop : tight.figures.tracking) {
        const LoopFigures* ours = product.figures.Loop(loop.name);
        ASSERT_NE(ours, nullptr);
        if (!loop.error) continue;
        ASSERT_TRUE(ours->error);
        EXPECT_NEAR(ours->error->rms, loop.error->rms, 1e-2 * loop.error->rms) << loop.name;
        worst_figure = std::max(worst_figure, std::abs(ours->error->rms / loop.error->rms - 1));
      }
      ASSERT_EQ(product.figures.disturbance.has_value(), tight.figures.disturbance.has_value());
      if (tight.figures.disturbance) {
        const auto& d = *tight.figures.disturbance;
        const auto& ours = *product.figures.disturbance;
        ASSERT_EQ(ours.recovery_s.has_value(), d.recovery_s.has_value());
        // Recovery times are whole steps: within 1 % or one step.
        if (d.recovery_s) {
          std::printf("recovery %.4g vs %.4g s\n", *ours.recovery_s, *d.recovery_s);
          EXPECT_NEAR(*ours.recovery_s, *d.recovery_s, std::max(1e-2 * *d.recovery_s, 1.01e-4));
        }
        ASSERT_EQ(ours.release_recovery_s.has_value(), d.release_recovery_s.has_value());
        if (d.release_recovery_s) {
          EXPECT_NEAR(*ours.release_recovery_s, *d.release_recovery_s, std::max(1e-2 * *d.release_recovery_s, 1.01e-4));
        }
      }
      // The monitor saw no step above its limit at the defaults.
      EXPECT_EQ(product.solver.accuracy.warnings, 0);
      int worst = 0;
      error.maxCoeff(&worst);
      std::printf("%s %s: worst %.2g of range (%s), RMS figures within %.2g, worst estimate %.3g at %.4g s\n",
                  std::string(controller_ref::ToString(kind)).c_str(), pulse ? "pulse" : "sine", error[worst],
                  std::string(kStateNames[worst]).c_str(), worst_figure, product.solver.accuracy.worst_estimate,
                  product.solver.accuracy.worst_estimate_t);
    }
  }
}

TEST(IntegratorTest, EigenAndSundialsDenseSolversGiveTheSameSolution) {
  ParameterSet set = WithMethod(ReferenceParameters(), IntegrationMethod::kCvode);
  const Recorder recorded = RecordClosedLoopRun(set);
  const std::vector<PlantState> eigen = ReplayWithRuntime(set, recorded);
  set.solver.linear_solver = LinearSolverKind::kSundialsDense;
  const std::vector<PlantState> sundials = ReplayWithRuntime(set, recorded);
  // Same method, same steps; only the rounding of the Newton solves differs.
  const PlantState difference = WorstRelativeError(eigen, sundials);
  for (int i = 0; i < kStateSize; ++i) EXPECT_LT(difference[i], 1e-9) << kStateNames[i];
}

TEST(IntegratorTest, RestartAtInputChangesIsMoreAccurateThanCarryingHistoryAcrossThem) {
  ParameterSet set = WithMethod(ReferenceParameters(), IntegrationMethod::kCvode);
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
  ParameterSet set = WithMethod(ReferenceParameters(), IntegrationMethod::kCvode);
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
  for (const auto& [method, flag] : {std::pair{IntegrationMethod::kRos34pw2, "ROS34PW2_NOT_FINITE"},
                                     std::pair{IntegrationMethod::kCvode, "CV_RHSFUNC_FAIL"}}) {
    const ParameterSet set = WithMethod(ReferenceParameters(), method);
    PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
    runtime.AddForce(std::make_shared<BrokenForce>());
    AdvanceStatus status;
    while ((status = runtime.Step()).ok()) ASSERT_LT(runtime.step_index(), 1000);
    EXPECT_EQ(status.FlagName(), flag);
    EXPECT_EQ(runtime.step_index(), 50);  // failed in the step from 5.0 to 5.1 ms
    EXPECT_TRUE(runtime.state().allFinite());
  }
}

TEST(IntegratorTest, FixedStepInversionMatchesEigensAndNeedsPivoting) {
  const ParameterSet set = ReferenceParameters();
  const PlantModel model(set.plant);
  PlantState x = InitialState(set.plant, InitialConditionsOf(set.scenario));
  x[kServoSpoolPosition] = 2e-5;
  x[kBrakeChamberPressure] = 45e5;
  const detail::SquareMatrix w = detail::SquareMatrix::Identity() / (1e-4 / 3 * 0.4358665215084590) -
                                 model.Jacobian(0, x, PlantInputs{{1.0, 5.0}, 0.0});
  detail::SquareMatrix inverse = w;
  ASSERT_TRUE(detail::InvertInPlace(inverse));
  // W mixes units (Pa against m): its residual is as large as Eigen's LU inverse leaves, no larger.
  const detail::SquareMatrix eigen_inverse = w.inverse();
  const double eigen_residual = (eigen_inverse * w - detail::SquareMatrix::Identity()).cwiseAbs().maxCoeff();
  EXPECT_LE((inverse * w - detail::SquareMatrix::Identity()).cwiseAbs().maxCoeff(), 10 * eigen_residual + 1e-15);
  // What the method uses it for, a stage increment W^-1 f: the same as Eigen's LU solve.
  const PlantState f = model.Derivatives(0, x, PlantInputs{{1.0, 5.0}, 0.0});
  const PlantState ours = inverse * f;
  const PlantState eigens = w.partialPivLu().solve(f);
  for (int i = 0; i < kStateSize; ++i) EXPECT_NEAR(ours[i], eigens[i], 1e-9 * std::abs(eigens[i])) << kStateNames[i];
  // The block inversion the method uses (the piston feeds nothing back), and its fallback for a W
  // with a coupled lower-left block: both as the whole inversion.
  detail::SquareMatrix blockwise = w;
  ASSERT_TRUE(detail::InvertW(blockwise));
  EXPECT_TRUE((w.block<6, 2>(2, 0).isZero(0.0)));
  for (int i = 0; i < kStateSize; ++i) {
    EXPECT_NEAR((blockwise * f)[i], eigens[i], 1e-9 * std::abs(eigens[i])) << kStateNames[i];
  }
  // The hydraulic block's zeros the reduced 4x4 inversion relies on hold in the model's W (here, and in
  // every run: the method's accuracy tests go through it), and a W without them is inverted whole.
  for (const auto& [i, j] : std::vector<std::pair<int, int>>{{kServoSpoolPosition, kBrakeChamberPressure},
                                                             {kServoSpoolVelocity, kPressureControlSpoolPosition},
                                                             {kBrakeChamberPressure, kServoSpoolVelocity},
                                                             {kSupplyPressure, kPressureControlSpoolVelocity},
                                                             {kPressureControlSpoolPosition, kSupplyPressure},
                                                             {kPressureControlSpoolVelocity, kBrakeChamberPressure}}) {
    EXPECT_EQ(w(i, j), 0.0) << kStateNames[i] << " row, " << kStateNames[j] << " column";
    detail::SquareMatrix unstructured = w;
    unstructured(i, j) = 1e2;
    detail::SquareMatrix unstructured_inverse = unstructured;
    ASSERT_TRUE(detail::InvertW(unstructured_inverse));
    const PlantState solution = unstructured.partialPivLu().solve(f);
    for (int k = 0; k < kStateSize; ++k) {
      EXPECT_NEAR((unstructured_inverse * f)[k], solution[k], 1e-9 * std::abs(solution[k]) + 1e-300)
          << kStateNames[k] << " with a non-zero at " << kStateNames[i] << ", " << kStateNames[j];
    }
  }
  EXPECT_LE((blockwise * w - detail::SquareMatrix::Identity()).cwiseAbs().maxCoeff(), 10 * eigen_residual + 1e-15);
  detail::SquareMatrix coupled = w;
  coupled(kBrakeChamberPressure, kPistonVelocity) = 1e3;
  detail::SquareMatrix coupled_inverse = coupled;
  ASSERT_TRUE(detail::InvertW(coupled_inverse));
  const PlantState coupled_solution = coupled.partialPivLu().solve(f);
  for (int i = 0; i < kStateSize; ++i) {
    EXPECT_NEAR((coupled_inverse * f)[i], coupled_solution[i], 1e-9 * std::abs(coupled_solution[i]) + 1e-300)
        << kStateNames[i];
  }
  // A zero on the diagonal needs a row exchange; a singular matrix is refused.
  detail::SquareMatrix permuted = detail::SquareMatrix::Identity();
  permuted.row(0).swap(permuted.row(5));
  permuted(2, 7) = 3.0;
  detail::SquareMatrix permuted_inverse = permuted;
  ASSERT_TRUE(detail::InvertInPlace(permuted_inverse));
  EXPECT_LT((permuted_inverse * permuted - detail::SquareMatrix::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  detail::SquareMatrix singular = detail::SquareMatrix::Identity();
  singular.row(3).setZero();
  EXPECT_FALSE(detail::InvertInPlace(singular));
}

TEST(IntegratorTest, AccuracyMonitorWarnsWhenTheStepIsTooCoarseAndTracksTheTrueError) {
  // One substep of 1 ms: far coarser than the defaults. The monitor counts warnings, names the worst
  // step, and its estimate bounds the true local error from above (an embedded pair of orders 3 and 2
  // estimates the order-2 error, larger than the order-3 solution's).
  ParameterSet set = ReferenceParameters();
  set.solver.substeps = 1;
  PlantRuntime coarse(set.plant, set.solver, 1'000'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  int warned = 0;
  for (int k = 0; k < 50; ++k) {
    coarse.SetValveInputs({(k / 5) % 2 == 0 ? 3.0 : -3.0, 5.0});
    const AdvanceStatus status = coarse.Step();
    ASSERT_TRUE(status.ok());
    warned += status.accuracy_warning ? 1 : 0;
  }
  const AccuracyStatistics& a = coarse.solver_statistics().accuracy;
  EXPECT_GT(a.warnings, 0);
  EXPECT_EQ(a.warnings, warned);
  EXPECT_GT(a.worst_estimate, set.solver.accuracy_limit);
  EXPECT_GE(a.worst_estimate_t, 0);
  EXPECT_LT(a.worst_estimate_t, 0.05);
  // The same inputs at the defaults: 30 times finer steps, (30^3) smaller local errors.
  const ParameterSet defaults = ReferenceParameters();
  PlantRuntime fine(defaults.plant, defaults.solver, 100'000,
                    InitialState(defaults.plant, InitialConditionsOf(defaults.scenario)));
  for (int k = 0; k < 500; ++k) {
    fine.SetValveInputs({(k / 50) % 2 == 0 ? 3.0 : -3.0, 5.0});
    ASSERT_TRUE(fine.Step().ok());
  }
  EXPECT_GT(fine.solver_statistics().accuracy.worst_estimate, 0);
  EXPECT_LT(fine.solver_statistics().accuracy.worst_estimate, a.worst_estimate / 100);
}

TEST(IntegratorTest, ErrorEstimateOverstatesTheTrueLocalErrorConsistently) {
  // Calibration of the monitor: every plant step of a closed-loop run, taken once by the default
  // method and once by tight CVODE from the same state with the same input; the true local error in
  // the monitor's units (per state over abstol + reltol |x|, the largest) against the estimate.
  const ParameterSet set = ReferenceParameters();
  const Recorder recorded = RecordClosedLoopRun(set);
  const TrapezoidDisturbance disturbance(set.scenario);
  PlantIntegrator product(set.plant, set.solver, 0.0, recorded.states.front(), &disturbance);
  PlantIntegrator tight(set.plant, TightCvode(set).solver, 0.0, recorded.states.front(), &disturbance);
  const SolverParameters& tol = set.solver;
  const PlantState abstol = (PlantState() << tol.abstol_x_P, tol.abstol_v_P, tol.abstol_x_SV, tol.abstol_dx_SV,
                             tol.abstol_p_B, tol.abstol_p_S, tol.abstol_x_PC, tol.abstol_dx_PC)
                                .finished();
  std::vector<double> ratios;
  int underestimates = 0;
  for (std::size_t k = 0; k + 1 < recorded.t.size(); ++k) {
    const PlantState& x = recorded.states[k];
    product.Reinitialize(recorded.t[k], x);
    tight.Reinitialize(recorded.t[k], x);
    const AdvanceStatus estimated = product.AdvanceTo(recorded.t[k + 1], recorded.valves[k]);
    ASSERT_TRUE(estimated.ok());
    ASSERT_TRUE(tight.AdvanceTo(recorded.t[k + 1], recorded.valves[k]).ok());
    const PlantState weights = (abstol + tol.reltol * x.cwiseAbs()).cwiseInverse();
    const double truth = (product.state() - tight.state()).cwiseAbs().cwiseProduct(weights).maxCoeff();
    if (truth < 1e-4) continue;  // below the tight solution's own error
    ratios.push_back(estimated.error_estimate / truth);
    underestimates += estimated.error_estimate < truth ? 1 : 0;
  }
  ASSERT_GT(ratios.size(), 100u);
  std::sort(ratios.begin(), ratios.end());
  const double median = ratios[ratios.size() / 2];
  std::printf("estimate / true local error over %zu steps: p10 %.3g, median %.3g, p90 %.3g; %d under\n", ratios.size(),
              ratios[ratios.size() / 10], median, ratios[ratios.size() * 9 / 10], underestimates);
  EXPECT_GT(median, 1.0);
  EXPECT_LT(median, 1000.0);
  EXPECT_EQ(underestimates, 0);
}

// A valve sequence applied open loop through the default runtime, recorded as a closed-loop run is.
Recorder RunOpenLoop(const ParameterSet& set, const PlantState& x0, const std::vector<ValveInputs>& valves,
                     bool disturbance) {
  PlantRuntime runtime(set.plant, set.solver, 100'000, x0);
  if (disturbance) runtime.AddForce(std::make_shared<TrapezoidDisturbance>(set.scenario));
  Recorder recorded;
  for (const ValveInputs& v : valves) {
    recorded.t.push_back(runtime.time());
    recorded.valves.push_back(v);
    recorded.states.push_back(runtime.state());
    runtime.SetValveInputs(v);
    EXPECT_TRUE(runtime.Step().ok());
  }
  recorded.t.push_back(runtime.time());
  recorded.valves.push_back(valves.back());
  recorded.states.push_back(runtime.state());
  return recorded;
}

TEST(IntegratorTest, FixedStepStaysWithinTheBarsAtTheModelsCorners) {
  // The non-smooth corners a fixed step straddles (docs/solver.md), each driven on purpose open loop
  // for 50 ms, against the independent tight solution: every state within 1e-3 of its range.
  const ParameterSet set = ReferenceParameters();
  const PlantState start = InitialState(set.plant, InitialConditionsOf(set.scenario));
  struct Corner {
    const char* name;
    PlantState x0;
    std::vector<ValveInputs> valves;
    bool disturbance;
  };
  std::vector<Corner> corners;
  {  // stick-slip: the piston braked to a stop and held inside |v_P| < v_eps, the disturbance pushing
    PlantState x0 = start;
    x0[kBrakeChamberPressure] = 80e5;
    corners.push_back({"stick-slip", x0, std::vector<ValveInputs>(500, {0.3, 5.0}), true});
  }
  {  // orifice switching: the servo spool through zero every 2 ms (P->B, then B->T)
    std::vector<ValveInputs> v;
    v.reserve(500);
    for (int k = 0; k < 500; ++k) v.push_back({(k / 10) % 2 == 0 ? 0.4 : -0.4, 5.0});
    corners.push_back({"spool through zero", start, v, false});
  }
  {  // saturation: both spools driven past their metering strokes and back
    std::vector<ValveInputs> v;
    v.reserve(500);
    for (int k = 0; k < 500; ++k) v.push_back({(k / 50) % 2 == 0 ? 10.0 : -10.0, (k / 50) % 2 == 0 ? 10.0 : 0.0});
    corners.push_back({"spools saturated", start, v, false});
  }
  for (const Corner& corner : corners) {
    SCOPED_TRACE(corner.name);
    const Recorder recorded = RunOpenLoop(set, corner.x0, corner.valves, corner.disturbance);
    ParameterSet reference_set = set;
    if (!corner.disturbance) reference_set.scenario.dist_amp = 0;
    const std::vector<PlantState> tight = ReplayWithErk(reference_set, recorded);
    const PlantState error = WorstErrorOfRange(recorded.states, tight);
    int worst = 0;
    error.maxCoeff(&worst);
    // CVODE at its default tolerances on the same inputs, for docs/solver.md's table.
    const ParameterSet cvode = WithMethod(reference_set, IntegrationMethod::kCvode);
    PlantRuntime runtime(cvode.plant, cvode.solver, 100'000, corner.x0);
    if (corner.disturbance) runtime.AddForce(std::make_shared<TrapezoidDisturbance>(cvode.scenario));
    std::vector<PlantState> cvode_states = {runtime.state()};
    for (std::size_t k = 0; k + 1 < recorded.t.size(); ++k) {
      runtime.SetValveInputs(recorded.valves[k]);
      ASSERT_TRUE(runtime.Step().ok());
      cvode_states.push_back(runtime.state());
    }
    std::printf("corner %-20s ros34pw2 worst %.2g of range (%s); cvode %.2g\n", corner.name, error[worst],
                std::string(kStateNames[worst]).c_str(), WorstErrorOfRange(cvode_states, tight).maxCoeff());
    for (int i = 0; i < kStateSize; ++i) EXPECT_LT(error[i], 1e-3) << kStateNames[i];
  }
}

TEST(IntegratorTest, CornersCrossedWithinAStepAreCounted) {
  // The servo spool driven through zero both ways, the PC spool held: zero crossings of x_SV counted
  // once per step that straddles one, by either method.
  for (const IntegrationMethod method : {IntegrationMethod::kRos34pw2, IntegrationMethod::kCvode}) {
    const ParameterSet set = WithMethod(ReferenceParameters(), method);
    PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
    int crossings = 0;
    for (int k = 0; k < 400; ++k) {
      runtime.SetValveInputs({(k / 100) % 2 == 0 ? 2.0 : -2.0, 5.0});
      const double before = runtime.state()[kServoSpoolPosition];
      const AdvanceStatus status = runtime.Step();
      ASSERT_TRUE(status.ok());
      const double after = runtime.state()[kServoSpoolPosition];
      if ((before < 0) != (after < 0)) {
        ++crossings;
        EXPECT_NE(status.corners & kSpoolZeroCrossing, 0u) << k;
      }
    }
    EXPECT_GE(crossings, 3);
    EXPECT_GE(runtime.solver_statistics().accuracy.spool_zero_crossings, crossings);
  }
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
