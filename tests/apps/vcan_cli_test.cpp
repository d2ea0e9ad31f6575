// SPDX-License-Identifier: Apache-2.0
// The emulator and the reference controller as two processes on vcan0 (label "vcan"): the lockstep
// proof, the candump log and its replay, real time, and frames from outside the protocol.
#include <gtest/gtest.h>

#include <cctype>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace hehpa {
namespace {

using testing::BackgroundProcess;
using testing::ProcessResult;
using testing::ReadFile;
using testing::ReadTrace;
using testing::RunHehpaEmu;
using testing::TempDir;

constexpr const char* kInterface = "vcan0";

struct BusPair {
  ProcessResult plant, controller;
};

BusPair RunPlantAndController(const std::vector<std::string>& plant_args,
                              const std::vector<std::string>& controller_args,
                              const std::function<void()>& between = nullptr) {
  BackgroundProcess plant(HEHPA_EMU_PATH, plant_args);
  if (between) between();
  BackgroundProcess controller(HEHPA_CTRL_PATH, controller_args);
  BusPair result;
  result.plant = plant.Wait();
  result.controller = controller.Wait();
  return result;
}

TEST(VcanCliTest, LockstepWithHehpaCtrlIsIdenticalToSimWithBusQuantization) {
  TempDir dir;
  const ProcessResult sim = RunHehpaEmu({"sim", "--bus-quantization", "--duration", "0.03", "--out", dir / "sim"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const BusPair run = RunPlantAndController(
      {"run", "--can", kInterface, "--mode", "lockstep", "--duration", "0.03", "--out", dir / "bus"},
      {"--can", kInterface, "--controller", "ftsmc", "--reference", "bus"});
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  ASSERT_EQ(run.controller.exit_code, 0) << run.controller.err;

  // Column for column, in the columns both have (the bus trace has no controller targets), as text:
  // t, the eight states, a_P, u_s, u_PC, Phi_D, a_T, v_T, x_T, p_P, flows.
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "bus/trace.csv", 301, 20));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
}

TEST(VcanCliTest, ValveElectronicsAtOneMillisecondWithHehpaCtrlIsIdenticalToSimWithBusQuantization) {
  // The bench contract: the plant's valves close their spool loops at 100 us, the bus carries spool
  // setpoints (ValveSetpoint) every 1 ms, hehpa-ctrl runs the outer loops only.
  TempDir dir;
  const std::vector<std::string> shape = {"--set", "controller.T_s=1e-3", "--duration", "0.03"};
  std::vector<std::string> sim_args = {"sim",   "--bus-quantization", "--io-us", "1000", "--valve-electronics", "on",
                                       "--out", dir / "sim"};
  sim_args.insert(sim_args.end(), shape.begin(), shape.end());
  const ProcessResult sim = RunHehpaEmu(sim_args);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::vector<std::string> plant_args = {"run",      "--can",   kInterface, "--mode",
                                         "lockstep", "--io-us", "1000",     "--valve-electronics",
                                         "on",       "--out",   dir / "bus"};
  plant_args.insert(plant_args.end(), shape.begin(), shape.end());
  std::vector<std::string> controller_args = {"--can",     kInterface, "--reference",         "bus",
                                              "--step-us", "1000",     "--valve-electronics", "on"};
  controller_args.insert(controller_args.end(), shape.begin(), shape.begin() + 2);
  const BusPair run = RunPlantAndController(plant_args, controller_args);
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  ASSERT_EQ(run.controller.exit_code, 0) << run.controller.err;
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "bus/trace.csv", 301, 20));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
  EXPECT_EQ(summary["run"]["valve_electronics"], true);
}

