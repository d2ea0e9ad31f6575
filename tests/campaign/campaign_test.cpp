// SPDX-License-Identifier: Apache-2.0
// Fault campaigns: spec expansion and validation, and the runner's promises: every run once, whole
// lines after a kill -9, --resume without loss or repeat, shards that add up to the whole campaign,
// a crashing run recorded as failed.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "hehpa/campaign/campaign.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/parameter_set.h"
#include "junit_reader.h"
#include "test_support.h"

namespace hehpa {
namespace {

using ::testing::HasSubstr;
using json = nlohmann::ordered_json;

const char* kGridSpec = R"(
name: grid
faults:
  - {kind: pad_wear, shape: ramp, start: 20 ms, ramp: 20 ms, mu_d: 0.3}
vary:
  axes:
    - {path: "faults[0].mu_d", values: [0.2, 0.3, 0.4]}
    - {path: "faults[0].ramp", range: [10 ms, 30 ms], steps: 3}
    - {path: controller, values: [ftsmc, smc]}
acceptance:
  settle_after: 20 ms
  a_error_max: 4 m/s^2
)";

std::string ErrorOf(const std::string& yaml) {
  try {
    fault_injection::ParseCampaignSpec(yaml, "c.yaml", "", CheckParameterOverrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(CampaignSpecTest, GridCrossesTheAxesLastFastest) {
  const fault_injection::CampaignSpec spec =
      fault_injection::ParseCampaignSpec(kGridSpec, "c.yaml", "", CheckParameterOverrides);
  ASSERT_EQ(fault_injection::RunCount(spec), 18);
  const fault_injection::CampaignRun run = fault_injection::MaterializeRun(spec, 7);
  // Index 7: mu_d digit 7 / 6 = 1, ramp digit (7 / 2) % 3 = 0, controller 7 % 2 = 1.
  EXPECT_EQ(run.values[0].second, "0.3");
  EXPECT_EQ(run.values[1].second, "10 ms");
  EXPECT_EQ(run.controller, "smc");
  const fault_injection::FaultScenario scenario = fault_injection::ParseFaultScenario(run.scenario_yaml, "run 7");
  EXPECT_DOUBLE_EQ(std::get<fault_injection::PadWearFault>(scenario.faults[0].what).ramp_s, 0.01);
  std::set<std::vector<std::pair<std::string, std::string>>> distinct;
  for (std::int64_t i = 0; i < 18; ++i) distinct.insert(fault_injection::MaterializeRun(spec, i).values);
  EXPECT_EQ(distinct.size(), 18u);
}

TEST(CampaignSpecTest, RandomSamplingIsSeededPerRun) {
  const std::string yaml = R"(
faults: [{kind: disturbance, shape: pulse, start: 30 ms, duration: 5 ms, amplitude: 100}]
vary:
  mode: random
  samples: 50
  seed: 9
  axes:
    - {path: "faults[0].amplitude", range: [100 N, 500 N]}
    - {path: seed, values: [1, 2, 3]}
)";
  const fault_injection::CampaignSpec a = fault_injection::ParseCampaignSpec(yaml, "a", ""),
                                      b = fault_injection::ParseCampaignSpec(yaml, "b", "");
  EXPECT_EQ(fault_injection::RunCount(a), 50);
  for (std::int64_t i = 0; i < 50; ++i) {
    const auto ra = fault_injection::MaterializeRun(a, i), rb = fault_injection::MaterializeRun(b, i);
    EXPECT_EQ(ra.scenario_yaml, rb.scenario_yaml);
    const double amplitude = std::stod(ra.values[0].second);
    EXPECT_GE(amplitude, 100);
    EXPECT_LE(amplitude, 500);
  }
  EXPECT_NE(fault_injection::MaterializeRun(a, 0).values, fault_injection::MaterializeRun(a, 1).values);
}

TEST(CampaignSpecTest, AControllerOnTheBusIsAMapWithItsCommandAndTransport) {
  const fault_injection::CampaignSpec in_process = fault_injection::ParseCampaignSpec("controller: smc\n", "c", "");
  EXPECT_EQ(in_process.controller, "smc");
  EXPECT_FALSE(in_process.bus_controller);
  const fault_injection::CampaignSpec on_bus = fault_injection::ParseCampaignSpec(
      "controller: {command: 'fw --can {iface}', transport: can, mode: realtime, timeout: 500 ms}\n", "c", "");
  ASSERT_TRUE(on_bus.bus_controller);
  EXPECT_EQ(on_bus.bus_controller->command, "fw --can {iface}");
  EXPECT_EQ(on_bus.bus_controller->transport, "can");
  EXPECT_EQ(on_bus.bus_controller->mode, "realtime");
  EXPECT_DOUBLE_EQ(*on_bus.bus_controller->timeout_s, 0.5);
  EXPECT_EQ(on_bus.controller, "ftsmc");  // what {controller} becomes
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: seed, values: [1, 2]}\n    - {path: seed, values: [3]}\n"),
              HasSubstr("vary.axes[1]: 'path' = 'seed' is vary.axes[0]'s path too"));
  EXPECT_THAT(ErrorOf("name: a\nname: b\n"), HasSubstr("key 'name' appears twice"));
  // A value listed twice ran every run twice.
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - path: seed\n      values: [1, 2, 1]\n"),
              HasSubstr("vary.axes[0] (line 4): 'values' lists '1' twice"));
  EXPECT_THAT(ErrorOf("controller: {command: fw}\n"), HasSubstr("controller (line 1): 'transport' is required"));
  EXPECT_THAT(ErrorOf("controller: {command: fw, transport: lin}\n"), HasSubstr("'transport' = 'lin' is not one of"));
  EXPECT_THAT(ErrorOf("controller: {transport: can}\n"), HasSubstr("'command' is required"));
  EXPECT_THAT(ErrorOf("controller: {command: fw, transport: can, mode: fast}\n"), HasSubstr("'mode' = 'fast'"));
  EXPECT_THAT(ErrorOf("controller: {command: fw, transport: can, iface: vcan0}\n"), HasSubstr("unknown key 'iface'"));
}

