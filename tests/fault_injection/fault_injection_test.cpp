// SPDX-License-Identifier: Apache-2.0
// Faults: each kind moves the run the way the physics says, only inside its window; scenarios are
// validated on load and reproducible from their seed.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <sys/stat.h>

#include <cmath>
#include <optional>
#include <nlohmann/json.hpp>

#include "hehpa/hil/session.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/input_file.h"
#include "hehpa/fault_injection/injector.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/fault_binding.h"
#include "test_support.h"

namespace hehpa {
namespace {

using ::testing::HasSubstr;

struct Rows final : TraceSink {
  std::vector<TraceRow> rows;
  void Append(const TraceRow& row) override { rows.push_back(row); }
};

struct FaultRun {
  Rows rows;
  SessionResult result;
};

// A 0.1 s closed-loop FTSMC run on the sine without the built-in disturbance, with the scenario.
FaultRun RunWithFaults(const std::string& yaml, const ParameterSet& set = ReferenceParameters()) {
  std::optional<fault_injection::FaultScenario> scenario;
  if (!yaml.empty()) scenario = fault_injection::ParseFaultScenario(yaml, "test");
  FaultRun run;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  config.disturbance = false;
  std::optional<ScenarioBinding> faults;
  if (scenario) config.faults = &faults.emplace(*scenario, set, config.step_ns);
  const SinusoidProfile profile(set.scenario);
  ControllerSource controller(ControllerKind::kFtsmc, set, config.step_ns);
  run.result = RunSession(set, config, profile, controller, {&run.rows});
  EXPECT_FALSE(run.result.solver_failed);
  return run;
}

// An injector bound to a runtime of the reference plant, stepped by hand.
struct BoundInjector {
  explicit BoundInjector(const std::string& yaml)
      : scenario(fault_injection::ParseFaultScenario(yaml, "t")),
        injector(scenario, set.plant, 100'000),
        runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario))) {}
  const ParameterSet set = ReferenceParameters();
  const fault_injection::FaultScenario scenario;
  fault_injection::FaultInjector injector;
  PlantRuntime runtime;
  const PlantParameters& At(std::int64_t k) {
    injector.BeginStep(k, runtime);
    return injector.plant();
  }
};

const FaultRun& Baseline() {
  static const FaultRun run = RunWithFaults("");
  return run;
}

// The rows before step `k` are bit for bit those of the run without faults.
void ExpectUntouchedBefore(const FaultRun& run, std::int64_t k) {
  ASSERT_GE(run.rows.rows.size(), static_cast<std::size_t>(k));
  for (std::int64_t i = 0; i < k; ++i) {
    const TraceRow& a = run.rows.rows[static_cast<std::size_t>(i)];
    const TraceRow& b = Baseline().rows.rows[static_cast<std::size_t>(i)];
    ASSERT_EQ(a.x, b.x) << "state at step " << i;
    ASSERT_EQ(a.valves.u_s, b.valves.u_s) << "u_s at step " << i;
    ASSERT_EQ(a.measurement.p_B, b.measurement.p_B) << "p_B reading at step " << i;
    ASSERT_EQ(a.faults, 0u) << "step " << i;
  }
}

TEST(ScenarioTest, ReadsQuantitiesWithTheirUnits) {
  const fault_injection::FaultScenario s = fault_injection::ParseFaultScenario(R"(
seed: 42
faults:
  - kind: disturbance
    shape: trapezoid
    start: 30 ms
    duration: 0.02
    rise: 2000 us
    amplitude: 0.4 kN
  - kind: sensor
    signal: p_B
    mode: drift
    rate: 2 bar/s
)",
                                                                               "test");
  EXPECT_EQ(s.seed, 42u);
  ASSERT_EQ(s.faults.size(), 2u);
  EXPECT_DOUBLE_EQ(s.faults[0].start_s, 0.03);
  EXPECT_DOUBLE_EQ(s.faults[0].end_s, 0.05);
  const auto& d = std::get<fault_injection::DisturbanceFault>(s.faults[0].what);
  EXPECT_DOUBLE_EQ(d.rise_s, 0.002);
  EXPECT_DOUBLE_EQ(d.amplitude_N, 400);
  EXPECT_EQ(s.faults[1].end_s, fault_injection::kForever);
  EXPECT_DOUBLE_EQ(std::get<fault_injection::SensorFault>(s.faults[1].what).rate, 2e5);
}

