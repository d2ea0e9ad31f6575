// SPDX-License-Identifier: Apache-2.0
// hehpa-emu and hehpa-ctrl as two processes on DDS (label "dds": a private network namespace or
// the loopback-only configuration): the lockstep proof, real time, a hung controller seen through
// liveliness, and configuration errors that name what is wrong.
#include <gtest/gtest.h>

#include <csignal>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "campaign_results.h"
#include "junit_reader.h"
#include "test_support.h"

namespace hehpa {
namespace {

using testing::BackgroundProcess;
using testing::CampaignResultsByRun;
using testing::ProcessResult;
using testing::ReadFile;
using testing::ReadTrace;
using testing::RunHehpaEmu;
using testing::TempDir;

// A domain of its own for every test (see dds_test.cpp: 1..200 there).
std::string Domain(int offset) { return std::to_string(201 + offset); }

TEST(DdsCliTest, LockstepWithHehpaCtrlIsIdenticalToSimWithBusQuantization) {
  TempDir dir;
  const ProcessResult sim = RunHehpaEmu({"sim", "--bus-quantization", "--duration", "0.03", "--out", dir / "sim"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  BackgroundProcess plant(HEHPA_EMU_PATH, {"run", "--dds", "--dds-domain", Domain(0), "--mode", "lockstep",
                                           "--duration", "0.03", "--out", dir / "dds"});
  BackgroundProcess controller(HEHPA_CTRL_PATH,
                               {"--dds", "--dds-domain", Domain(0), "--controller", "ftsmc", "--reference", "bus"});
  const ProcessResult p = plant.Wait(), c = controller.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("301 samples answered, 0 incomplete, 0 without their reference"), std::string::npos) << c.out;
  // DDS carries doubles holding the CAN signals' quantized values: the same run as over CAN.
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "dds/trace.csv", 301, 20));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "dds/summary.json"));
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
  EXPECT_EQ(summary["bus"]["controller_link"], "dds:" + Domain(0));
  EXPECT_EQ(summary["bus"]["dds"]["config"], "built-in loopback configuration");
}

TEST(DdsCliTest, ALockstepRunServedLiveIsTheSameRunAndPublishesASampleEveryLiveHzPeriod) {
  TempDir dir;
  BackgroundProcess plant(
      HEHPA_EMU_PATH, {"run", "--dds", "--dds-domain", Domain(20), "--mode", "lockstep", "--duration", "0.03", "--live",
                       "0", "--live-hz", "1000", "--out", dir / "live"});
  BackgroundProcess controller(HEHPA_CTRL_PATH, {"--dds", "--dds-domain", Domain(20)});
  const ProcessResult p = plant.Wait(), c = controller.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(p.err.find("live view: http://127.0.0.1:"), std::string::npos) << p.err;
  BackgroundProcess plain(HEHPA_EMU_PATH, {"run", "--dds", "--dds-domain", Domain(20), "--mode", "lockstep",
                                           "--duration", "0.03", "--out", dir / "plain"});
  BackgroundProcess controller2(HEHPA_CTRL_PATH, {"--dds", "--dds-domain", Domain(20)});
  ASSERT_EQ(plain.Wait().exit_code, 0);
  ASSERT_EQ(controller2.Wait().exit_code, 0);
  EXPECT_EQ(ReadFile(dir / "live/trace.csv"), ReadFile(dir / "plain/trace.csv"));  // watching changes nothing
  const auto live = nlohmann::json::parse(ReadFile(dir / "live/summary.json"))["live"];
  EXPECT_EQ(live["samples"], 31) << live;  // 0.03 s of 100 us cycles, every 10th from cycle 0
  EXPECT_EQ(live["every_io_cycles"], 10);
  EXPECT_EQ(live["bind"], "127.0.0.1");
  EXPECT_EQ(live["dropped_at_handoff"], 0);
}

