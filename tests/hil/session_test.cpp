// SPDX-License-Identifier: Apache-2.0
// The session's I/O cycle apart from the plant step: sensors are sampled and the source asked only at
// I/O instants, what they give is held over the cycle, the plant still integrates (and the trace
// still has a row) at every step, and real time paces the I/O instants.
#include <gtest/gtest.h>

#include <vector>

#include "hehpa/hil/session.h"
#include "test_support.h"

namespace hehpa::testing {
namespace {

// Answers each I/O cycle with inputs that name it, and records what it saw.
struct CycleSource final : ValveSource {
  std::vector<std::int64_t> cycles;
  std::vector<double> times, a_P_seen;
  StepOutput Step(const StepInput& step, RunContext& /*context*/) override {
    cycles.push_back(step.k);
    times.push_back(step.t);
    a_P_seen.push_back(step.measurement->a_P);
    return {{0.01 * static_cast<double>(step.k), 5.0}, NoTargets()};
  }
};

struct Rows final : TraceSink {
  std::vector<TraceRow> rows;
  void Append(const TraceRow& row) override { rows.push_back(row); }
};

// Bangs the servo valve between +-3 V every 5 cycles, and records the integrator's flags it is given.
struct BangSource final : ValveSource {
  int warnings_seen = 0, corners_seen = 0;
  StepOutput Step(const StepInput& step, RunContext& /*context*/) override {
    warnings_seen += step.accuracy_warning ? 1 : 0;
    corners_seen += step.corner_crossed ? 1 : 0;
    return {{(step.k / 5) % 2 == 0 ? 3.0 : -3.0, 5.0}, NoTargets()};
  }
};

TEST(SessionIoCycleTest, TheIntegratorsAccuracyFlagsReachTheSourceAtTheNextCycle) {
  // One ROS34PW2 substep per 1 ms step: too coarse, and the monitor says so to the source (a bus
  // node puts it in the Status frame) and in the statistics, the same steps.
  ParameterSet set = ReferenceParameters();
  set.solver.substeps = 1;
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.05;
  config.step_ns = 1'000'000;
  BangSource source;
  const SessionResult result = RunSession(set, config, profile, source, {});
  ASSERT_FALSE(result.solver_failed);
  EXPECT_GT(result.solver.accuracy.warnings, 0);
  // The last step's flags come after the last cycle: at most one step unseen.
  EXPECT_LE(result.solver.accuracy.warnings - source.warnings_seen, 1);
  EXPECT_GE(result.solver.accuracy.warnings - source.warnings_seen, 0);
  EXPECT_GT(source.corners_seen, 0);
}

TEST(SessionIoCycleTest, TheSourceIsAskedEveryIoCycleAndItsInputsHeldOverTheSteps) {
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.01;
  config.io_steps = 5;  // 500 us cycles of 100 us steps
  CycleSource source;
  Rows trace;
  const SessionResult result = RunSession(set, config, profile, source, {&trace});
  ASSERT_FALSE(result.solver_failed);
  ASSERT_EQ(trace.rows.size(), 101u);  // a row per plant step, t = 0 .. 10 ms
  ASSERT_EQ(source.cycles.size(), 21u);
  for (std::size_t c = 0; c < source.cycles.size(); ++c) {
    EXPECT_EQ(source.cycles[c], static_cast<std::int64_t>(c));
    EXPECT_NEAR(source.times[c], 5e-4 * static_cast<double>(c), 1e-12);
  }
  for (std::size_t k = 0; k < trace.rows.size(); ++k) {
    const std::size_t cycle = k / 5;
    EXPECT_EQ(trace.rows[k].valves.u_s, 0.01 * static_cast<double>(cycle)) << k;  // held from the I/O instant
    // The reading is the one taken at the cycle's instant (ideal sensors: the true a_P then).
    EXPECT_EQ(trace.rows[k].measurement.a_P, source.a_P_seen[cycle]) << k;
    EXPECT_EQ(trace.rows[k].measurement.a_P, trace.rows[cycle * 5].outputs.a_P) << k;
  }
  EXPECT_NE(trace.rows[3].outputs.a_P, trace.rows[0].outputs.a_P);  // the plant moved in between
}

TEST(SessionIoCycleTest, OneStepPerCycleIsTheSessionAsBefore) {
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.01;
  ControllerSource a(ControllerKind::kFtsmc, set, config.io_ns());
  Rows default_trace;
  RunSession(set, config, profile, a, {&default_trace});
  config.io_steps = 1;
  ControllerSource b(ControllerKind::kFtsmc, set, config.io_ns());
  Rows explicit_trace;
  RunSession(set, config, profile, b, {&explicit_trace});
  ASSERT_EQ(default_trace.rows.size(), explicit_trace.rows.size());
  for (std::size_t k = 0; k < default_trace.rows.size(); ++k) {
    EXPECT_EQ(default_trace.rows[k].x, explicit_trace.rows[k].x) << k;
  }
}

TEST(SessionIoCycleTest, ADurationThatIsNoWholeNumberOfCyclesAndAControllerFasterThanTheIoAreRefused) {
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.0103;  // 103 steps: not a whole number of 5-step cycles
  config.io_steps = 5;
  CycleSource source;
  try {
    RunSession(set, config, profile, source, {});
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not a whole number of I/O cycles of 500 us (--io-us)"), std::string::npos)
        << e.what();
  }
  // T_s = 100 us cannot be sampled by a 500 us I/O cycle.
  EXPECT_THROW(ControllerSource(ControllerKind::kFtsmc, set, config.io_ns()), ConfigError);
}

TEST(SessionIoCycleTest, RealTimePacesTheIoInstants) {
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.02;
  config.io_steps = 10;  // 1 ms cycles
  config.realtime = true;
  config.on_overrun = OverrunPolicy::kWarn;
  CycleSource source;
  Rows trace;
  const SessionResult result = RunSession(set, config, profile, source, {&trace});
  ASSERT_TRUE(result.realtime);
  EXPECT_EQ(trace.rows.size(), 201u);
  EXPECT_EQ(source.cycles.size(), 21u);
  EXPECT_EQ(result.realtime->steps, 20);  // one deadline per I/O cycle
  EXPECT_GE(result.wall_time_s, 0.019);   // 20 cycles of 1 ms, paced
}

// Valve electronics: the valves close their own spool loops at the plant's step.

TEST(ValveElectronicsTest, AtTheControllersRateWithIdealSensorsItIsTheIntegratedControllerBitForBit) {
  // With the I/O cycle at the plant step and ideal sensors, the valves' loops see what the controller's
  // spool loops would, at the same instants and period: the split changes nothing.
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.03;
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  ControllerSource integrated(controller_ref::ControllerKind::kFtsmc, set, config.io_ns());
  Rows expected;
  ASSERT_FALSE(RunSession(set, config, profile, integrated, {&expected}).solver_failed);
  config.valve_electronics = true;
  ControllerSource outer(controller_ref::ControllerKind::kFtsmc, set, config.io_ns(), /*outer_loops_only=*/true);
  Rows actual;
  ASSERT_FALSE(RunSession(set, config, profile, outer, {&actual}).solver_failed);
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
    ASSERT_EQ(actual.rows[k].targets.chi_SVT, expected.rows[k].targets.chi_SVT) << k;
    ASSERT_EQ(actual.rows[k].targets.chi_PCT_cmd, expected.rows[k].targets.chi_PCT_cmd) << k;
  }
}

// Holds constant spool setpoints, or de-energises the valves from cycle `off_from` on.
struct SetpointSource final : ValveSource {
  emulator::SpoolSetpoints setpoints;
  std::int64_t off_from = -1;
  std::vector<double> x_SV_seen;
  StepOutput Step(const StepInput& step, RunContext& /*context*/) override {
    x_SV_seen.push_back(step.measurement->x_SV);
    StepOutput out;
    out.valves = {9.0, 9.0};  // ignored: the valves take setpoints
    out.setpoints = setpoints;
    out.de_energised = off_from >= 0 && step.k >= off_from;
    return out;
  }
};

TEST(ValveElectronicsTest, TheSpoolsSettleOnTheirSetpointsBetweenSlowIoCyclesAndReturnWhenDeEnergised) {
  const ParameterSet set = ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  config.duration_s = 0.04;
  config.io_steps = 20;  // 2 ms I/O cycles: the controller could not close a spool loop at that rate
  config.valve_electronics = true;
  SetpointSource source;
  source.setpoints = {0.2e-3, -0.1e-3};
  source.off_from = 10;  // de-energised from 20 ms on
  Rows trace;
  ASSERT_FALSE(RunSession(set, config, profile, source, {&trace}).solver_failed);
  const TraceRow& settled = trace.rows[190];  // 19 ms
  EXPECT_NEAR(settled.x[emulator::kServoSpoolPosition], 0.2e-3, 0.01e-3);
  EXPECT_NEAR(settled.x[emulator::kPressureControlSpoolPosition], -0.1e-3, 0.01e-3);
  EXPECT_EQ(settled.targets.chi_SVT_cmd, 0.2e-3);
  EXPECT_NEAR(settled.targets.chi_SVT, 0.2e-3, 1e-9);                 // the command filter has caught up
  EXPECT_NE(trace.rows[185].valves.u_s, trace.rows[186].valves.u_s);  // a new voltage every plant step
  EXPECT_NE(trace.rows[5].valves.u_s, 9.0);
  for (std::size_t k = 200; k < trace.rows.size(); ++k) {
    EXPECT_EQ(trace.rows[k].valves.u_s, 0.0) << k;  // the safe state: electronics off, no voltage
    EXPECT_EQ(trace.rows[k].valves.u_PC, 0.0) << k;
  }
  EXPECT_NEAR(trace.rows.back().x[emulator::kServoSpoolPosition], 0.0, 0.02e-3);  // back on its spring
}

}  // namespace
}  // namespace hehpa::testing