TEST(ScenarioTest, RejectsBadInputNamingTheKeyAndValue) {
  const auto error_of = [](const std::string& yaml) -> std::string {
    try {
      fault_injection::ParseFaultScenario(yaml, "s.yaml");
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "accepted";
  };
  const std::string header = "faults:\n  - kind: disturbance\n    shape: pulse\n    duration: 10 ms\n";
  EXPECT_THAT(error_of(header + "    amplitude: 3 bar\n"),
              HasSubstr("'amplitude' = '3 bar': unit 'bar' does not measure N"));
  EXPECT_THAT(error_of(header + "    amplitude: 100\n    amplitud: 3\n"), HasSubstr("unknown key 'amplitud'"));
  EXPECT_THAT(error_of(header + "    amplitude: lots\n"), HasSubstr("'amplitude' expects a number"));
  EXPECT_THAT(error_of(header + "    amplitude: .nan\n"), HasSubstr("is not finite"));
  // yaml-cpp keeps the first of two keys and reads one document: both are refused, with the line.
  EXPECT_THAT(error_of(header + "    amplitude: 100 N\n    amplitude: 200 N\n"),
              HasSubstr("s.yaml (line 6): key 'amplitude' appears twice in one map"));
  EXPECT_THAT(error_of("seed: 1\nseed: 2\n"), HasSubstr("key 'seed' appears twice"));
  EXPECT_THAT(error_of("seed: 1\n---\nseed: 2\n"), HasSubstr("(line 2): a second YAML document"));
  // Aliases of aliases (9^29 paths through 30 lines) are walked once per node: an answer, at once.
  std::string laughs = "a0: &n0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 30; ++i) {
    const std::string previous = "*n" + std::to_string(i - 1);
    laughs += "a" + std::to_string(i) + ": &n" + std::to_string(i) + " [";
    for (int j = 0; j < 9; ++j) laughs += (j > 0 ? ", " : "") + previous;
    laughs += "]\n";
  }
  EXPECT_THAT(error_of(laughs), HasSubstr("unknown key 'a0'"));
  std::string deep = "seed: ";
  for (int i = 0; i < 100; ++i) deep += "[";
  for (int i = 0; i < 100; ++i) deep += "]";
  EXPECT_THAT(error_of(deep + "\n"), HasSubstr("nested deeper than 64 levels"));
  EXPECT_THAT(error_of("faults:\n  - {kind: disturbance, shape: pulse, duration: 1 ms, amplitude: 1 N, name: a}\n"
                       "  - {kind: disturbance, shape: pulse, duration: 1 ms, amplitude: 1 N, name: a}\n"),
              HasSubstr("'name' = 'a' is the name of an earlier fault too"));
  EXPECT_THAT(error_of(header + "    amplitude: 2e7\n"), HasSubstr("'amplitude' = 2e7 is out of range"));
  EXPECT_THAT(error_of(header), HasSubstr("'amplitude' is required"));
  EXPECT_THAT(error_of(header + "    amplitude: 1\n    start: -1\n"), HasSubstr("'start' = -1 is out of range"));
  EXPECT_THAT(error_of("faults:\n  - kind: earthquake\n"), HasSubstr("'kind' = 'earthquake' is not one of"));
  EXPECT_THAT(error_of("faults:\n  - kind: parameter\n    key: m_Q\n    value: 1\n"),
              HasSubstr("unknown parameter 'plant.m_Q'"));
  EXPECT_THAT(error_of("faults:\n  - kind: parameter\n    key: beta_E\n    value: -5\n"),
              HasSubstr("'plant.beta_E' = -5 is out of range"));
  EXPECT_THAT(error_of("faults:\n  - kind: parameter\n    key: eta_mode\n    value: 1\n"),
              HasSubstr("not a real number"));
  EXPECT_THAT(error_of("faults:\n  - kind: sensor\n    signal: p_X\n    mode: bias\n    value: 1\n"),
              HasSubstr("'signal' = 'p_X' is not one of"));
  EXPECT_THAT(error_of("faults:\n  - kind: pad_wear\n    mu_d: 0.3\n"), HasSubstr("needs 'ramp'"));
  EXPECT_THAT(error_of("seed: -3\n"), HasSubstr("'seed' = -3 is out of range"));
  EXPECT_THAT(error_of("faults:\n  - {kind: pad_wear, trigger: bus, start: 1, mu_d: 0.3, shape: step}\n"),
              HasSubstr("not 'start' or 'end'"));
  EXPECT_THAT(error_of("faults:\n  - {kind: pad_wear, trigger: radio, mu_d: 0.3, shape: step}\n"),
              HasSubstr("'trigger' = 'radio' is not one of: time, bus"));
  EXPECT_THAT(error_of("faults: [1, 2\n"), HasSubstr("not valid YAML"));
  EXPECT_THAT(error_of("fault: []\n"), HasSubstr("unknown key 'fault'"));
  EXPECT_THAT(error_of(header + "    amplitude: 1\n    bogus: 1\n"),
              HasSubstr("s.yaml: faults[0] (disturbance) (line 6): unknown key 'bogus'"));  // the key's own line
  EXPECT_THAT(error_of("acceptance: {a_error_max: 2 bar}\n"), HasSubstr("'a_error_max' = '2 bar'"));
  EXPECT_THAT(error_of("acceptance: {a_eror_max: 2}\n"), HasSubstr("s.yaml: acceptance (line 1): unknown key"));
}