TEST(CampaignSpecTest, ValveElectronicsIsOnOrOff) {
  EXPECT_FALSE(fault_injection::ParseCampaignSpec("controller: ftsmc\n", "c", "").valve_electronics);
  EXPECT_TRUE(fault_injection::ParseCampaignSpec("valve_electronics: on\n", "c", "").valve_electronics);
  EXPECT_TRUE(
      fault_injection::ParseCampaignSpec(
          "valve_electronics: on\ncontroller: {command: 'fw --valve-electronics on', transport: can}\n", "c", "")
          .valve_electronics);
  EXPECT_THAT(ErrorOf("valve_electronics: maybe\n"), HasSubstr("'valve_electronics' expects true or false"));
}

// A range's values are whole numbers where the path takes them (seed, count, burst, an integer
// parameter) and real numbers everywhere else, however its ends are written: [0, 1] in 3 steps for a
// friction coefficient is 0, 0.5, 1, not 0, 1, 1.
TEST(CampaignSpecTest, RangeValuesAreWholeNumbersOnlyWhereThePathTakesThem) {
  const auto values_of = [](const std::string& yaml) {
    const fault_injection::CampaignSpec spec = fault_injection::ParseCampaignSpec(
        yaml, "c.yaml", "", CheckParameterOverrides, [](const std::string& key) { return IsIntegerParameter(key); });
    std::vector<std::string> out;
    for (std::int64_t i = 0; i < fault_injection::RunCount(spec); ++i) {
      out.push_back(fault_injection::MaterializeRun(spec, i).values[0].second);
    }
    return out;
  };
  const std::string wear = "faults: [{kind: pad_wear, shape: ramp, ramp: 20 ms, mu_d: 0.3}]\nvary:\n";
  EXPECT_EQ(values_of(wear + "  axes:\n    - {path: \"faults[0].mu_d\", range: [0, 1], steps: 3}\n"),
            (std::vector<std::string>{"0", "0.5", "1"}));
  EXPECT_EQ(values_of(wear + "  axes:\n    - {path: \"faults[0].ramp\", range: [5 ms, 60 ms], steps: 4}\n"),
            (std::vector<std::string>{"5 ms", "23.333333333333332 ms", "41.666666666666664 ms", "60 ms"}));
  EXPECT_EQ(values_of("vary:\n  axes:\n    - {path: seed, range: [1, 7], steps: 4}\n"),
            (std::vector<std::string>{"1", "3", "5", "7"}));
  EXPECT_EQ(values_of("vary:\n  axes:\n    - {path: set.solver.substeps, range: [1, 3], steps: 3}\n"),
            (std::vector<std::string>{"1", "2", "3"}));
  // Whole numbers are written as integers: 1000000 was "1e+06", which the seed then refused (the
  // campaign benchmark's spec failed at load).
  EXPECT_EQ(values_of("vary:\n  axes:\n    - {path: seed, range: [1, 1000000], steps: 2}\n"),
            (std::vector<std::string>{"1", "1000000"}));
  EXPECT_NO_THROW(fault_injection::LoadCampaignSpec(testing::SourcePath("bench/campaign-1000.yaml"),
                                                    CheckParameterOverrides,
                                                    [](const std::string& key) { return IsIntegerParameter(key); }));
  // At random: uniform over the whole numbers (both ends as likely as the rest), reals elsewhere, and
  // never -0 beside 0.
  std::map<std::string, int> seeds;
  for (const std::string& v : values_of("vary:\n  mode: random\n  samples: 3000\n  axes:\n"
                                        "    - {path: seed, range: [1, 3]}\n")) {
    ++seeds[v];
  }
  ASSERT_EQ(seeds.size(), 3u);
  for (const auto& [value, count] : seeds) EXPECT_NEAR(count, 1000, 120) << value;
  const std::string bias =
      "faults: [{kind: sensor, signal: p_B, mode: bias, value: 1 bar}]\nvary:\n  mode: random\n  samples: 200\n"
      "  axes:\n    - {path: \"faults[0].value\", range: [-5 bar, 5 bar]}\n";
  std::set<std::string> biases;
  for (const std::string& v : values_of(bias)) biases.insert(v);
  EXPECT_EQ(biases.size(), 200u);  // real values, not 11 whole bars
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: seed, range: [0.5, 3], steps: 2}\n"),
              HasSubstr("'seed' takes whole numbers, so the ends must be whole numbers"));
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: seed, range: [1, 2], steps: 3}\n"),
              HasSubstr("the range holds only 2 (the grid would repeat runs)"));
  EXPECT_THAT(ErrorOf(wear + "  axes:\n    - {path: \"faults[0].mu_d\", range: [0.2, 0.2], steps: 3}\n"),
              HasSubstr("has one value: give 'steps: 1'"));
}

