// SPDX-License-Identifier: Apache-2.0
// Campaigns against a controller that is a process on the bus (label "vcan": vcan0 and vcan1): the
// same verdicts and figures as in-process with bus quantization, a firmware's crash and hang as
// verdicts of their runs, and setup errors named before any run.
#include <gtest/gtest.h>
#include <gmock/gmock.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "campaign_results.h"
#include "junit_reader.h"
#include "test_support.h"

namespace hehpa {
namespace {

using testing::CampaignResultsByRun;
using ::testing::HasSubstr;
using testing::ProcessResult;
using testing::ReadFile;
using testing::RunHehpaEmu;
using testing::TempDir;
using json = nlohmann::json;

// The reference controller as a user's CI would start it for each run, tracking the plant's Reference.
const std::string kHehpaCtrl = std::string(HEHPA_CTRL_PATH) +
                               " --can {iface} --step-us {step_us} --params {params} --reference bus"
                               " --controller {controller}";

TEST(VcanCampaignTest, RunsAgainstHehpaCtrlOnTwoBusesGiveTheInProcessVerdictsAndFiguresWithBusQuantization) {
  TempDir dir;
  const std::string spec = testing::SourcePath("profiles/campaigns/paper-disturbance.yaml");
  // Every 7th run of the 42: both controllers, every amplitude, each onset.
  const ProcessResult in_process = RunHehpaEmu({"campaign", spec, "--shard", "0/7", "--bus-quantization", "--worst",
                                                "0", "--no-plots", "--out", dir / "in-process"});
  ASSERT_TRUE(in_process.exit_code == 0 || in_process.exit_code == 6) << in_process.err;
  const ProcessResult on_bus = RunHehpaEmu({"campaign", spec, "--shard", "0/7", "--controller-cmd", kHehpaCtrl, "--can",
                                            "vcan0,vcan1", "--worst", "0", "--no-plots", "--out", dir / "bus"});
  EXPECT_EQ(on_bus.exit_code, in_process.exit_code) << on_bus.err;
  const auto expected = CampaignResultsByRun(dir / "in-process"), got = CampaignResultsByRun(dir / "bus");
  ASSERT_EQ(expected.size(), 6u);
  ASSERT_EQ(got.size(), expected.size());
  std::map<std::string, int> interfaces;
  for (const auto& [run, line] : expected) {
    const json& bus = got.at(run);
    EXPECT_EQ(bus["verdict"], line["verdict"]) << "run " << run << ": " << bus.dump();
    EXPECT_EQ(bus["figures"], line["figures"]) << "run " << run;
    EXPECT_EQ(bus["values"], line["values"]) << "run " << run;
    EXPECT_EQ(bus["external_controller"]["exit"], "exit status 0") << bus.dump();
    ++interfaces[bus["external_controller"]["interface"].get<std::string>()];
    // The command as started, its log and the parameter set it was given, in the run's folder.
    const std::string run_dir = dir / ("bus/runs/run-" + std::to_string(run));
    EXPECT_THAT(bus["external_controller"]["command"].get<std::string>(), HasSubstr(run_dir + "/params.json"));
    EXPECT_TRUE(std::filesystem::exists(run_dir + "/controller.stderr"));
    EXPECT_EQ(json::parse(ReadFile(run_dir + "/params.json"))["controller"]["T_s"], 1e-4);
  }
  EXPECT_EQ(interfaces.size(), 2u) << "each worker on its own bus";
}

// Five runs; the "firmware" segfaults on run 3 and hangs on run 4, and is hehpa-ctrl otherwise.
constexpr const char* kFiveRunSpec = R"(
name: five
faults:
  - {kind: disturbance, shape: trapezoid, start: 30 ms, duration: 20 ms, rise: 4 ms, amplitude: 100 N}
vary:
  mode: grid
  axes:
    - {path: "faults[0].amplitude", values: [100 N, 150 N, 200 N, 250 N, 300 N]}
acceptance:
  a_error_max: 5 m/s^2
)";

TEST(VcanCampaignTest, AFirmwareThatCrashesOrHangsFailsThoseRunsOnlyAndResumeRerunsNothing) {
  TempDir dir;
  testing::WriteFile(dir / "five.yaml", kFiveRunSpec);
  const std::string firmware =
      "case {run} in 3) exec sh -c 'echo dying >&2; kill -SEGV $$' ;; 4) exec sleep 60 ;; *) exec " + kHehpaCtrl +
      " ;; esac";
  const std::vector<std::string> args = {"campaign",
                                         dir / "five.yaml",
                                         "--controller-cmd",
                                         firmware,
                                         "--can",
                                         "vcan0,vcan1",
                                         "--controller-timeout",
                                         "5",
                                         "--worst",
                                         "0",
                                         "--no-plots",
                                         "--out",
                                         dir / "out"};
  const ProcessResult first = RunHehpaEmu(args);
  EXPECT_EQ(first.exit_code, 6) << first.err;  // some runs did not pass
  const auto results = CampaignResultsByRun(dir / "out");
  ASSERT_EQ(results.size(), 5u) << first.err;
  for (const auto& [run, line] : results) {
    const std::string verdict = line["verdict"];
    if (run == 3) {
      EXPECT_EQ(verdict, "controller_crashed") << line.dump();
      EXPECT_THAT(line["message"].get<std::string>(), HasSubstr("signal 11"));
      EXPECT_THAT(line["external_controller"]["stderr_tail"].get<std::string>(), HasSubstr("dying"));
    } else if (run == 4) {
      EXPECT_EQ(verdict, "controller_timeout") << line.dump();
      EXPECT_THAT(line["message"].get<std::string>(), HasSubstr("never started the run"));
    } else {
      EXPECT_EQ(verdict, "pass") << line.dump();
    }
  }
  const std::string report = ReadFile(dir / "out/report.txt");
  EXPECT_THAT(report, HasSubstr("controller_crashed: 1"));
  EXPECT_THAT(report, HasSubstr("--controller-cmd"));  // the replay commands run against the controller too
  const ProcessResult resumed = RunHehpaEmu([&] {
    auto a = args;
    a.emplace_back("--resume");
    return a;
  }());
  EXPECT_EQ(resumed.exit_code, 6) << resumed.err;
  EXPECT_EQ(CampaignResultsByRun(dir / "out"), results);
  EXPECT_THAT(resumed.err, HasSubstr("5 runs already done, 0 to go"));
}

// Six runs over two profiles: a box that cannot be told its profile tracks the plant's Reference.
constexpr const char* kTwoProfileSpec = R"(
name: two-profiles
faults:
  - {kind: disturbance, shape: trapezoid, start: 30 ms, duration: 20 ms, rise: 4 ms, amplitude: 100 N}
vary:
  mode: grid
  axes:
    - {path: "faults[0].amplitude", values: [100 N, 200 N, 300 N]}
    - {path: profile, values: [sine, pulse]}
acceptance:
  a_error_max: 5 m/s^2
)";