TEST(ScenarioTest, CarriesAcceptanceCriteriaWithUnits) {
  const fault_injection::FaultScenario none = fault_injection::ParseFaultScenario("seed: 2\n", "s");
  EXPECT_FALSE(none.acceptance);
  const fault_injection::FaultScenario s =
      fault_injection::ParseFaultScenario("acceptance: {settle_after: 30 ms, a_error_max: 2, p_S_min: 80 bar}\n", "s");
  ASSERT_TRUE(s.acceptance);
  EXPECT_DOUBLE_EQ(s.acceptance->settle_after_s, 0.03);
  EXPECT_EQ(s.acceptance->a_error_max, 2.0);
  EXPECT_DOUBLE_EQ(*s.acceptance->p_S_min, 8e6);
  EXPECT_FALSE(s.acceptance->p_B_max);
  EXPECT_TRUE(s.acceptance->no_solver_failure);
}

// Every input file is opened by one reader: a missing file, a FIFO (which might never end) and a file
// over its kind's limit are refused at once, named; a 50 MB scenario took 38 s and 3.3 GB before.
TEST(ScenarioTest, MissingNonRegularAndOversizedFilesAreRefusedNamed) {
  const auto error_of = [](const std::string& path) {
    try {
      fault_injection::LoadFaultScenario(path);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_THAT(error_of("/nonexistent/s.yaml"),
              HasSubstr("scenario file '/nonexistent/s.yaml': cannot open: No such file or directory"));
  const testing::TempDir dir;
  const std::string fifo = dir / "fifo.yaml";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THAT(error_of(fifo), HasSubstr("fifo.yaml': not a regular file"));
  EXPECT_THAT(error_of("/dev/zero"), HasSubstr("'/dev/zero': not a regular file"));
  std::string big = "faults:\n";
  while (big.size() <= emulator::kMaxSettingsFileBytes) big += "  - {kind: pad_wear, shape: step, mu_d: 0.3}\n";
  testing::WriteFile(dir / "big.yaml", big);
  EXPECT_THAT(error_of(dir / "big.yaml"),
              HasSubstr("bytes; a scenario file may hold at most " + std::to_string(emulator::kMaxSettingsFileBytes)));
  // Under the limit, too many faults are counted before any is read.
  std::string many = "faults:\n";
  for (int i = 0; i < 53; ++i) many += "  - {kind: pad_wear, shape: step, mu_d: 0.3}\n";
  testing::WriteFile(dir / "many.yaml", many);
  EXPECT_THAT(error_of(dir / "many.yaml"), HasSubstr("'faults' has 53 faults; at most 52 per scenario"));
}

TEST(DisturbanceFaultTest, TrapezoidActsOnlyInsideItsWindowAndPushesThePistonBack) {
  const FaultRun run = RunWithFaults(R"(
faults:
  - kind: disturbance
    shape: trapezoid
    start: 40 ms
    duration: 20 ms
    rise: 5 ms
    amplitude: 300 N
)");
  ExpectUntouchedBefore(run, 400);
  const auto& rows = run.rows.rows;
  // Phi_D is the trapezoid: up over 5 ms, 300 N held, down over 5 ms, zero after.
  EXPECT_NEAR(rows[425].Phi_D, 150.0, 1e-9);
  EXPECT_DOUBLE_EQ(rows[500].Phi_D, 300.0);
  EXPECT_DOUBLE_EQ(rows[600].Phi_D, 0.0);
  EXPECT_EQ(rows[500].faults, 1u);
  EXPECT_EQ(rows[600].faults, 0u);
  // Eq. 1: Phi_D decelerates the piston; at the onset the controller has not caught up yet.
  EXPECT_LT(rows[430].outputs.a_P, Baseline().rows.rows[430].outputs.a_P);
}

TEST(DisturbanceFaultTest, RandomPulsesFollowTheSeed) {
  const std::string yaml = R"(
faults:
  - kind: disturbance
    shape: random
    start: 10 ms
    end: 90 ms
    width: 3 ms
    count: 5
    amplitude: 400 N
    amplitude_min: 100 N
)";
  const FaultRun a = RunWithFaults("seed: 3\n" + yaml), b = RunWithFaults("seed: 3\n" + yaml),
                 c = RunWithFaults("seed: 4\n" + yaml);
  ASSERT_EQ(a.rows.rows.size(), b.rows.rows.size());
  bool differs_from_c = false;
  double peak = 0;
  for (std::size_t i = 0; i < a.rows.rows.size(); ++i) {
    ASSERT_EQ(a.rows.rows[i].x, b.rows.rows[i].x) << "step " << i;
    ASSERT_EQ(a.rows.rows[i].Phi_D, b.rows.rows[i].Phi_D);
    differs_from_c |= a.rows.rows[i].Phi_D != c.rows.rows[i].Phi_D;
    peak = std::max(peak, a.rows.rows[i].Phi_D);
    if (i < 100 || i >= 900) {
      ASSERT_EQ(a.rows.rows[i].Phi_D, 0.0) << "outside the window, step " << i;
    }
  }
  EXPECT_TRUE(differs_from_c);
  EXPECT_GE(peak, 100.0);
  EXPECT_LE(peak, 800.0);  // two pulses may overlap
}

TEST(DisturbanceFaultTest, TrainRepeatsItsPulse) {
  const FaultRun run = RunWithFaults(R"(
faults:
  - kind: disturbance
    shape: train
    start: 20 ms
    end: 60 ms
    period: 10 ms
    width: 2 ms
    amplitude: 200 N
)");
  int onsets = 0;
  for (std::size_t i = 1; i < run.rows.rows.size(); ++i) {
    if (run.rows.rows[i].Phi_D > 0 && run.rows.rows[i - 1].Phi_D == 0) ++onsets;
  }
  EXPECT_EQ(onsets, 4);
  EXPECT_EQ(run.rows.rows[210].Phi_D, 200.0);
  EXPECT_EQ(run.rows.rows[230].Phi_D, 0.0);
}

TEST(PadWearFaultTest, WornPadsNeedMoreBrakePressureOnlyAfterTheOnset) {
  const FaultRun run = RunWithFaults(R"(
faults:
  - kind: pad_wear
    shape: step
    start: 30 ms
    mu_d: 0.3
)");
  ExpectUntouchedBefore(run, 300);
  // The same deceleration with a third less friction: the controller raises p_B (eq. 1 balance
  // mu_d0 p_B, with mu_d0 0.45 -> 0.3 on the plant only).
  double base = 0, worn = 0;
  for (std::size_t i = 600; i < 1000; ++i) {
    base += Baseline().rows.rows[i].x[kBrakeChamberPressure];
    worn += run.rows.rows[i].x[kBrakeChamberPressure];
  }
  EXPECT_GT(worn, 1.2 * base);
}

TEST(PadWearFaultTest, RampMovesThePlantsCoefficientAndVolume) {
  BoundInjector b(
      "faults:\n  - kind: pad_wear\n    start: 10 ms\n    ramp: 10 ms\n    mu_d: 0.25\n    volume_factor: 1.2\n");
  const PlantParameters& nominal = b.set.plant;
  EXPECT_DOUBLE_EQ(b.At(150).mu_d0, nominal.mu_d0 + 0.5 * (0.25 - nominal.mu_d0));
  EXPECT_DOUBLE_EQ(b.At(150).V_B, nominal.V_B * 1.1);
  EXPECT_DOUBLE_EQ(b.At(900).mu_d0, 0.25);
  EXPECT_DOUBLE_EQ(b.runtime.model().parameters().mu_d0, 0.25);
}

TEST(ViscosityFaultTest, ThickerOilLosesMorePressureOnTheWayToTheValve) {
  BoundInjector b(
      "faults:\n  - kind: viscosity\n    shape: step\n    start: 20 ms\n    duration: 50 ms\n    mu_visc: 0.384\n");
  const ParameterSet& set = b.set;
  // 16 x the viscosity: Blasius doubles the loss fraction, (1 - eta_H) ~ mu^0.25.
  EXPECT_NEAR(1.0 - b.At(300).eta_H, 2.0 * (1.0 - set.plant.eta_H), 1e-12);
  EXPECT_EQ(b.At(800).eta_H, set.plant.eta_H);  // the window ended

  const FaultRun run = RunWithFaults(std::string("faults:\n  - kind: viscosity\n    shape: step\n    start: 20 ms\n") +
                                     "    duration: 50 ms\n    mu_visc: 0.384\n");
  ExpectUntouchedBefore(run, 200);
  const TraceRow& inside = run.rows.rows[400];
  EXPECT_NEAR(inside.outputs.p_P / inside.x[kSupplyPressure], 1.0 - 2.0 * (1.0 - set.plant.eta_H), 1e-9);
  const TraceRow& after = run.rows.rows[800];
  EXPECT_NEAR(after.outputs.p_P / after.x[kSupplyPressure], set.plant.eta_H, 1e-12);
}

TEST(ViscosityFaultTest, BlasiusModeFeelsTheViscosityDirectly) {
  ParameterSet set = ReferenceParameters();
  set.plant.eta_mode = EtaMode::kBlasius;
  const FaultRun thin = RunWithFaults("", set);
  const FaultRun thick =
      RunWithFaults("faults:\n  - kind: viscosity\n    shape: step\n    start: 20 ms\n    mu_visc: 0.384\n", set);
  const TraceRow& a = thin.rows.rows[500];
  const TraceRow& b = thick.rows.rows[500];
  // The pipe loss p_S - p_P is larger with the thicker oil.
  EXPECT_GT(b.x[kSupplyPressure] - b.outputs.p_P, a.x[kSupplyPressure] - a.outputs.p_P);
}

TEST(ViscosityFaultTest, TemperatureFollowsAndradesLaw) {
  BoundInjector b("faults:\n  - kind: viscosity\n    start: 0\n    ramp: 10 ms\n    temperature_to: 100 degC\n");
  // ISO VG32: 32 cSt at 40 degC falls to about 5.4 cSt at 100 degC.
  EXPECT_NEAR(b.At(200).mu_visc / b.set.plant.mu_visc, 5.4 / 32, 0.01);
}

TEST(ParameterFaultTest, AnyPlantParameterRampsAndRevertsAtTheEnd) {
  BoundInjector b(
      "faults:\n  - kind: parameter\n    key: plant.beta_E\n    shape: ramp\n    factor: 0.5\n    start: 10 ms\n"
      "    ramp: 20 ms\n    end: 50 ms\n");
  const double nominal = b.set.plant.beta_E;
  EXPECT_EQ(b.At(99).beta_E, nominal);
  EXPECT_DOUBLE_EQ(b.At(200).beta_E, 0.75 * nominal);
  EXPECT_DOUBLE_EQ(b.At(400).beta_E, 0.5 * nominal);
  EXPECT_EQ(b.At(500).beta_E, nominal);
  EXPECT_EQ(b.injector.active_mask(), 0u);
}

TEST(ParameterFaultTest, LowerSupplyPressureTargetLowersTheSupply) {
  // The supply loop holds p_S at p_ST; a lower setpoint on the plant side (the controller keeps its
  // nominal) is a mismatch the plant feels: here, a leaking supply modelled as a smaller orifice.
  const FaultRun run = RunWithFaults("faults:\n  - kind: parameter\n    key: A_F\n    factor: 0.3\n    start: 20 ms\n");
  ExpectUntouchedBefore(run, 200);
  EXPECT_LT(run.rows.rows[900].x[kSupplyPressure], Baseline().rows.rows[900].x[kSupplyPressure]);
}

TEST(SensorFaultTest, EachModeChangesTheReadingOnlyInsideItsWindow) {
  const FaultRun run = RunWithFaults(R"(
seed: 5
faults:
  - {kind: sensor, signal: p_B, mode: bias, start: 10 ms, duration: 10 ms, value: 1 bar}
  - {kind: sensor, signal: x_P, mode: scale, start: 10 ms, duration: 10 ms, factor: 2}
  - {kind: sensor, signal: v_P, mode: drift, start: 10 ms, duration: 10 ms, rate: 1 m/s^2}
  - {kind: sensor, signal: p_S, mode: stuck, start: 10 ms, duration: 10 ms}
  - {kind: sensor, signal: x_SV, mode: dropout, start: 10 ms, duration: 10 ms}
  - {kind: sensor, signal: a_P, mode: noise, start: 30 ms, duration: 10 ms, sigma: 1}
  - {kind: sensor, signal: x_PC, mode: spikes, start: 50 ms, duration: 10 ms, amplitude: 1 mm, probability: 0.2}
)");
  ExpectUntouchedBefore(run, 100);
  const auto& rows = run.rows.rows;
  const auto reading_error = [&](std::size_t k, double PlantMeasurement::*field, int state) {
    return rows[k].measurement.*field - rows[k].x[state];
  };
  for (std::size_t k = 100; k < 200; ++k) {
    ASSERT_NEAR(reading_error(k, &PlantMeasurement::p_B, kBrakeChamberPressure), 1e5, 1e-6) << k;
    ASSERT_DOUBLE_EQ(rows[k].measurement.x_P, 2 * rows[k].x[kPistonPosition]) << k;
    ASSERT_NEAR(reading_error(k, &PlantMeasurement::v_P, kPistonVelocity), (static_cast<double>(k) - 100) * 1e-4,
                1e-12);
    ASSERT_EQ(rows[k].measurement.p_S, rows[100].x[kSupplyPressure]) << "stuck at the reading of the onset";
    ASSERT_EQ(rows[k].measurement.x_SV, rows[99].measurement.x_SV) << "dropout holds the last delivered reading";
    ASSERT_EQ(rows[k].faults, 0b11111u);
  }
  for (std::size_t k = 200; k < 300; ++k) {
    ASSERT_EQ(rows[k].measurement.p_B, rows[k].x[kBrakeChamberPressure]) << k;
    ASSERT_EQ(rows[k].measurement.x_SV, rows[k].x[kServoSpoolPosition]) << k;
    ASSERT_EQ(rows[k].measurement.a_P, rows[k].outputs.a_P) << k;
  }
  double noise_sq = 0;
  for (std::size_t k = 300; k < 400; ++k) noise_sq += std::pow(rows[k].measurement.a_P - rows[k].outputs.a_P, 2);
  EXPECT_NEAR(std::sqrt(noise_sq / 100), 1.0, 0.3);
  int spikes = 0;
  for (std::size_t k = 500; k < 600; ++k) {
    const double e = rows[k].measurement.x_PC - rows[k].x[kPressureControlSpoolPosition];
    if (e != 0) {
      ++spikes;
      ASSERT_NEAR(std::abs(e), 1e-3, 1e-12);
    }
  }
  EXPECT_GT(spikes, 5);
  EXPECT_LT(spikes, 40);
}

TEST(BusTriggeredFaultTest, WaitsForItsCommandThenActsForItsDuration) {
  BoundInjector b(R"(
faults:
  - {kind: pad_wear, trigger: bus, shape: step, duration: 10 ms, mu_d: 0.3}
  - {kind: disturbance, trigger: bus, shape: half_sine, duration: 4 ms, amplitude: 200 N}
  - {kind: sensor, signal: p_B, mode: bias, start: 0, value: 1 bar}
)");
  const ParameterSet& set = b.set;
  fault_injection::FaultInjector& injector = b.injector;
  PlantRuntime& runtime = b.runtime;
  injector.Attach(runtime);
  injector.BeginStep(150, runtime);
  EXPECT_EQ(injector.plant().mu_d0, set.plant.mu_d0);
  EXPECT_EQ(injector.active_mask(), 0b100u);
  ASSERT_TRUE(injector.Trigger(0, true, 200));
  ASSERT_TRUE(injector.Trigger(1, true, 250));
  EXPECT_FALSE(injector.Trigger(2, true, 250));  // time-triggered: not for the bus
  EXPECT_FALSE(injector.Trigger(9, true, 250));
  injector.BeginStep(200, runtime);
  EXPECT_EQ(injector.plant().mu_d0, 0.3);
  EXPECT_EQ(injector.active_mask(), 0b101u);
  injector.BeginStep(270, runtime);  // the half-sine's middle: 20 steps into 40
  EXPECT_NEAR(runtime.DisturbanceForceAt(TimeOfStep(270, 100'000)), 200.0, 1e-9);
  injector.BeginStep(300, runtime);  // 10 ms after its start: the wear ended
  EXPECT_EQ(injector.plant().mu_d0, set.plant.mu_d0);
  EXPECT_EQ(injector.active_mask(), 0b100u);
  std::vector<std::string> texts;
  for (const auto& e : injector.TakeEvents()) texts.push_back(e.text);
  EXPECT_THAT(texts,
              ::testing::Contains(HasSubstr("fault command ignored: the scenario has no bus-triggered fault 2")));
  EXPECT_THAT(texts, ::testing::Contains(HasSubstr("fault start: faults[0]")));
  EXPECT_THAT(texts, ::testing::Contains(HasSubstr("fault end: faults[0]")));
}

TEST(BusTriggeredFaultTest, AStopEndsAnOpenEndedFault) {
  BoundInjector b("faults:\n  - {kind: parameter, trigger: bus, key: beta_E, factor: 0.5}\n");
  const double nominal = b.set.plant.beta_E;
  b.injector.Trigger(0, true, 10);
  EXPECT_EQ(b.At(500).beta_E, 0.5 * nominal);
  b.injector.Trigger(0, false, 600);
  EXPECT_EQ(b.At(599).beta_E, 0.5 * nominal);
  EXPECT_EQ(b.At(600).beta_E, nominal);
}

TEST(FaultLogTest, StartsAndEndsAreEvents) {
  const FaultRun run = RunWithFaults(
      "faults:\n  - {name: kick, kind: disturbance, shape: pulse, start: 20 ms, duration: 5 ms, amplitude: 100}\n");
  std::vector<std::string> texts;
  for (const SessionEvent& e : run.result.events) texts.push_back(std::to_string(e.step) + " " + e.what);
  EXPECT_THAT(texts, ::testing::ElementsAre(HasSubstr("200 fault start: kick (disturbance pulse 100 N)"),
                                            HasSubstr("250 fault end: kick")));
}

TEST(FaultCliTest, SameScenarioAndSeedGiveAByteIdenticalTrace) {
  testing::TempDir dir;
  const std::string scenario = dir / "s.yaml";
  testing::WriteFile(scenario, R"(
seed: 11
faults:
  - {kind: disturbance, shape: random, start: 10 ms, end: 90 ms, width: 4 ms, count: 4, amplitude: 300}
  - {kind: sensor, signal: a_P, mode: noise, start: 0, sigma: 0.2}
)");
  for (const char* out : {"a", "b"}) {
    const auto r = testing::RunHehpaEmu({"sim", "--scenario", scenario, "--out", dir / out});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const std::string a = testing::ReadFile(dir / "a/trace.csv");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, testing::ReadFile(dir / "b/trace.csv"));
  const auto summary = nlohmann::json::parse(testing::ReadFile(dir / "a/summary.json"));
  EXPECT_EQ(summary["run"]["scenario"]["seed"], 11);
}

TEST(FaultCliTest, BadScenarioExitsTwoBeforeRunning) {
  testing::TempDir dir;
  testing::WriteFile(dir / "s.yaml", "faults:\n  - {kind: pad_wear, shape: step, mu_d: 7}\n");
  const auto r = testing::RunHehpaEmu({"sim", "--scenario", dir / "s.yaml", "--out", dir / "out"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("'mu_d' = 7 is out of range [0, 2]"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out/trace.csv"));
}

TEST(FaultCliTest, EveryShippedScenarioLoadsAndValidates) {
  for (const auto& entry : std::filesystem::directory_iterator(testing::SourcePath("profiles/scenarios"))) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(fault_injection::LoadFaultScenario(entry.path().string())) << entry.path();
  }
}

// A fault's target is held to the cross-key constraints --set is: a_R = 0.5 m above a_P is refused
// when the scenario is bound, not run with a plant that has no meaning.
TEST(ParameterFaultTest, TargetsAreHeldToTheCrossKeyConstraints) {
  const auto error_of = [](const std::string& yaml) {
    try {
      BoundInjector b(yaml);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error_of("faults:\n  - {kind: parameter, key: a_R, value: 0.5, start: 10 ms}\n"),
              HasSubstr("t: faults[0]: at its target the parameters: 'plant.a_R' = 0.5 must be below 'plant.a_P'"));
  EXPECT_THAT(error_of("faults:\n  - {kind: parameter, key: H_S, factor: 1e3, start: 10 ms}\n"),
              HasSubstr("'plant.H_S'"));
  EXPECT_EQ(error_of("faults:\n  - {kind: parameter, key: a_R, factor: 0.5, start: 10 ms}\n"), "");
}

}  // namespace
}  // namespace hehpa