TEST(CampaignSpecTest, RejectsBadSpecsNamingTheKeyAndValue) {
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: \"faults[0].mu_d\", values: [0.1]}\n"),
              HasSubstr("the scenario has no fault 0"));
  EXPECT_THAT(ErrorOf(std::string(kGridSpec) + "bogus: 1\n"), HasSubstr("unknown key 'bogus'"));
  EXPECT_THAT(ErrorOf("faults: [{kind: pad_wear, shape: step, mu_d: 0.3}]\nvary:\n  axes:\n"
                      "    - {path: \"faults[0].mu_d\", values: [0.2, 9]}\n"),
              HasSubstr("'mu_d' = 9 is out of range [0, 2]"));
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: weather, values: [rain]}\n"),
              HasSubstr("'path' = 'weather' is not one of"));
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: controller, values: [pid]}\n"),
              HasSubstr("controller = 'pid' is not one of"));
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: set.plant.m_P, values: [-1]}\n"),
              HasSubstr("'plant.m_P' = -1 is out of range"));
  EXPECT_THAT(ErrorOf("vary:\n  axes:\n    - {path: seed, range: [1, 5]}\n"), HasSubstr("needs 'steps'"));
  EXPECT_THAT(ErrorOf("vary:\n  mode: random\n  axes:\n    - {path: seed, values: [1]}\n"),
              HasSubstr("needs 'samples'"));
  EXPECT_THAT(ErrorOf("acceptance:\n  a_error_max: 3 bar\n"), HasSubstr("unit 'bar' does not measure m/s^2"));
  EXPECT_THAT(ErrorOf("scenario: /nonexistent.yaml\n"),
              HasSubstr("'/nonexistent.yaml': cannot open: No such file or directory"));
  EXPECT_THROW(fault_injection::ParseShard("3/3"), ConfigError);
  EXPECT_THROW(fault_injection::ParseShard("1"), ConfigError);
  EXPECT_EQ(fault_injection::ParseShard("2/5").index, 2);
}

// The results of a directory, keyed by run, without the wall time (the only figure that is not
// deterministic).
std::map<std::int64_t, json> ResultsByRun(const std::string& dir) {
  std::map<std::int64_t, json> out;
  for (json line : ReadCampaignResults(dir + "/results.jsonl", false)) {
    line.erase("wall_ms");
    const std::int64_t run = line["run"].get<std::int64_t>();
    EXPECT_TRUE(out.emplace(run, line).second) << "run " << run << " twice in " << dir;
  }
  return out;
}

class CampaignCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_ = dir_ / "grid.yaml";
    testing::WriteFile(spec_, kGridSpec);
  }
  testing::TempDir dir_;
  std::string spec_;
};

TEST_F(CampaignCliTest, EveryRunOnceWithAReportThatReplaysTheFailures) {
  const auto r = testing::RunHehpaEmu({"campaign", spec_, "--jobs", "2", "--out", dir_ / "all", "--no-plots"});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 6) << r.err;
  const auto results = ResultsByRun(dir_ / "all");
  ASSERT_EQ(results.size(), 18u);
  EXPECT_EQ(results.begin()->first, 0);
  EXPECT_EQ(results.rbegin()->first, 17);
  std::size_t failing = 0;
  for (const auto& [run, line] : results) {
    failing += line["verdict"] != "pass";
    EXPECT_EQ(line["figures"]["rows"], 1001);
  }
  // mu_d 0.2 drives the brake into saturation: some runs fail, and their replay is printed.
  ASSERT_GT(failing, 0u);
  EXPECT_EQ(r.exit_code, 6);
  EXPECT_THAT(r.out, HasSubstr("--replay 0 --out"));
  EXPECT_THAT(testing::ReadFile(dir_ / "all/report.html"), HasSubstr("--replay 0"));

  // The replay of run 0 reproduces its figures exactly.
  const auto replay =
      testing::RunHehpaEmu({"campaign", spec_, "--replay", "0", "--out", dir_ / "replay", "--no-plots"});
  ASSERT_EQ(replay.exit_code, 6) << replay.err;
  json replayed = json::parse(testing::ReadFile(dir_ / "replay/result.json"));
  replayed.erase("wall_ms");
  EXPECT_EQ(replayed, results.at(0));
  EXPECT_EQ(testing::ReadTrace(dir_ / "replay/trace.csv").rows(), 1001u);
}