TEST(VcanCliTest, CanFdPackingWithHehpaCtrlIsIdenticalToSimWithBusQuantizationAndReadsBackWithPythonCan) {
  // --can-fd on both ends: the sensors in one 32-byte FD frame, the reference in one 12-byte frame.
  TempDir dir;
  const ProcessResult sim = RunHehpaEmu({"sim", "--bus-quantization", "--duration", "0.01", "--out", dir / "sim"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const BusPair run = RunPlantAndController({"run", "--can", kInterface, "--can-fd", "--mode", "lockstep", "--duration",
                                             "0.01", "--can-log", dir / "fd.log", "--out", dir / "bus"},
                                            {"--can", kInterface, "--can-fd", "--reference", "bus"});
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  ASSERT_EQ(run.controller.exit_code, 0) << run.controller.err;
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "bus/trace.csv", 101, 20));
  // python-can, a reader no one here wrote, reads the candump log: 101 SensorsFd frames of 32 bytes
  // sent as CAN FD with bit-rate switch, and none of the classic sensor frames.
  testing::BackgroundProcess reader("/usr/bin/python3",
                                    {"-c",
                                     "import sys, can\n"
                                     "n = {}\n"
                                     "for m in can.CanutilsLogReader(sys.argv[1]):\n"
                                     "    k = (m.arbitration_id, m.is_fd, m.bitrate_switch, len(m.data))\n"
                                     "    n[k] = n.get(k, 0) + 1\n"
                                     "print(n.get((0x208, True, True, 32), 0), n.get((0x1E8, True, True, 12), 0), "
                                     "sum(v for k, v in n.items() if 0x200 <= k[0] <= 0x204))\n",
                                     dir / "fd.log"});
  const ProcessResult read = reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_EQ(read.out, "101 101 0\n");
}

TEST(VcanCliTest, ScenarioBusFaultsHitTheFramesAndTheWatchdogCatchesTheCommandLoss) {
  // profiles/scenarios/bus-faults.yaml on vcan0, lockstep: corrupted sensor frames (bad CRC at the
  // controller), repeated Status frames (bad counter), 1 ms without commands (the watchdog trips),
  // error frames on the bus.
  TempDir dir;
  const BusPair run =
      RunPlantAndController({"run", "--can", kInterface, "--mode", "lockstep", "--duration", "0.04", "--scenario",
                             testing::SourcePath("profiles/scenarios/bus-faults.yaml"), "--out", dir / "bus"},
                            {"--can", kInterface, "--controller", "ftsmc", "--reference", "bus"});
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  ASSERT_EQ(run.controller.exit_code, 0) << run.controller.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  EXPECT_GE(summary["bus"]["watchdog_trips"].get<int>(), 1);
  EXPECT_EQ(summary["bus"]["faults"]["fault_dropped"], 10);     // 1 ms of commands at 100 us
  EXPECT_EQ(summary["bus"]["faults"]["fault_duplicated"], 30);  // Status over 3 ms
  EXPECT_EQ(summary["bus"]["faults"]["fault_error_frames"], 5);
  EXPECT_GT(summary["bus"]["faults"]["fault_corrupted"].get<int>(), 0);
  // What the controller saw: the broken CRCs and the repeated counters.
  const auto count = [&](const std::string& reason) {
    const auto at = run.controller.out.find(reason + "=");
    return at == std::string::npos ? -1 : std::stoi(run.controller.out.substr(at + reason.size() + 1));
  };
  EXPECT_GT(count("bad_crc"), 0) << run.controller.out;
  EXPECT_GE(count("bad_counter"), 30) << run.controller.out;
  // Samples with a sensor frame missing: the corrupted ones (about 31 in 32 of 50) and the 20 of the
  // p_B dropout, whose frame is not sent.
  const auto incomplete_at = run.controller.out.find(" incomplete");
  ASSERT_NE(incomplete_at, std::string::npos) << run.controller.out;
  const auto number_at = run.controller.out.rfind(' ', incomplete_at - 1);
  EXPECT_GE(std::stoi(run.controller.out.substr(number_at + 1)), 60) << run.controller.out;
  // The fault windows are in the trace's faults column.
  const auto trace = ReadTrace(dir / "bus/trace.csv");
  EXPECT_EQ(trace["faults"][60], 1.0);    // 6 ms: sensor-corruption
  EXPECT_EQ(trace["faults"][205], 4.0);   // 20.5 ms: command-loss
  EXPECT_EQ(trace["faults"][330], 16.0);  // 33 ms: pB-dropout
  EXPECT_EQ(trace["faults"][350], 0.0);
}