TEST(VcanCampaignTest, AControllerThatStaysUpServesRunAfterRunOverTwoProfilesWithTheInProcessResults) {
  TempDir dir;
  testing::WriteFile(dir / "six.yaml", kTwoProfileSpec);
  const ProcessResult in_process = RunHehpaEmu(
      {"campaign", dir / "six.yaml", "--bus-quantization", "--worst", "0", "--no-plots", "--out", dir / "in-process"});
  ASSERT_EQ(in_process.exit_code, 0) << in_process.err;
  // One hehpa-ctrl for the whole campaign, as a box on the bench would be, never told the profile; it
  // leaves 3 s after the last run.
  testing::BackgroundProcess box(HEHPA_CTRL_PATH,
                                 {"--can", "vcan0", "--serve", "--reference", "bus", "--timeout", "3"});
  const ProcessResult attached = RunHehpaEmu({"campaign", dir / "six.yaml", "--controller-attach", "--can", "vcan0",
                                              "--worst", "0", "--no-plots", "--out", dir / "attached"});
  const ProcessResult served = box.Wait();
  ASSERT_EQ(attached.exit_code, 0) << attached.err;
  EXPECT_EQ(served.exit_code, 0) << served.err;
  EXPECT_THAT(served.out, HasSubstr("served 6 runs"));
  EXPECT_THAT(served.out, HasSubstr("0 incomplete, 0 without their reference"));
  const auto expected = CampaignResultsByRun(dir / "in-process"), got = CampaignResultsByRun(dir / "attached");
  ASSERT_EQ(got.size(), 6u);
  std::set<std::string> profiles;
  for (const auto& [run, line] : got) profiles.insert(line["profile"].get<std::string>());
  EXPECT_EQ(profiles, (std::set<std::string>{"sine", "pulse"}));
  for (const auto& [run, line] : expected) {
    EXPECT_EQ(got.at(run)["verdict"], line["verdict"]) << "run " << run;
    EXPECT_EQ(got.at(run)["figures"], line["figures"]) << "run " << run;
    EXPECT_EQ(got.at(run)["external_controller"]["attached"], true);
  }
}