TEST(DdsCliTest, LockstepAtA500UsIoCycleIsIdenticalToSimWithBusQuantizationAtIt) {
  TempDir dir;
  const std::vector<std::string> rate = {"--io-us", "500", "--set", "controller.T_s=5e-4"};
  std::vector<std::string> sim = {"sim", "--bus-quantization", "--duration", "0.03", "--out", dir / "sim"};
  sim.insert(sim.end(), rate.begin(), rate.end());
  const ProcessResult s = RunHehpaEmu(sim);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  std::vector<std::string> plant = {"run",      "--dds",      "--dds-domain", Domain(6), "--mode",
                                    "lockstep", "--duration", "0.03",         "--out",   dir / "dds"};
  plant.insert(plant.end(), rate.begin(), rate.end());
  BackgroundProcess plant_process(HEHPA_EMU_PATH, plant);
  BackgroundProcess controller(HEHPA_CTRL_PATH, {"--dds", "--dds-domain", Domain(6), "--step-us", "500", "--set",
                                                 "controller.T_s=5e-4", "--reference", "bus"});
  const ProcessResult p = plant_process.Wait(), c = controller.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("61 samples answered, 0 incomplete, 0 without their reference"), std::string::npos) << c.out;
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "dds/trace.csv", 301, 20));
}

TEST(DdsCliTest, ValveElectronicsAtOneMillisecondIsIdenticalToSimWithBusQuantizationAndAVoltageControllerNeverMatches) {
  TempDir dir;
  const std::vector<std::string> shape = {
      "--io-us", "1000", "--set", "controller.T_s=1e-3", "--valve-electronics", "on", "--duration", "0.03"};
  std::vector<std::string> sim = {"sim", "--bus-quantization", "--out", dir / "sim"};
  sim.insert(sim.end(), shape.begin(), shape.end());
  const ProcessResult s = RunHehpaEmu(sim);
  ASSERT_EQ(s.exit_code, 0) << s.err;
  std::vector<std::string> plant = {"run",    "--dds",    "--dds-domain", Domain(8),
                                    "--mode", "lockstep", "--out",        dir / "dds"};
  plant.insert(plant.end(), shape.begin(), shape.end());
  BackgroundProcess plant_process(HEHPA_EMU_PATH, plant);
  BackgroundProcess controller(HEHPA_CTRL_PATH,
                               {"--dds", "--dds-domain", Domain(8), "--step-us", "1000", "--set", "controller.T_s=1e-3",
                                "--reference", "bus", "--valve-electronics", "on"});
  const ProcessResult p = plant_process.Wait(), c = controller.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("31 samples answered, 0 incomplete, 0 without their reference"), std::string::npos) << c.out;
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "dds/trace.csv", 301, 20));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "dds/summary.json"));
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
  // A controller on the voltage contract writes ValveCommand_, which a plant with valve electronics
  // does not read: the two never connect, and the plant says so instead of running unfed.
  plant = {"run", "--dds", "--dds-domain",  Domain(9), "--mode", "lockstep", "--start-timeout",
           "3",   "--out", dir / "mismatch"};
  plant.insert(plant.end(), shape.begin(), shape.end());
  BackgroundProcess mismatched_plant(HEHPA_EMU_PATH, plant);
  BackgroundProcess voltage_controller(
      HEHPA_CTRL_PATH, {"--dds", "--dds-domain", Domain(9), "--step-us", "1000", "--set", "controller.T_s=1e-3",
                        "--reference", "bus", "--timeout", "5"});
  const ProcessResult mp = mismatched_plant.Wait();
  voltage_controller.Wait();
  EXPECT_EQ(mp.exit_code, 5) << mp.err;
  EXPECT_NE(mp.err.find("no ValveSetpoint_ writer matched"), std::string::npos) << mp.err;
}