TEST(VcanCliTest, AFaultCommandFromTheControllerStartsABusTriggeredFault) {
  // Pad wear that waits for the bus: hehpa-ctrl sends FaultCommand(start, 0) with its answer to
  // sample 100; the plant wears its pads from step 101 for 5 ms.
  TempDir dir;
  testing::WriteFile(dir / "s.yaml",
                     "faults:\n  - {kind: pad_wear, trigger: bus, shape: step, duration: 5 ms, mu_d: 0.3}\n");
  const BusPair run = RunPlantAndController({"run", "--can", kInterface, "--mode", "lockstep", "--duration", "0.02",
                                             "--scenario", dir / "s.yaml", "--out", dir / "bus"},
                                            {"--can", kInterface, "--fault-command", "100:0"});
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  ASSERT_EQ(run.controller.exit_code, 0) << run.controller.err;
  const auto trace = ReadTrace(dir / "bus/trace.csv");
  for (std::size_t k = 0; k < trace.rows(); ++k) {
    EXPECT_EQ(trace["faults"][k], k >= 101 && k < 151 ? 1.0 : 0.0) << "step " << k;
  }
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  EXPECT_NE(summary.dump().find("fault command: start faults[0]"), std::string::npos);
}

TEST(VcanCliTest, ControllerOnCanWhileAnotherNodeWatchesOnDds) {
  // Both transports at once: hehpa-ctrl on vcan0 controls the plant, a second hehpa-ctrl on DDS only
  // listens (what it sends on the monitoring side is ignored). The run is the CAN run, unchanged.
  TempDir dir;
  const ProcessResult sim = RunHehpaEmu({"sim", "--bus-quantization", "--duration", "0.03", "--out", dir / "sim"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  BackgroundProcess plant(HEHPA_EMU_PATH, {"run", "--can", kInterface, "--dds", "--dds-domain", "220", "--mode",
                                           "lockstep", "--duration", "0.03", "--out", dir / "bus"});
  BackgroundProcess monitor(HEHPA_CTRL_PATH, {"--dds", "--dds-domain", "220"});
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // DDS discovery, before the run starts
  BackgroundProcess controller(HEHPA_CTRL_PATH, {"--can", kInterface, "--reference", "bus"});
  const ProcessResult p = plant.Wait(), c = controller.Wait(), m = monitor.Wait();
  ASSERT_EQ(p.exit_code, 0) << p.err;
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_EQ(m.exit_code, 0) << m.err;
  EXPECT_NE(m.out.find(" samples answered, 0 incomplete"), std::string::npos) << m.out;
  EXPECT_TRUE(testing::SameCommonColumns(dir / "sim/trace.csv", dir / "bus/trace.csv", 301, 20));
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  EXPECT_EQ(summary["bus"]["controller_link"], "can:vcan0");
  EXPECT_GE(summary["bus"]["links"]["dds:220"]["written"].get<long>(), 2 * 301);  // sensors and status a step
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
}

TEST(VcanCliTest, CanLogIsCandumpFormatAndReplaysWithCanplayer) {
  TempDir dir;
  const BusPair run = RunPlantAndController({"run", "--can", kInterface, "--mode", "lockstep", "--duration", "0.005",
                                             "--can-log", dir / "bus.log", "--out", dir / "bus"},
                                            {"--can", kInterface});
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  const std::string log = ReadFile(dir / "bus.log");
  // "(seconds.micro) vcan0 III#DDDDDDDDDDDDDDDD": 10-digit seconds, 6-digit microseconds, 3 hex id
  // digits, 16 hex data digits.
  const auto candump_line = [](const std::string& l) {
    const auto hex = [](char c) { return std::isdigit(static_cast<unsigned char>(c)) || (c >= 'A' && c <= 'F'); };
    if (l.size() != 46 || l[0] != '(' || l[11] != '.' || l[18] != ')' || l.substr(19, 7) != " vcan0 " || l[29] != '#') {
      return false;
    }
    for (std::size_t i : {1u, 2u, 3u, 10u, 12u, 17u}) {
      if (!std::isdigit(static_cast<unsigned char>(l[i]))) return false;
    }
    for (std::size_t i = 26; i < 46; ++i) {
      if (i != 29 && !hex(l[i])) return false;
    }
    return true;
  };
  std::stringstream in(log);
  std::vector<std::string> frames;
  for (std::string l; std::getline(in, l);) {
    ASSERT_TRUE(candump_line(l)) << l;
    frames.push_back(l.substr(l.find(' ', l.find(')')) + 1));
  }
  // Per step: five sensor frames and a status from the plant, a command and a tick back.
  EXPECT_GE(frames.size(), 51u * 8);

  // canplayer sends the log on vcan0 again; candump sees the same frames in the same order.
  BackgroundProcess dump("candump", {"-L", "-n", std::to_string(frames.size()), kInterface});
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  BackgroundProcess player("canplayer", {"-I", dir / "bus.log", "vcan0=vcan0"});
  ASSERT_EQ(player.Wait().exit_code, 0);
  const ProcessResult dumped = dump.Wait();
  ASSERT_EQ(dumped.exit_code, 0) << dumped.err;
  std::stringstream replayed(dumped.out);
  std::size_t i = 0;
  for (std::string l; std::getline(replayed, l) && i < frames.size(); ++i) {
    EXPECT_EQ(l.substr(l.find(' ', l.find(')')) + 1), frames[i]) << i;
  }
  EXPECT_EQ(i, frames.size());
}

TEST(VcanCliTest, RealtimeRunWithHehpaCtrlKeepsEveryStepWithoutAWatchdogTrip) {
  // 100 Hz and no spinning: where this runs (User Mode Linux: one CPU, ~0.2 ms per system call) the
  // plant and the controller take turns on one processor and a round trip takes ~3 ms. The protocol is
  // what is tested, not the tracking (the gains are tuned for 10 kHz).
  TempDir dir;
  const std::vector<std::string> rate = {"--step-us", "10000", "--set", "controller.T_s=0.01"};
  std::vector<std::string> plant = {"run",          "--can",         kInterface,  "--mode", "realtime",
                                    "--on-overrun", "warn",          "--spin-us", "0",      "--duration",
                                    "0.3",          "--disturbance", "off",       "--out",  dir / "rt"};
  std::vector<std::string> controller = {"--can", kInterface};
  plant.insert(plant.end(), rate.begin(), rate.end());
  controller.insert(controller.end(), rate.begin(), rate.end());
  const BusPair run = RunPlantAndController(plant, controller);
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  EXPECT_EQ(run.controller.exit_code, 0) << run.controller.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "rt/summary.json"));
  EXPECT_EQ(summary["run"]["mode"], "realtime");
  EXPECT_EQ(summary["realtime"]["steps"], 30);
  EXPECT_EQ(summary["bus"]["watchdog_trips"], 0);
  EXPECT_EQ(summary["bus"]["rejected_total"], 0);
  EXPECT_GT(summary["bus"]["links"]["can:vcan0"]["received"].get<long>(), 25);  // a command a step, and the start
  EXPECT_EQ(ReadTrace(dir / "rt/trace.csv").rows(), 31u);
}