// Under Slurm or CI standard error is a file: progress comes as timestamped lines, every N runs here;
// -q leaves only warnings and errors; -v adds each run as it ends.
TEST_F(CampaignCliTest, ProgressOffATerminalIsATimestampedLineEveryNRunsAndQuietHasNone) {
  const auto r = testing::RunHehpaEmu(
      {"campaign", spec_, "--out", dir_ / "a", "--no-plots", "--worst", "0", "--progress-every", "6runs"});
  ASSERT_EQ(r.exit_code, 6) << r.err;
  std::size_t lines = 0;
  for (const char* expected :
       {"campaign: 6/18 runs (33 %)", "campaign: 12/18 runs (67 %)", "campaign: 18/18 runs (100 %)"}) {
    EXPECT_THAT(r.err, HasSubstr(expected));
  }
  std::istringstream err(r.err);
  for (std::string line; std::getline(err, line);) {
    if (line.find("runs (") == std::string::npos) continue;
    ++lines;
    // 2026-12-18T12:00:00.123Z hehpa-emu: campaign: 6/18 runs (33 %), 4 passed, 2 failed, ...
    EXPECT_EQ(line.size() > 25 ? line.substr(10, 1) + line.substr(23, 2) : "", "TZ ") << line;
    EXPECT_THAT(line, HasSubstr("passed,"));
    EXPECT_THAT(line, HasSubstr("ETA"));
  }
  EXPECT_EQ(lines, 3u) << r.err;

  const auto quiet = testing::RunHehpaEmu({"campaign", spec_, "--out", dir_ / "q", "--no-plots", "--worst", "0", "-q"});
  ASSERT_EQ(quiet.exit_code, 6) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  const auto verbose =
      testing::RunHehpaEmu({"-v", "campaign", spec_, "--out", dir_ / "v", "--no-plots", "--worst", "0"});
  ASSERT_EQ(verbose.exit_code, 6) << verbose.err;
  EXPECT_THAT(verbose.err, HasSubstr("debug: campaign: run 17 "));

  for (const char* bad : {"5", "0runs", "1.5runs", "-3s", "2 h", "1e9s"}) {
    const auto refused =
        testing::RunHehpaEmu({"campaign", spec_, "--out", dir_ / "bad", "--no-plots", "--progress-every", bad});
    EXPECT_EQ(refused.exit_code, 2) << bad;
    EXPECT_THAT(refused.err, HasSubstr("--progress-every")) << bad;
    EXPECT_FALSE(std::filesystem::exists(dir_ / "bad/results.jsonl")) << bad;
  }
}

