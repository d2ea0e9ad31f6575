// SPDX-License-Identifier: Apache-2.0
// The reference controller: closed-loop facts against the plant, and the pure step function.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>

#include "hehpa/hil/session.h"
#include "hehpa/hil/metrics.h"
#include "hehpa/hil/run_summary.h"
#include "hehpa/hil/trace_csv.h"
#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/controller_ref/sliding_mode.h"
#include "test_support.h"

namespace hehpa {
namespace {

struct Rows final : TraceSink {
  std::vector<TraceRow> rows;
  void Append(const TraceRow& row) override { rows.push_back(row); }
};

struct ClosedLoopRun {
  ClosedLoopRun(const ParameterSet& set, bool disturbance) : metrics(PlanMetrics(set, 100'000, disturbance)) {}
  Rows rows;
  MetricsRecorder metrics;
  SessionResult result;
};

ClosedLoopRun RunClosedLoop(ControllerKind kind, const AccelerationProfile& profile, bool disturbance,
                            const ParameterSet& set = ReferenceParameters()) {
  ClosedLoopRun run(set, disturbance);
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  config.disturbance = disturbance;
  ControllerSource controller(kind, set, config.step_ns);
  run.result = RunSession(set, config, profile, controller, {&run.rows, &run.metrics});
  EXPECT_FALSE(run.result.solver_failed);
  return run;
}

double RecoveryBand(const ParameterSet& set) {
  // The spec's band for "back on the reference": 10% of the deceleration the disturbance causes.
  return 0.1 * set.scenario.dist_amp / PlantModel(set.plant).MovingMass();
}

TEST(ControllerTest, FtsmcKeepsAccelerationErrorInsideTheRecoveryBandAfterItsTransient) {
  // From the pre-pressurised start (p_B = 50 bar against a target of ~45) FTSMC settles in ~5 ms.
  // From 10 ms on the error must stay inside the band the spec uses for disturbance recovery,
  // 0.1 dist_amp / M = 0.24 m/s^2 (2% of the 11 m/s^2 peak): the loop is converged, not chattering.
  const ParameterSet set = ReferenceParameters();
  const ClosedLoopRun run = RunClosedLoop(ControllerKind::kFtsmc, SinusoidProfile(set.scenario), /*disturbance=*/false);
  ASSERT_EQ(run.rows.rows.size(), 1001u);
  double worst = 0;
  for (const TraceRow& r : run.rows.rows) {
    if (r.t >= 0.01) worst = std::max(worst, std::abs(r.outputs.a_P - r.reference.a_T));
  }
  EXPECT_LT(worst, RecoveryBand(set));
}

TEST(ControllerTest, FtsmcRecoversFromTheDisturbanceFasterThanSmc) {
  // The paper: FTSMC back on the reference within ~1.3 ms of the disturbance, SMC not within 2 ms.
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  RunDescription description{"sine", "", true, set.scenario.t_end, 100'000, 100'000, "", {}};
  const auto recovery = [&](ControllerKind kind) {
    const ClosedLoopRun run = RunClosedLoop(kind, profile, true);
    return SummarizeRun(description, run.metrics, run.result)["disturbance"]["recovery_s"];
  };
  const auto ftsmc = recovery(ControllerKind::kFtsmc);
  const auto smc = recovery(ControllerKind::kSmc);
  ASSERT_TRUE(ftsmc.is_number());
  ASSERT_TRUE(smc.is_number());
  EXPECT_LT(ftsmc.get<double>(), 2e-3);
  EXPECT_GT(smc.get<double>(), 2e-3);
  EXPECT_LT(ftsmc.get<double>(), smc.get<double>());
}

TEST(ControllerTest, ConstantAccelerationEndsAtTheForceBalanceBrakePressure) {
  // a_T = 6 m/s^2 throughout: once converged, p_B must be the force balance of eq. 1 at the piston's
  // own velocity and position, computed here from the parameters.
  const ParameterSet set = ReferenceParameters();
  const PlantParameters& p = set.plant;
  const TabulatedAccelerationProfile profile({0.0, 1.0}, {6.0, 6.0}, set.scenario.v0, set.scenario.x0);
  const ClosedLoopRun run = RunClosedLoop(ControllerKind::kFtsmc, profile, false);
  const TraceRow& last = run.rows.rows.back();
  const double v = last.x[kPistonVelocity], x = last.x[kPistonPosition];
  const double F_pn = p.a_P * p.p_p2 - (p.a_P - p.a_R) * p.p_p1;
  const double G = p.mu_d0 * (p.n_v * std::exp(-p.m_v * v) + 1) * p.a_B;
  const double balance =
      (F_pn - p.b_P * v - p.K_L * x - (p.F_fc0 + p.F_fs0 * std::exp(-v / p.c_s)) - (p.m_P + p.m_L) * 6.0) / G;
  EXPECT_NEAR(last.x[kBrakeChamberPressure], balance, 0.002 * balance);
  // The acceleration holds 6 m/s^2 on average over the last 30 ms, within a small limit cycle (+-0.03
  // m/s^2 from the switching terms; the same in a tight CVODE solution).
  double sum = 0, worst = 0;
  const std::size_t n = 300;
  for (std::size_t i = run.rows.rows.size() - n; i < run.rows.rows.size(); ++i) {
    sum += run.rows.rows[i].outputs.a_P;
    worst = std::max(worst, std::abs(run.rows.rows[i].outputs.a_P - 6.0));
  }
  EXPECT_NEAR(sum / n, 6.0, 0.005);
  EXPECT_LT(worst, 0.05);
}

TEST(ControllerTest, SupplyLoopHoldsTheSupplyPressure) {
  const ParameterSet set = ReferenceParameters();
  const ClosedLoopRun run = RunClosedLoop(ControllerKind::kFtsmc, SinusoidProfile(set.scenario), true);
  for (const TraceRow& r : run.rows.rows) {
    ASSERT_NEAR(r.x[kSupplyPressure], set.plant.p_ST, 0.5e5) << r.t;  // within 0.5 bar throughout
  }
  // And the brake never gets more than the valve inlet can supply.
  for (const TraceRow& r : run.rows.rows) {
    EXPECT_LE(r.targets.p_BT, set.plant.eta_H * r.x[kSupplyPressure] - set.controller.pBT_margin + 1e-6);
  }
}

PlantMeasurement MeasurementAt(const ParameterSet& set) {
  const PlantState x = InitialState(set.plant, InitialConditionsOf(set.scenario));
  return IdealMeasurement(x, PlantModel(set.plant).Outputs(0, x, {}));
}

TEST(ControllerTest, StepIsAPureFunctionOfStateMeasurementAndReference) {
  const ParameterSet set = ReferenceParameters();
  const ReferenceControllerDesign design = DesignReferenceController(ControllerKind::kFtsmc, set.controller, set.plant);
  const ReferenceControllerState state;
  const PlantMeasurement y = MeasurementAt(set);
  const ReferenceSample ref = SinusoidProfile(set.scenario).At(0);
  const ControllerStepResult first = StepReferenceController(design, state, y, ref);
  const ControllerStepResult again = StepReferenceController(design, state, y, ref);
  EXPECT_EQ(first.output.command.u_s, again.output.command.u_s);
  EXPECT_EQ(first.output.command.u_PC, again.output.command.u_PC);
  EXPECT_EQ(first.next_state.brake_integral, again.next_state.brake_integral);
  EXPECT_FALSE(state.started);
  EXPECT_TRUE(first.next_state.started);
}

TEST(ControllerTest, IntegralStartsSoTheSlidingVariableIsZero) {
  // ismc_zero_init: I(0) = -e(0) / beta_i, so zeta(0) = beta_i I(0) + e(0) = 0; then forward Euler.
  const ParameterSet set = ReferenceParameters();
  const auto design = DesignReferenceController(ControllerKind::kFtsmc, set.controller, set.plant);
  const PlantMeasurement y = MeasurementAt(set);
  const ControllerStepResult r = StepReferenceController(design, {}, y, SinusoidProfile(set.scenario).At(0));
  const double e0 = y.p_B - r.output.targets.p_BT;
  ASSERT_NE(r.output.targets.chi_SVT_cmd, set.controller.chiT_max);  // not clamped, so it integrates
  EXPECT_NEAR(r.next_state.brake_integral, -e0 / set.controller.beta_iB + e0 * set.controller.T_s, 1e-9);
}

TEST(ControllerTest, SmcBaselineHasNoBrakeIntegral) {
  const ParameterSet set = ReferenceParameters();
  const auto design = DesignReferenceController(ControllerKind::kSmc, set.controller, set.plant);
  EXPECT_EQ(design.piston.beta2, 0);
  EXPECT_EQ(design.piston.mu2, 0);
  EXPECT_EQ(design.spool.beta2, 0);
  EXPECT_EQ(design.brake.mu1, 0);
  EXPECT_GT(design.pc_spool.beta2, 0);  // the supply loop stays FTSMC
  ReferenceControllerState state;
  const PlantMeasurement y = MeasurementAt(set);
  for (int k = 0; k < 5; ++k) {
    state = StepReferenceController(design, state, y, SinusoidProfile(set.scenario).At(k * 1e-4)).next_state;
    EXPECT_EQ(state.brake_integral, 0.0);
  }
}

TEST(ControllerTest, OutputsStayWithinTheirClampsUnderHugeErrors) {
  const ParameterSet set = ReferenceParameters();
  for (const ControllerKind kind : {ControllerKind::kFtsmc, ControllerKind::kSmc}) {
    const auto design = DesignReferenceController(kind, set.controller, set.plant);
    PlantMeasurement y = MeasurementAt(set);
    for (const double error : {-1.0, 1.0}) {
      y.x_P = error;  // a metre off
      y.p_B = error > 0 ? 1e5 : 90e5;
      const ControllerStepResult r = StepReferenceController(design, {}, y, {50.0 * error, 0.0, 0.0});
      const ControllerOutput& o = r.output;
      EXPECT_GE(o.command.u_s, set.plant.u_s_min);
      EXPECT_LE(o.command.u_s, set.plant.u_s_max);
      EXPECT_GE(o.command.u_PC, set.plant.u_PC_min);
      EXPECT_LE(o.command.u_PC, set.plant.u_PC_max);
      EXPECT_GE(o.targets.p_BT, set.controller.pBT_min);
      EXPECT_LE(o.targets.p_BT, set.plant.eta_H * y.p_S - set.controller.pBT_margin);
      EXPECT_LE(std::abs(o.targets.chi_SVT_cmd), set.controller.chiT_max);
      // Clamped brake output: the integral does not wind up (anti-windup).
      if (kind == ControllerKind::kFtsmc && std::abs(o.targets.chi_SVT_cmd) == set.controller.chiT_max) {
        const double e0 = y.p_B - o.targets.p_BT;
        EXPECT_DOUBLE_EQ(r.next_state.brake_integral, -e0 / set.controller.beta_iB);
      }
    }
  }
}

TEST(SlidingModeTest, ConventionalSmcIsFtsmcWithoutTerminalTerms) {
  sliding_mode::FtsmcGains g = sliding_mode::MakeFtsmcGains(100, 2e-5, 5, 7, 300, 1e-3, 0.8, 3, 0.03, 2e-6);
  EXPECT_NEAR(g.beta2, 100 * std::pow(2e-5, 2.0 / 7), 1e-12);  // beta1 eref^(1 - alpha/gamma)
  EXPECT_NEAR(g.mu2, 300 * std::pow(1e-3, 0.2), 1e-12);
  const auto smc = sliding_mode::WithoutTerminalTerms(g);
  const double e = 1e-4, ed = -2e-3, a = 6, phi = 2;
  const double zeta = ed + 100 * e;
  const double expected = -300 * zeta - 100 * ed + a - phi - 3 * std::clamp(zeta / 0.03, -1.0, 1.0);
  EXPECT_DOUBLE_EQ(sliding_mode::Ftsmc(smc, e, ed, a, phi).delta, expected);
  // The terminal term makes the surface steeper near e = 0 than the linear one.
  EXPECT_GT(std::abs(sliding_mode::Ftsmc(g, e, 0, 0, 0).zeta), std::abs(sliding_mode::Ftsmc(smc, e, 0, 0, 0).zeta));
}

TEST(SlidingModeTest, CommandFilterDiscretisationIsExact) {
  // From rest at 0 with a unit target held, r(t) = 1 - exp(-w t) (1 + w t) and r'(t) = w^2 t exp(-w t).
  const double w = 8000, T = 1e-4;
  sliding_mode::CommandFilter f;
  for (int k = 1; k <= 50; ++k) {
    f = f.Advanced(1.0, w, T);
    const double t = k * T;
    EXPECT_NEAR(f.r, 1 - std::exp(-w * t) * (1 + w * t), 1e-12);
    EXPECT_NEAR(f.dr, w * w * t * std::exp(-w * t), 1e-8);
  }
  EXPECT_NEAR(f.r, 1.0, 1e-12);  // converged: exp(-40) 41 ~ 2e-16
  EXPECT_EQ((sliding_mode::CommandFilter{1.0, 0.0}.Acceleration(1.0, w)), 0.0);
}

}  // namespace
}  // namespace hehpa