TEST(DdsCliTest, CampaignAgainstHehpaCtrlInADomainPerWorkerGivesTheInProcessVerdictsAndFigures) {
  TempDir dir;
  const std::string spec = testing::SourcePath("profiles/campaigns/paper-disturbance.yaml");
  const ProcessResult in_process = RunHehpaEmu({"campaign", spec, "--shard", "0/14", "--bus-quantization", "--worst",
                                                "0", "--no-plots", "--out", dir / "in-process"});
  ASSERT_TRUE(in_process.exit_code == 0 || in_process.exit_code == 6) << in_process.err;
  const std::string controller = std::string(HEHPA_CTRL_PATH) +
                                 " --dds --dds-domain {dds_domain} --step-us {step_us} --params {params}"
                                 " --reference bus --controller {controller}";
  const ProcessResult on_dds =
      RunHehpaEmu({"campaign", spec, "--shard", "0/14", "--controller-cmd", controller, "--dds", "--dds-domain",
                   Domain(10), "--jobs", "2", "--worst", "0", "--no-plots", "--out", dir / "dds"});
  EXPECT_EQ(on_dds.exit_code, in_process.exit_code) << on_dds.err;
  const auto expected = CampaignResultsByRun(dir / "in-process"), got = CampaignResultsByRun(dir / "dds");
  ASSERT_EQ(expected.size(), 3u);
  ASSERT_EQ(got.size(), expected.size());
  std::set<int> domains;
  for (const auto& [run, line] : expected) {
    EXPECT_EQ(got.at(run)["verdict"], line["verdict"]) << "run " << run << ": " << got.at(run).dump();
    // On a difference, what the controller saw (samples incomplete or without their reference).
    EXPECT_EQ(got.at(run)["figures"], line["figures"])
        << "run " << run << ": " << ReadFile(dir / ("dds/runs/run-" + std::to_string(run) + "/controller.stdout"));
    domains.insert(got.at(run)["external_controller"]["dds_domain"].get<int>());
  }
  EXPECT_EQ(domains, (std::set<int>{std::stoi(Domain(10)), std::stoi(Domain(10)) + 1}));
}

TEST(DdsCliTest, ACampaignWithARelativeOutGivesTheControllerPathsItCanOpenFromItsRunFolder) {
  TempDir dir;
  const std::string spec = testing::SourcePath("profiles/campaigns/paper-disturbance.yaml");
  const std::string command = "cd " + dir.path().string() + " && exec " + HEHPA_EMU_PATH + " campaign " + spec +
                              " --shard 0/42 --dds --dds-domain " + Domain(7) + " --worst 0 --no-plots --out rel" +
                              " --controller-cmd '" + HEHPA_CTRL_PATH +
                              " --dds --dds-domain {dds_domain} --params {params} --reference bus'";
  BackgroundProcess campaign("/bin/sh", {"-c", command});
  const ProcessResult r = campaign.Wait();
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 6) << r.err;
  const auto results = CampaignResultsByRun(dir / "rel");
  ASSERT_EQ(results.size(), 1u);
  const auto& line = results.begin()->second;
  EXPECT_TRUE(line["verdict"] == "pass" || line["verdict"] == "fail") << line.dump();
  EXPECT_NE(line["external_controller"]["command"].get<std::string>().find("--params " + dir.path().string() +
                                                                           "/rel/runs/run-0/params.json"),
            std::string::npos)
      << line.dump();
}

TEST(DdsCliTest, RealtimeRunWithHehpaCtrlKeepsEveryStepWithoutAWatchdogTrip) {
  // 1 kHz, no spinning, and a watchdog of 50 ms: two processes and Cyclone's threads share two CPUs in
  // CI, where a process can be off the CPU for a few ms. The protocol is tested here, not the watchdog.
  TempDir dir;
  const std::vector<std::string> rate = {"--step-us", "1000", "--set", "controller.T_s=0.001"};
  std::vector<std::string> plant = {"run",           "--dds",        "--dds-domain",  Domain(1),   "--mode",
                                    "realtime",      "--on-overrun", "warn",          "--spin-us", "0",
                                    "--duration",    "0.2",          "--disturbance", "off",       "--ros2-names",
                                    "--watchdog-ms", "50",           "--out",         dir / "rt"};
  std::vector<std::string> controller = {"--dds", "--dds-domain", Domain(1), "--ros2-names"};
  plant.insert(plant.end(), rate.begin(), rate.end());
  controller.insert(controller.end(), rate.begin(), rate.end());
  BackgroundProcess plant_process(HEHPA_EMU_PATH, plant);
  BackgroundProcess controller_process(HEHPA_CTRL_PATH, controller);
  const ProcessResult p = plant_process.Wait(), c = controller_process.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_EQ(c.exit_code, 0) << c.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "rt/summary.json"));
  EXPECT_EQ(summary["realtime"]["steps"], 200);
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
  EXPECT_EQ(summary["bus"]["dds"]["ros2_names"], true);
  EXPECT_GT(summary["bus"]["links"]["dds:" + Domain(1)]["received"].get<long>(), 150);  // a command a step
  EXPECT_EQ(ReadTrace(dir / "rt/trace.csv").rows(), 201u);
}