TEST(VcanCliTest, FramesFromOutsideTheProtocolAreCountedAndNeverApplied) {
  TempDir dir;
  const BusPair run = RunPlantAndController(
      {"run", "--can", kInterface, "--mode", "lockstep", "--duration", "0.005", "--out", dir / "bus"},
      {"--can", kInterface}, [] {
        std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the plant is waiting for start
        // An unknown id, a ValveCommand with a wrong CRC (would command 10 V), and a short one.
        for (const char* frame : {"555#0011223344556677", "100#00001027A0000000", "100#0011"}) {
          ASSERT_EQ(BackgroundProcess("cansend", {kInterface, frame}).Wait().exit_code, 0);
        }
      });
  ASSERT_EQ(run.plant.exit_code, 0) << run.plant.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "bus/summary.json"));
  const auto& rejected = summary["bus"]["rejected"];
  EXPECT_EQ(rejected["unknown_id"], 1);
  EXPECT_EQ(rejected["bad_crc"], 1);
  EXPECT_EQ(rejected["wrong_length"], 1);
  const auto trace = ReadTrace(dir / "bus/trace.csv");
  for (const double u : trace["u_s"]) EXPECT_LT(std::abs(u), 9.0);  // the forged 10 V never reached the valve
}

}  // namespace
}  // namespace hehpa