// A lost command burst of one step is ridden through; one of ten steps trips the watchdog (2.5 steps).
constexpr const char* kCommandLossSpec = R"(
name: command-loss
duration: 40 ms
faults:
  - {kind: bus, message: command, mode: drop, start: 20 ms, duration: 1 ms}
vary:
  axes:
    - {path: "faults[0].duration", values: [0.1 ms, 1 ms]}
)";

TEST(VcanCampaignTest, BusFaultAxesActOnEachRunsBus) {
  TempDir dir;
  testing::WriteFile(dir / "loss.yaml", kCommandLossSpec);
  const ProcessResult r = RunHehpaEmu({"campaign", dir / "loss.yaml", "--controller-cmd", kHehpaCtrl, "--can",
                                       "vcan0,vcan1", "--worst", "0", "--no-plots", "--out", dir / "out"});
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 6) << r.err;
  const auto results = CampaignResultsByRun(dir / "out");
  ASSERT_EQ(results.size(), 2u);
  EXPECT_EQ(results.at(0)["figures"]["safe_state_entries"], 0) << results.at(0).dump();
  EXPECT_GE(results.at(1)["figures"]["safe_state_entries"].get<int>(), 1) << results.at(1).dump();
  // In-process, the same spec has no bus for its faults: refused at load, before any run.
  const ProcessResult in_process =
      RunHehpaEmu({"campaign", dir / "loss.yaml", "--worst", "0", "--no-plots", "--out", dir / "in-process"});
  EXPECT_EQ(in_process.exit_code, 2);
  EXPECT_THAT(in_process.err, HasSubstr("checked before any run on run 0"));
  EXPECT_THAT(in_process.err, HasSubstr("bus faults need a transport"));
}