TEST_F(CampaignCliTest, AValveElectronicsCampaignRunIsTheSimWithValveElectronics) {
  testing::WriteFile(dir_ / "ve.yaml",
                     "controller: ftsmc\nio_us: 1000\nvalve_electronics: on\nduration: 30 ms\n"
                     "set: {controller.T_s: 0.001}\n");
  const auto replay =
      testing::RunHehpaEmu({"campaign", dir_ / "ve.yaml", "--replay", "0", "--out", dir_ / "replay", "--no-plots"});
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  const auto sim =
      testing::RunHehpaEmu({"sim", "--io-us", "1000", "--valve-electronics", "on", "--set", "controller.T_s=0.001",
                            "--duration", "0.03", "--disturbance", "off", "--out", dir_ / "sim"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_TRUE(testing::SameCommonColumns(dir_ / "sim/trace.csv", dir_ / "replay/trace.csv", 301, 20));
}

TEST_F(CampaignCliTest, ShardsAddUpToTheWholeCampaignRunForRun) {
  ASSERT_EQ(testing::RunHehpaEmu({"campaign", spec_, "-j", "2", "--out", dir_ / "all", "--no-plots"}).exit_code, 6);
  std::vector<std::string> merge = {"merge", "--out", dir_ / "merged", "--no-plots"};
  for (int i = 0; i < 3; ++i) {
    const std::string out = dir_ / ("shard" + std::to_string(i));
    const auto r = testing::RunHehpaEmu(
        {"campaign", spec_, "--shard", std::to_string(i) + "/3", "-j", "1", "--out", out, "--no-plots"});
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 6) << r.err;
    EXPECT_EQ(ResultsByRun(out).size(), 6u);
    merge.push_back(out);
  }
  const auto r = testing::RunHehpaEmu(merge);
  ASSERT_EQ(r.exit_code, 6) << r.err;
  EXPECT_EQ(ResultsByRun(dir_ / "merged"), ResultsByRun(dir_ / "all"));
  EXPECT_THAT(r.out, HasSubstr("18 of 18 runs"));
  // One shard given twice (here through another spelling of its path) was merged with itself.
  const auto twice = testing::RunHehpaEmu(
      {"merge", "--out", dir_ / "twice", "--no-plots", dir_ / "shard0", dir_.path().string() + "/./shard0"});
  EXPECT_EQ(twice.exit_code, 2) << twice.err;
  EXPECT_THAT(twice.err, HasSubstr("shard0' is given twice"));
}

TEST_F(CampaignCliTest, AResultsLineForARunTheCampaignDoesNotHaveIsRefused) {
  // A line for run 5000 of an 18-run campaign was counted in the report ("19 of 18 runs").
  const std::string out = dir_ / "foreign";
  ASSERT_NE(testing::RunHehpaEmu({"campaign", spec_, "--out", out, "--no-plots"}).exit_code, 2);
  ASSERT_EQ(ReadCampaignResults(out + "/results.jsonl", false).size(), 18u);
  const std::string before = testing::ReadFile(out + "/results.jsonl");
  testing::WriteFile(out + "/results.jsonl", before + "{\"run\":5000,\"verdict\":\"pass\"}\n");
  const auto r = testing::RunHehpaEmu({"campaign", spec_, "--resume", "--out", out, "--no-plots"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, HasSubstr("line 19 is for run 5000, and the campaign's runs are 0 to 17"));
  // A line with a verdict no run is given was counted as a failure, and --resume skipped its run.
  testing::WriteFile(out + "/results.jsonl", before + "{\"run\":3,\"verdict\":\"maybe\"}\n");
  const auto maybe = testing::RunHehpaEmu({"campaign", spec_, "--resume", "--out", out, "--no-plots"});
  EXPECT_EQ(maybe.exit_code, 2) << maybe.err;
  EXPECT_THAT(maybe.err, HasSubstr("line 19 has verdict \"maybe\", not one a run is given"));
}

TEST_F(CampaignCliTest, ResumeAfterKillNineRunsEachMissingRunExactlyOnce) {
  // Long enough runs that the kill lands in the middle: 0.5 s of plant time each.
  testing::WriteFile(spec_, std::string(kGridSpec) + "duration: 0.5 s\n");
  const std::string out = dir_ / "killed";
  {
    testing::BackgroundProcess campaign(HEHPA_EMU_PATH, {"campaign", spec_, "-j", "2", "--out", out, "--no-plots"});
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = testing::ReadFile(out + "/results.jsonl");
      if (std::count(text.begin(), text.end(), '\n') >= 4) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_EQ(kill(campaign.pid(), SIGKILL), 0);
    campaign.Wait();
  }
  const std::size_t before = ReadCampaignResults(out + "/results.jsonl", false).size();
  ASSERT_GE(before, 4u);
  ASSERT_LT(before, 18u) << "the campaign finished before the kill; make the runs longer";
  // A kill in mid-write leaves at most a torn last line: make one, as the worst case.
  {
    std::FILE* f = std::fopen((out + "/results.jsonl").c_str(), "a");
    std::fputs("{\"run\":17,\"values\":{\"faults[0].mu", f);
    std::fclose(f);
  }
  const auto resumed = testing::RunHehpaEmu({"campaign", spec_, "-j", "2", "--out", out, "--resume", "--no-plots"});
  ASSERT_TRUE(resumed.exit_code == 0 || resumed.exit_code == 6) << resumed.err;
  EXPECT_THAT(resumed.err, HasSubstr("resuming: " + std::to_string(before) + " runs already done"));
  const auto results = ResultsByRun(out);  // fails on any run seen twice
  EXPECT_EQ(results.size(), 18u);
  // Without --resume, a folder with results is not overwritten.
  const auto again = testing::RunHehpaEmu({"campaign", spec_, "--out", out, "--no-plots"});
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_THAT(again.err, HasSubstr("already holds campaign results"));
}

TEST_F(CampaignCliTest, ACrashingRunIsRecordedAsFailedAndTheRestCarryOn) {
  setenv("HEHPA_CAMPAIGN_CRASH_RUN", "4", 1);
  const auto r = testing::RunHehpaEmu({"campaign", spec_, "-j", "2", "--out", dir_ / "c", "--no-plots"});
  unsetenv("HEHPA_CAMPAIGN_CRASH_RUN");
  EXPECT_EQ(r.exit_code, 6) << r.err;
  const auto results = ResultsByRun(dir_ / "c");
  ASSERT_EQ(results.size(), 18u);
  EXPECT_EQ(results.at(4)["verdict"], "crashed");
  EXPECT_THAT(results.at(4)["message"].get<std::string>(), HasSubstr("signal 6"));
  EXPECT_EQ(results.at(4)["values"]["controller"], "ftsmc");  // described from the spec
  EXPECT_EQ(results.at(5)["figures"]["rows"], 1001);
}

TEST_F(CampaignCliTest, RunsPastTheirTimeoutAreKilledAndFreshWorkersTakeTheRest) {
  // 60 s runs (about a second each: a 5 s run could finish inside the timeout on a fast machine) under
  // a 50 ms timeout, on 2 workers: each run's worker is killed, the run recorded as a timeout, and a
  // new worker takes the next run until all four are done.
  testing::WriteFile(
      dir_ / "long.yaml",
      "name: long\nduration: 60 s\nvary:\n  axes:\n    - {path: controller, values: [ftsmc, smc]}\n    - "
      "{path: seed, values: [1, 2]}\n");
  const auto r = testing::RunHehpaEmu(
      {"campaign", dir_ / "long.yaml", "-j", "2", "--run-timeout", "0.05", "--out", dir_ / "t", "--no-plots"});
  EXPECT_EQ(r.exit_code, 6) << r.err;
  const auto results = ResultsByRun(dir_ / "t");
  ASSERT_EQ(results.size(), 4u);
  for (const auto& [run, line] : results) {
    EXPECT_EQ(line["verdict"], "timeout") << run;
    EXPECT_THAT(line["message"].get<std::string>(), HasSubstr("killed after 0.05 s"));
    // The report does not run a hung run again in its own process (without a timeout) for its trace.
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(dir_ / "t") / "worst" / ("run-" + std::to_string(run))));
  }
}