TEST(DdsCliTest, AHungControllerIsSeenThroughLivelinessAndThePlantGoesSafe) {
  // The watchdog and the deadline are out of reach (60 s); the controller is stopped (SIGSTOP) during
  // a 2 s real-time run: its liveliness lease (0.5 s) lapses and the plant de-energises the valves.
  TempDir dir;
  const std::vector<std::string> rate = {"--step-us", "1000", "--set", "controller.T_s=0.001"};
  std::vector<std::string> plant = {"run",           "--dds", "--dds-domain", Domain(2), "--mode",     "realtime",
                                    "--on-overrun",  "warn",  "--spin-us",    "0",       "--duration", "2",
                                    "--watchdog-ms", "60000", "--out",        dir / "rt"};
  std::vector<std::string> controller = {"--dds", "--dds-domain", Domain(2)};
  plant.insert(plant.end(), rate.begin(), rate.end());
  controller.insert(controller.end(), rate.begin(), rate.end());
  BackgroundProcess plant_process(HEHPA_EMU_PATH, plant);
  BackgroundProcess controller_process(HEHPA_CTRL_PATH, controller);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // discovery, start, some steps
  ASSERT_EQ(kill(controller_process.pid(), SIGSTOP), 0);
  const ProcessResult p = plant_process.Wait();
  kill(controller_process.pid(), SIGKILL);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "rt/summary.json"));
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 1);
  bool liveliness = false;
  for (const auto& e : summary["events"])
    liveliness |= e["what"].get<std::string>().find("liveliness") != std::string::npos;
  EXPECT_TRUE(liveliness) << summary["events"].dump();
  const auto trace = ReadTrace(dir / "rt/trace.csv");
  EXPECT_EQ(trace["u_s"].back(), 0.0);
  EXPECT_EQ(trace["u_PC"].back(), 0.0);
}

TEST(DdsCliTest, ConfigurationErrorsNameWhatIsWrong) {
  TempDir dir;
  ProcessResult r =
      RunHehpaEmu({"run", "--dds", "--dds-config", dir / "missing.xml", "--mode", "lockstep", "--out", dir / "x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.xml"), std::string::npos) << r.err;

  testing::WriteFile(dir / "bad.xml", "<CycloneDDS><Domain><General><NoSuchElement/></General></Domain></CycloneDDS>");
  r = RunHehpaEmu({"run", "--dds", "--dds-domain", Domain(3), "--dds-config", dir / "bad.xml", "--mode", "lockstep",
                   "--start-timeout", "1", "--out", dir / "x"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("bad.xml"), std::string::npos) << r.err;

  r = RunHehpaEmu({"run", "--mode", "lockstep", "--out", dir / "x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--can IFACE, --dds, or both"), std::string::npos) << r.err;

  r = RunHehpaEmu({"run", "--dds", "--controller-on", "can", "--mode", "lockstep", "--out", dir / "x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--controller-on can"), std::string::npos) << r.err;

  BackgroundProcess both(HEHPA_CTRL_PATH, {"--dds", "--can", "vcan0"});
  r = both.Wait();
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("one transport"), std::string::npos) << r.err;
}

TEST(DdsCliTest, NoControllerIsABusPeerErrorNamingTheTransport) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu(
      {"run", "--dds", "--dds-domain", Domain(4), "--mode", "lockstep", "--start-timeout", "0.5", "--out", dir / "x"});
  EXPECT_EQ(r.exit_code, 5);
  EXPECT_NE(r.err.find("dds:" + Domain(4)), std::string::npos) << r.err;
}

TEST(DdsCliTest, ARunWhoseControllerNeverStartsIsAJUnitFailureAndExitsFive) {
  TempDir dir;
  const ProcessResult r =
      RunHehpaEmu({"run", "--dds", "--dds-domain", Domain(5), "--mode", "lockstep", "--start-timeout", "0.5",
                   "--duration", "0.01", "--out", dir / "run", "--junit", dir / "run.xml"});
  EXPECT_EQ(r.exit_code, 5) << r.err;
  testing::BackgroundProcess reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir / "run.xml"});
  const ProcessResult read = reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_NE(read.out.find("hehpa-emu run 1 1 0\n"), std::string::npos) << read.out;
  EXPECT_NE(read.out.find("| controller_timeout | controller_timeout: "), std::string::npos) << read.out;
}

}  // namespace
}  // namespace hehpa