TEST(VcanCampaignTest, AMissingInterfaceOrTooFewForTheWorkersIsASetupErrorBeforeAnyRun) {
  TempDir dir;
  const std::string spec = testing::SourcePath("profiles/campaigns/paper-disturbance.yaml");
  const ProcessResult missing = RunHehpaEmu(
      {"campaign", spec, "--controller-cmd", kHehpaCtrl, "--can", "vcan0,hehpa-nocan9", "--out", dir / "a"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("hehpa-nocan9"));
  EXPECT_FALSE(std::filesystem::exists(dir / "a/results.jsonl"));
  const ProcessResult too_few = RunHehpaEmu(
      {"campaign", spec, "--controller-cmd", kHehpaCtrl, "--can", "vcan0,vcan1", "--jobs", "3", "--out", dir / "b"});
  EXPECT_EQ(too_few.exit_code, 2);
  EXPECT_THAT(too_few.err, HasSubstr("--jobs 3 needs as many CAN interfaces"));
}

// The example firmware of examples/firmware: Python on python3-can and python3-canmatrix, written
// from the DBC and the README's E2E rule alone, started per run by the spec's own controller key,
// tracking the Reference of two profiles it is never told.
TEST(VcanCampaignTest, ThePythonExampleFirmwarePassesItsCampaignFromTheSpecsControllerKey) {
  TempDir dir;
  // The spec says `python3`: Debian's, where python3-can and python3-canmatrix are installed.
  const std::string path = std::getenv("PATH") != nullptr ? std::getenv("PATH") : "";
  setenv("PATH", ("/usr/bin:" + path).c_str(), 1);
  const ProcessResult r =
      RunHehpaEmu({"campaign", testing::SourcePath("examples/firmware/campaign.yaml"), "--can", "vcan0,vcan1",
                   "--worst", "0", "--no-plots", "--out", dir / "fw", "--junit", dir / "fw/junit.xml",
                   // Python importing python-can and canmatrix in User Mode Linux on a loaded machine
                   // has taken over 10 s before its first Control(start).
                   "--controller-timeout", "60"});
  setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  const auto results = CampaignResultsByRun(dir / "fw");
  ASSERT_EQ(results.size(), 4u);
  std::set<std::string> profiles, interfaces;
  for (const auto& [run, line] : results) {
    EXPECT_EQ(line["verdict"], "pass") << line.dump();
    EXPECT_LT(line["figures"]["a_error_rms"].get<double>(), 1.0) << line.dump();
    profiles.insert(line["profile"].get<std::string>());
    interfaces.insert(line["external_controller"]["interface"].get<std::string>());
    // Every sample answered with its reference, and not a frame of the plant's rejected by the firmware.
    EXPECT_THAT(ReadFile(dir / ("fw/runs/run-" + std::to_string(run) + "/controller.stdout")),
                HasSubstr("701 samples answered, 0 without their reference; rejected: counter=0 crc=0 length=0"));
  }
  EXPECT_EQ(profiles, (std::set<std::string>{"sine", "pulse"}));
  EXPECT_EQ(interfaces, (std::set<std::string>{"vcan0", "vcan1"}));
  testing::BackgroundProcess reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir / "fw/junit.xml"});
  const ProcessResult read = reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_THAT(read.out, HasSubstr("python-firmware 4 0 0\n"));
}

// --mode realtime: each run paced by the wall clock against the controller, at 50 Hz (User Mode
// Linux has one CPU and slow system calls; the pacing is what is tested, not the tracking).
constexpr const char* kRealtimeSpec = R"(
name: realtime
duration: 200 ms
step_us: 20000
set: {controller.T_s: 0.02}
vary:
  axes:
    - {path: controller, values: [ftsmc, smc]}
)";

TEST(VcanCampaignTest, RealtimeModePacesEveryRunByTheWallClockAndRecordsIt) {
  TempDir dir;
  testing::WriteFile(dir / "rt.yaml", kRealtimeSpec);
  const ProcessResult r = RunHehpaEmu({"campaign", dir / "rt.yaml", "--controller-cmd", kHehpaCtrl, "--can", "vcan0",
                                       "--mode", "realtime", "--worst", "0", "--no-plots", "--out", dir / "rt"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto results = CampaignResultsByRun(dir / "rt");
  ASSERT_EQ(results.size(), 2u);
  for (const auto& [run, line] : results) {
    EXPECT_EQ(line["verdict"], "pass") << line.dump();
    EXPECT_EQ(line["figures"]["rows"], 11) << line.dump();  // t = 0 .. 200 ms, none halted at a deadline
  }
  std::istringstream lines(ReadFile(dir / "rt/results.jsonl"));
  for (std::string text; std::getline(lines, text);) {
    EXPECT_GE(json::parse(text)["wall_ms"].get<double>(), 200.0) << "paced, not as fast as possible: " << text;
  }
  EXPECT_EQ(json::parse(ReadFile(dir / "rt/campaign.json"))["controller"]["mode"], "realtime");
}

}  // namespace
}  // namespace hehpa