TEST_F(CampaignCliTest, AResumeBesideARunningCampaignIsRefusedAndAddsNothing) {
  // A second `campaign --resume` on a running campaign's directory used to run alongside it (duplicate
  // lines, "1847 of 1000 runs"); now it is refused with exit 2 naming the holder.
  testing::WriteFile(dir_ / "long.yaml",
                     "name: long\nduration: 5 s\nvary:\n  axes:\n    - {path: seed, values: [1, 2, 3, 4]}\n");
  const std::string out = dir_ / "running";
  testing::BackgroundProcess first(HEHPA_EMU_PATH,
                                   {"campaign", dir_ / "long.yaml", "-j", "1", "--out", out, "--no-plots"});
  bool held = false;
  for (int i = 0; i < 500 && !held; ++i) {
    held = !testing::ReadFile(out + "/.hehpa.lock").empty();
    if (!held) usleep(10'000);
  }
  ASSERT_TRUE(held);
  const auto second = testing::RunHehpaEmu({"campaign", dir_ / "long.yaml", "--resume", "--out", out, "--no-plots"});
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_THAT(second.err, HasSubstr("in use by another hehpa-emu (pid " + std::to_string(first.pid()) + ")"));
  const auto done = first.Wait();
  ASSERT_TRUE(done.exit_code == 0 || done.exit_code == 6) << done.err;
  EXPECT_EQ(ResultsByRun(out).size(), 4u);  // fails on a run seen twice
}

TEST_F(CampaignCliTest, AWorkerKilledFromOutsideIsRecordedAsKilledAndResumeRunsItAgain) {
  // SIGKILL to a worker (what the OOM killer or a scheduler does) is not the run's fault: `killed`,
  // not `crashed`; the campaign goes on with a fresh worker, and --resume runs that run again.
  testing::WriteFile(dir_ / "long.yaml",
                     "name: long\nduration: 5 s\nvary:\n  axes:\n    - {path: seed, values: [1, 2, 3]}\n");
  const std::string out = dir_ / "k";
  testing::BackgroundProcess campaign(HEHPA_EMU_PATH,
                                      {"campaign", dir_ / "long.yaml", "-j", "1", "--out", out, "--no-plots"});
  // The campaign's one worker, once it is running run 0.
  pid_t worker = -1;
  for (int i = 0; i < 500 && worker < 0; ++i) {
    const std::string children = testing::ReadFile("/proc/" + std::to_string(campaign.pid()) + "/task/" +
                                                   std::to_string(campaign.pid()) + "/children");
    if (!children.empty()) worker = static_cast<pid_t>(std::stol(children));
    if (worker < 0) usleep(10'000);
  }
  ASSERT_GT(worker, 0);
  usleep(50'000);  // into its run
  ASSERT_EQ(kill(worker, SIGKILL), 0);
  const auto first = campaign.Wait();
  EXPECT_EQ(first.exit_code, 6) << first.err;
  const auto results = ResultsByRun(out);
  ASSERT_EQ(results.size(), 3u);
  EXPECT_EQ(results.at(0)["verdict"], "killed");
  EXPECT_THAT(results.at(0)["message"].get<std::string>(), HasSubstr("signal 9 (Killed) from outside the run"));
  EXPECT_EQ(results.at(1)["verdict"], "pass");  // a fresh worker took the next runs
  EXPECT_EQ(results.at(2)["verdict"], "pass");
  const auto resumed = testing::RunHehpaEmu({"campaign", dir_ / "long.yaml", "--resume", "--out", out, "--no-plots"});
  EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_THAT(resumed.err, HasSubstr("2 runs already done, 1 to go (1 killed from outside, run again)"));
  const auto after = ResultsByRun(out);  // fails on a run seen twice
  ASSERT_EQ(after.size(), 3u);
  EXPECT_EQ(after.at(0)["verdict"], "pass");
  EXPECT_EQ(after.at(0)["figures"]["rows"], 50001);  // the whole run this time
}

TEST_F(CampaignCliTest, SigintStopsStartingRunsLetsTheRunningFinishAndResumeContinues) {
  // Ctrl-C on a campaign: no more runs start, the running ones finish within --stop-grace (or are
  // killed and recorded `killed`), the exit is 130, and --resume runs exactly the rest.
  // 20 s runs (about a second each): at the signal both workers are inside a run.
  testing::WriteFile(dir_ / "long.yaml",
                     "name: long\nduration: 20 s\nvary:\n  axes:\n    - {path: seed, values: [1, 2, "
                     "3, 4, 5, 6, 7, 8]}\n");
  for (const std::string grace : {"30", "0.01"}) {
    SCOPED_TRACE("--stop-grace " + grace);
    const std::string out = dir_ / ("stopped-" + grace);
    testing::BackgroundProcess campaign(HEHPA_EMU_PATH, {"campaign", dir_ / "long.yaml", "-j", "2", "--stop-grace",
                                                         grace, "--out", out, "--no-plots", "--worst", "0"});
    for (int i = 0; i < 1000 && testing::ReadFile(out + "/results.jsonl").empty(); ++i) usleep(10'000);
    ASSERT_EQ(kill(campaign.pid(), SIGINT), 0);
    const auto stopped = campaign.Wait();
    EXPECT_EQ(stopped.exit_code, 130) << stopped.err;
    EXPECT_THAT(stopped.err, HasSubstr("no more runs start"));
    const auto results = ResultsByRun(out);
    ASSERT_GE(results.size(), 1u);
    ASSERT_LT(results.size(), 8u);
    std::size_t killed = 0;
    for (const auto& [run, line] : results) {
      killed += line["verdict"] == "killed";
      EXPECT_TRUE(line["verdict"] == "pass" || line["verdict"] == "killed") << line.dump();
    }
    if (grace == "30") {
      EXPECT_EQ(killed, 0u);  // they all had the time to finish
    } else {
      EXPECT_GT(killed, 0u);  // the ones running were killed, to be run again
    }
    const auto resumed = testing::RunHehpaEmu(
        {"campaign", dir_ / "long.yaml", "--resume", "-j", "2", "--out", out, "--no-plots", "--worst", "0"});
    EXPECT_EQ(resumed.exit_code, 0) << resumed.err;
    const auto all = ResultsByRun(out);  // fails on a run seen twice
    ASSERT_EQ(all.size(), 8u);
    for (const auto& [run, line] : all) EXPECT_EQ(line["verdict"], "pass") << run;
  }
}

TEST_F(CampaignCliTest, SpecWideErrorsAreRefusedAtLoadNotRunByRun) {
  // A spec's own parameter file, step or acceptance window that no run can use used to make every run
  // `invalid` (exit 6) or pass every run unjudged; an axis value that breaks a constraint only with
  // the spec's own settings, a missing profile file or a fault that can never act reached the runs.
  // Now each is exit 2 before anything runs, naming the run (or the probe) and the value.
  const std::string seeds = "vary:\n  axes:\n    - {path: seed, values: [1, 2]}\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"params: /nonexistent.json\n" + seeds, "parameter file '/nonexistent.json': cannot open"},
      {"step_us: 33\n" + seeds, "is not a whole number of 33 us I/O steps"},
      {"acceptance: {settle_after: 10 s, a_error_max: 1 m/s^2}\n" + seeds,
       "acceptance 'settle_after' = 10 s is not before the run's end at 0.1 s"},
      // a_R = 0.015 is below the reference a_P (0.0189) but not below this spec's 0.012.
      {"set: {plant.a_P: 0.012}\nvary:\n  axes:\n    - {path: set.plant.a_R, values: [0.005, 0.015]}\n",
       "run 1 (set.plant.a_R=0.015): parameters: 'plant.a_R' = 0.015 must be below 'plant.a_P' = 0.012"},
      // Two random draws from [0.005, 0.0125] may all fall below 0.012: the range's end is probed.
      {"set: {plant.a_P: 0.012}\nvary:\n  mode: random\n  samples: 2\n  axes:\n"
       "    - {path: set.plant.a_R, range: [0.005, 0.0125]}\n",
       "a probe (set.plant.a_R=0.0125): parameters: 'plant.a_R' = 0.0125 must be below"},
      {"vary:\n  axes:\n    - {path: profile, values: [sine, /nonexistent.csv]}\n",
       "run 1 (profile=/nonexistent.csv): CSV file '/nonexistent.csv': cannot open"},
      {"faults: [{kind: pad_wear, shape: step, start: 1 s, mu_d: 0.3}]\n" + seeds,
       "faults[0]: 'start' = 1 s is not before the run's end at 0.1 s: the fault could never act"},
      {"faults: [{kind: pad_wear, shape: step, trigger: bus, mu_d: 0.3}]\n" + seeds,
       "faults[0]: 'trigger: bus' waits for a FaultCommand from a controller on the bus"},
  };
  for (const auto& [spec, message] : cases) {
    SCOPED_TRACE(spec);
    testing::WriteFile(dir_ / "bad.yaml", "name: bad\n" + spec);
    const std::string out = dir_ / "bad";
    const auto r = testing::RunHehpaEmu({"campaign", dir_ / "bad.yaml", "--out", out, "--no-plots"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr("checked before any run on "));
    EXPECT_THAT(r.err, HasSubstr(message));
    EXPECT_FALSE(std::filesystem::exists(out + "/results.jsonl"));
  }
}

TEST_F(CampaignCliTest, AWorkerPoolGivesEachRunTheFiguresItHasAlone) {
  // Runs share a worker process run after run: nothing of one run may reach the next. Every run of
  // the grid on 2 workers has the figures of its replay on its own.
  const auto pooled = testing::RunHehpaEmu({"campaign", spec_, "-j", "2", "--out", dir_ / "p", "--no-plots"});
  ASSERT_TRUE(pooled.exit_code == 0 || pooled.exit_code == 6) << pooled.err;
  const auto results = ResultsByRun(dir_ / "p");
  ASSERT_EQ(results.size(), 18u);
  for (const std::int64_t run : {0, 7, 17}) {
    const std::string out = dir_ / ("alone-" + std::to_string(run));
    const auto alone =
        testing::RunHehpaEmu({"campaign", spec_, "--replay", std::to_string(run), "--out", out, "--no-plots"});
    ASSERT_TRUE(alone.exit_code == 0 || alone.exit_code == 6) << alone.err;
    EXPECT_EQ(json::parse(testing::ReadFile(out + "/result.json"))["figures"], results.at(run)["figures"]) << run;
  }
}

TEST_F(CampaignCliTest, JUnitFileHasATestcasePerRunWithTheFailuresAndErrorsCountedAsCiSystemsReadThem) {
  setenv("HEHPA_CAMPAIGN_CRASH_RUN", "4", 1);
  const auto r = testing::RunHehpaEmu(
      {"campaign", spec_, "-j", "2", "--out", dir_ / "j", "--no-plots", "--worst", "0", "--junit", dir_ / "j.xml"});
  unsetenv("HEHPA_CAMPAIGN_CRASH_RUN");
  EXPECT_EQ(r.exit_code, 6) << r.err;
  const auto results = ResultsByRun(dir_ / "j");
  std::size_t failed = 0;
  for (const auto& [run, line] : results) failed += line["verdict"] == "fail";
  ASSERT_GT(failed, 0u) << "the grid has runs that fail their criteria";
  testing::BackgroundProcess reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir_ / "j.xml"});
  const testing::ProcessResult read = reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_THAT(read.out, HasSubstr("grid 18 " + std::to_string(failed) + " 1\n"));
  // The crashed run is an error of the emulator, named by its axis values, with its replay command.
  EXPECT_THAT(read.out, HasSubstr("run 4: faults[0].mu_d=0.2"));
  EXPECT_THAT(read.out, HasSubstr("| crashed | crashed: the worker died of signal 6"));
  EXPECT_THAT(read.out, HasSubstr("replay: hehpa-emu campaign " + spec_ + " --replay 4"));
  EXPECT_THAT(read.out, HasSubstr("| fail | fail: failed a_error_max"));
  // merge writes the same file for the whole campaign.
  const auto m =
      testing::RunHehpaEmu({"merge", dir_ / "j", "--out", dir_ / "m", "--no-plots", "--junit", dir_ / "m.xml"});
  EXPECT_EQ(m.exit_code, 6) << m.err;
  testing::BackgroundProcess merged_reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir_ / "m.xml"});
  EXPECT_THAT(merged_reader.Wait().out, HasSubstr("grid 18 " + std::to_string(failed) + " 1\n"));
}

TEST_F(CampaignCliTest, BadSpecExitsTwoBeforeRunning) {
  testing::WriteFile(spec_, "vary:\n  axes:\n    - {path: controller, values: [pid]}\n");
  const auto r = testing::RunHehpaEmu({"campaign", spec_, "--out", dir_ / "x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("controller = 'pid'"));
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x/results.jsonl"));
}

TEST_F(CampaignCliTest, AnExternalControllersSetupErrorsExitTwoBeforeAnyRun) {
  const auto expect_setup_error = [&](const std::vector<std::string>& extra, const std::string& named) {
    std::vector<std::string> args = {"campaign", spec_, "--out", dir_ / "x"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = testing::RunHehpaEmu(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_THAT(r.err, HasSubstr(named));
    EXPECT_FALSE(std::filesystem::exists(dir_ / "x/results.jsonl"));
  };
  expect_setup_error({"--controller-cmd", "fw --can {iface}"}, "--controller-cmd needs a bus: --can");
  expect_setup_error({"--can", "vcan0"}, "--can is for runs against --controller-cmd or --controller-attach");
  expect_setup_error({"--controller-cmd", "hehpa-no-such-firmware --can {iface}", "--can", "vcan0"},
                     "command not found: 'hehpa-no-such-firmware'");
  expect_setup_error({"--controller-cmd", "/bin/true --bus {ifce}", "--can", "vcan0"}, "unknown placeholder '{ifce}'");
  expect_setup_error({"--controller-cmd", "/bin/true {iface}", "--can", "vcan0", "--bus-quantization"},
                     "--bus-quantization is for in-process runs");
  expect_setup_error({"--controller-attach"}, "--controller-attach needs the controller's bus");
  expect_setup_error({"--controller-attach", "--can", "vcan0,vcan1"}, "runs one run after another on one bus");
  expect_setup_error({"--controller-attach", "--controller-cmd", "/bin/true", "--can", "vcan0"}, "give one of them");
  expect_setup_error({"--controller-cmd", "/bin/true", "--can", "vcan0", "--dds"}, "one kind of bus");
  expect_setup_error({"--controller-cmd", "/bin/true {dds_domain}", "--dds", "--dds-domain", "230"},
                     "needs domains up to 231");
}

TEST(CampaignShippedTest, EveryShippedCampaignSpecLoadsAndValidates) {
  for (const auto& entry : std::filesystem::directory_iterator(testing::SourcePath("profiles/campaigns"))) {
    if (entry.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(LoadCampaign(entry.path().string())) << entry.path();
  }
}

// An example axis that changes nothing teaches the wrong thing (an accelerometer-noise axis when the
// controller never reads a_P). Along each axis of each shipped campaign, the other axes as in run 0
// (the spec's probe runs), at least one value gives other figures than run 0. The example firmware's
// campaign runs here with the built-in controller in-process.
TEST(CampaignShippedTest, EveryAxisOfEveryShippedCampaignChangesTheOutcome) {
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(testing::SourcePath("profiles/campaigns"))) {
    paths.push_back(entry.path());
  }
  paths.emplace_back(testing::SourcePath("examples/firmware/campaign.yaml"));
  std::size_t specs = 0;
  for (const std::filesystem::path& path : paths) {
    if (path.extension() != ".yaml") continue;
    ++specs;
    const fault_injection::CampaignSpec spec = LoadCampaign(path.string());
    const std::vector<fault_injection::CampaignRun> probes = fault_injection::ProbeRuns(spec);
    ASSERT_FALSE(probes.empty());
    const auto figures = [&](const fault_injection::CampaignRun& run) {
      return ExecuteCampaignRun(spec, run, {}, {})["figures"];
    };
    const json first = figures(probes.front());
    std::map<std::string, std::size_t> tried, changed;
    for (std::size_t i = 1; i < probes.size(); ++i) {
      std::string axis;
      for (std::size_t a = 0; a < spec.axes.size(); ++a) {
        if (probes[i].values[a].second != probes.front().values[a].second) axis = spec.axes[a].path;
      }
      if (axis.empty()) continue;  // a random axis's end that run 0 drew
      ++tried[axis];
      changed[axis] += figures(probes[i]) != first ? 1 : 0;
    }
    for (const fault_injection::CampaignAxis& axis : spec.axes) {
      EXPECT_GT(tried[axis.path], 0u) << path.filename() << ": " << axis.path << " was never varied";
      EXPECT_GT(changed[axis.path], 0u) << path.filename() << ": axis " << axis.path << " changes no figure";
    }
  }
  EXPECT_GE(specs, 5u);
}

}  // namespace
}  // namespace hehpa
