// SPDX-License-Identifier: Apache-2.0
// hehpa-emu as a user runs it: outputs, exit codes, determinism, replay.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "junit_reader.h"
#include "test_support.h"

namespace hehpa {
namespace {

using testing::ProcessResult;
using testing::ReadFile;
using testing::ReadTrace;
using testing::RunHehpaEmu;
using testing::TempDir;
using testing::WriteFile;

bool Contains(const std::string& text, const std::string& fragment) { return text.find(fragment) != std::string::npos; }

TEST(CliTest, SimWritesTraceAndSummaryOnTheDefaults) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu({"sim", "--out", dir / "run"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "acceleration error RMS"));
  const auto trace = ReadTrace(dir / "run/trace.csv");
  EXPECT_EQ(trace.rows(), 1001u);  // t = 0 .. 0.1 s at 100 us
  for (const char* cell : {"t[s]", "x_P[m]", "v_P[m/s]", "x_SV[m]", "dx_SV[m/s]", "p_B[Pa]", "p_S[Pa]", "x_PC[m]",
                           "dx_PC[m/s]", "a_P[m/s^2]", "u_s[V]", "u_PC[V]", "Phi_D[N]", "a_T[m/s^2]", "v_T[m/s]",
                           "x_T[m]", "p_BT[Pa]", "chi_SVT[m]", "chi_PCT[m]"}) {
    EXPECT_NE(std::find(trace.header.begin(), trace.header.end(), cell), trace.header.end()) << cell;
  }
  EXPECT_EQ(trace["t"].front(), 0.0);
  EXPECT_EQ(trace["t"].back(), 0.1);
  const auto summary = nlohmann::json::parse(ReadFile(dir / "run/summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["run"]["rows"], 1001);
  for (const char* loop : {"acceleration", "velocity", "position", "brake_pressure"}) {
    EXPECT_TRUE(summary["tracking"][loop]["rms"].is_number()) << loop;
  }
  EXPECT_TRUE(summary["tracking"]["acceleration"]["settling_time_s"].is_number());
  EXPECT_TRUE(summary["disturbance"]["recovery_s"].is_number());
  EXPECT_GT(summary["solver"]["steps"].get<long>(), 1000);
  EXPECT_TRUE(summary["solver"].contains("error_test_failures"));
  EXPECT_TRUE(summary["wall_time_s"].is_number());
}

TEST(CliTest, SameCommandTwiceGivesAByteIdenticalTrace) {
  TempDir dir;
  ASSERT_EQ(RunHehpaEmu({"sim", "--profile", "pulse", "--controller", "smc", "--out", dir / "a"}).exit_code, 0);
  ASSERT_EQ(RunHehpaEmu({"sim", "--profile", "pulse", "--controller", "smc", "--out", dir / "b"}).exit_code, 0);
  const std::string a = ReadFile(dir / "a/trace.csv");
  EXPECT_GT(a.size(), 100'000u);
  EXPECT_EQ(a, ReadFile(dir / "b/trace.csv"));
}

TEST(CliTest, ReplayingARecordedSessionOpenLoopReproducesItsStates) {
  TempDir dir;
  ASSERT_EQ(RunHehpaEmu({"sim", "--out", dir / "closed"}).exit_code, 0);
  // A trace.csv carries t[s], u_s[V] and u_PC[V]: it replays as a valve input file as it is.
  const ProcessResult r =
      RunHehpaEmu({"sim", "--controller", "none", "--valve-input", dir / "closed/trace.csv", "--out", dir / "open"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto closed = ReadTrace(dir / "closed/trace.csv"), open = ReadTrace(dir / "open/trace.csv");
  for (const char* state : {"x_P", "v_P", "x_SV", "dx_SV", "p_B", "p_S", "x_PC", "dx_PC", "u_s", "u_PC"}) {
    EXPECT_EQ(closed[state], open[state]) << state;
  }
  EXPECT_TRUE(std::isnan(open["p_BT"][5]));  // no controller, no targets
}

TEST(CliTest, CompareRunsBothControllersAndPlots) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu({"sim", "--compare", "--plots", "--duration", "0.06", "--out", dir / "cmp"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "cmp/ftsmc/trace.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cmp/smc/summary.json"));
  const auto compare = nlohmann::json::parse(ReadFile(dir / "cmp/compare.json"));
  EXPECT_TRUE(compare.contains("ftsmc") && compare.contains("smc"));
  for (const char* png : {"acceleration", "velocity", "position", "brake_pressure", "spool_position", "overview"}) {
    const std::string path = dir / ("cmp/plots/" + std::string(png) + ".png");
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    EXPECT_EQ(ReadFile(path).substr(1, 3), "PNG");
  }
}

TEST(CliTest, UsageAndConfigurationErrorsExitWith2AndNameTheCulprit) {
  TempDir dir;
  WriteFile(dir / "bad.json", "{\"plant\": {\"m_P\": -1}}");
  WriteFile(dir / "broken.json", "{\"plant\": ");
  const std::string out = dir / "out";
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"sim", "--out", out, "--bogus"}, "--bogus"},
      {{"sim"}, "--out"},
      {{"sim", "--out", out, "--controller", "pid"}, "pid"},
      {{"sim", "--out", out, "--disturbance", "maybe"}, "maybe"},
      {{"sim", "--out", out, "--set", "m_X=1"}, "m_X"},
      {{"sim", "--out", out, "--set", "m_P=nan"}, "plant.m_P"},
      {{"sim", "--out", out, "--set", "m_P=1e9"}, "out of range"},
      {{"sim", "--out", out, "--params", dir / "missing.json"}, "missing.json"},
      {{"sim", "--out", out, "--params", dir / "bad.json"}, "plant.m_P"},
      {{"sim", "--out", out, "--params", dir / "broken.json"}, "not valid JSON"},
      {{"sim", "--out", out, "--duration", "nan"}, "--duration 'nan'"},
      {{"sim", "--out", out, "--duration", "-1"}, "--duration '-1'"},
      {{"sim", "--out", out, "--step-us", "0"}, "--step-us"},
      {{"sim", "--out", out, "--step-us", "40"}, "controller.T_s"},
      {{"sim", "--out", out, "--duration", "0.00015"}, "whole number"},
      {{"sim", "--out", out, "--step-us", "70"}, "--step-us"},
      {{"sim", "--out", out, "--io-us", "150"}, "--io-us 150 is not a whole multiple of --step-us 100"},
      {{"sim", "--out", out, "--io-us", "500"}, "controller.T_s"},  // T_s = 100 us: faster than the I/O
      {{"sim", "--out", out, "--io-us", "300", "--set", "controller.T_s=3e-4"}, "whole number of I/O cycles"},
      {{"sim", "--out", out, "--profile", "triangle"}, "triangle"},
      {{"sim", "--out", out, "--profile", dir / "missing.csv"}, "missing.csv"},
      {{"sim", "--out", out, "--valve-input", dir / "bad.json"}, "--controller none"},
      {{"sim", "--out", out, "--controller", "none", "--valve-input", dir / "none.csv"}, "none.csv"},
      {{"sim", "--out", out, "--compare", "--controller", "none"}, "--compare"},
      {{"params", "--set", "gamma_P=11"}, "alpha < gamma < 2 alpha"},
  };
  for (const auto& [args, fragment] : cases) {
    const ProcessResult r = RunHehpaEmu(args);
    std::string command;
    for (const auto& a : args) command += a + " ";
    EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.err;
    EXPECT_TRUE(Contains(r.err, fragment)) << command << "\nstderr: " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out/trace.csv"));  // rejected before anything ran
}

TEST(CliTest, AnIoCycleOfFiveStepsSamplesAndCommandsEveryFifthRow) {
  TempDir dir;
  const ProcessResult r =
      RunHehpaEmu({"sim", "--io-us", "500", "--set", "controller.T_s=5e-4", "--bus-quantization", "--out", dir / "io"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto trace = ReadTrace(dir / "io/trace.csv");
  ASSERT_EQ(trace.rows(), 1001u);  // the plant's 100 us steps
  for (std::size_t k = 0; k + 1 < trace.rows(); ++k) {
    if (k % 5 != 4) {  // within a cycle: the command and the reading held
      EXPECT_EQ(trace["u_s"][k + 1], trace["u_s"][k]) << k;
      EXPECT_EQ(trace["a_P_meas"][k + 1], trace["a_P_meas"][k]) << k;
    }
  }
  EXPECT_NE(trace["a_P"][1], trace["a_P"][0]);  // the plant itself moves every step
  const auto summary = nlohmann::json::parse(ReadFile(dir / "io/summary.json"));
  EXPECT_EQ(summary["run"]["io_us"], 500.0);
  EXPECT_EQ(summary["run"]["step_us"], 100.0);
}

TEST(CliTest, SolverFailureExitsWith3NamesFlagTimeAndStepAndKeepsTheTrace) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu(
      {"sim", "--set", "solver.method=cvode", "--set", "solver.max_internal_steps=1", "--out", dir / "fail"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(Contains(r.err, "CV_TOO_MUCH_WORK")) << r.err;
  EXPECT_TRUE(Contains(r.err, "at t = ")) << r.err;
  EXPECT_TRUE(Contains(r.err, "step size")) << r.err;
  const auto trace = ReadTrace(dir / "fail/trace.csv");
  EXPECT_GE(trace.rows(), 1u);  // every row up to the failure
  const auto summary = nlohmann::json::parse(ReadFile(dir / "fail/summary.json"));
  EXPECT_EQ(summary["status"], "solver_failure");
  EXPECT_EQ(summary["failure"]["flag"], "CV_TOO_MUCH_WORK");
  EXPECT_GT(summary["failure"]["step_size_s"].get<double>(), 0);
}

// A scenario that carries acceptance criteria: the paper's disturbance pulse, judged from 20 ms on.
std::string JudgedScenario(const std::string& a_error_max) {
  return "faults:\n  - {kind: disturbance, shape: trapezoid, start: 40 ms, duration: 20 ms, rise: 4 ms, amplitude: 300 "
         "N}\n"
         "acceptance:\n  settle_after: 20 ms\n  a_error_max: " +
         a_error_max + "\n";
}

TEST(CliTest, SimJudgesByTheScenariosAcceptanceCriteriaAndWritesJUnit) {
  TempDir dir;
  WriteFile(dir / "strict.yaml", JudgedScenario("0.01 m/s^2"));
  WriteFile(dir / "loose.yaml", JudgedScenario("20 m/s^2"));
  // Too strict for FTSMC and SMC alike: both fail, exit 6, a <failure> each naming the criterion.
  const ProcessResult strict = RunHehpaEmu({"sim", "--compare", "--scenario", dir / "strict.yaml", "--disturbance",
                                            "off", "--out", dir / "strict", "--junit", dir / "strict.xml"});
  EXPECT_EQ(strict.exit_code, 6) << strict.err;
  EXPECT_TRUE(Contains(strict.err, "acceptance criteria failed: a_error_max")) << strict.err;
  testing::BackgroundProcess strict_reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir / "strict.xml"});
  const ProcessResult read = strict_reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_TRUE(Contains(read.out, "hehpa-emu sim 2 2 0\n")) << read.out;
  EXPECT_TRUE(Contains(read.out, "ftsmc: profile=sine, disturbance=off, scenario=")) << read.out;
  EXPECT_TRUE(Contains(read.out, "| fail | fail: failed a_error_max ")) << read.out;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "strict/ftsmc/summary.json"));
  EXPECT_EQ(summary["acceptance"]["verdict"], "fail");
  EXPECT_GT(summary["acceptance"]["figures"]["a_error_max"].get<double>(), 0.01);
  // Within the loose limit: exit 0, a testcase that passed.
  const ProcessResult loose = RunHehpaEmu({"sim", "--scenario", dir / "loose.yaml", "--disturbance", "off", "--out",
                                           dir / "loose", "--junit", dir / "loose.xml"});
  EXPECT_EQ(loose.exit_code, 0) << loose.err;
  testing::BackgroundProcess loose_reader("/usr/bin/python3", {"-c", testing::kJUnitReader, dir / "loose.xml"});
  EXPECT_TRUE(Contains(loose_reader.Wait().out, "hehpa-emu sim 1 0 0\n"));
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "loose/summary.json"))["acceptance"]["verdict"], "pass");
  // A scenario without criteria: judged only by the solver; summary.json has no "acceptance".
  const ProcessResult plain = RunHehpaEmu({"sim", "--out", dir / "plain", "--junit", dir / "plain.xml"});
  EXPECT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_FALSE(nlohmann::json::parse(ReadFile(dir / "plain/summary.json")).contains("acceptance"));
  EXPECT_TRUE(Contains(ReadFile(dir / "plain.xml"), "tests=\"1\" failures=\"0\" errors=\"0\""));
}

TEST(CliTest, VersionAndEveryOutputNameTheBuild) {
  // --version was a usage error, and no output said which build made it.
  const ProcessResult emu = RunHehpaEmu({"--version"});
  ASSERT_EQ(emu.exit_code, 0) << emu.err;
  // "hehpa-emu 0.2.0 (commit 0123456789ab[-dirty], Release)\n", read without std::regex (GCC 12 warns
  // inside <regex> at -O1 under the sanitizers)
  std::istringstream words(emu.out);
  std::string program, version, commit_word, commit, build_type;
  words >> program >> version >> commit_word >> commit >> build_type;
  ASSERT_EQ(program, "hehpa-emu") << emu.out;
  ASSERT_EQ(std::count(version.begin(), version.end(), '.'), 2) << emu.out;
  ASSERT_EQ(commit_word, "(commit") << emu.out;
  ASSERT_TRUE(commit.size() > 1 && commit.back() == ',') << emu.out;
  commit.pop_back();
  const std::string hash = commit.substr(0, 12);
  EXPECT_TRUE(commit == "unknown" ||
              (hash.size() == 12 && hash.find_first_not_of("0123456789abcdef") == std::string::npos &&
               (commit.size() == 12 || commit.substr(12) == "-dirty")))
      << emu.out;
  ASSERT_TRUE(build_type.size() > 1 && build_type.back() == ')') << emu.out;
  build_type.pop_back();
  EXPECT_EQ(emu.out, "hehpa-emu " + version + " (commit " + commit + ", " + build_type + ")\n");
  const ProcessResult ctrl = testing::BackgroundProcess(HEHPA_CTRL_PATH, {"--version"}).Wait();
  EXPECT_EQ(ctrl.exit_code, 0) << ctrl.err;
  EXPECT_EQ(ctrl.out, "hehpa-ctrl " + version + " (commit " + commit + ", " + build_type + ")\n");
  const nlohmann::json tool = {
      {"name", "hehpa-hil"}, {"version", version}, {"commit", commit}, {"build_type", build_type}};
  TempDir dir;
  ASSERT_EQ(RunHehpaEmu({"sim", "--duration", "0.002", "--out", dir / "sim"}).exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "sim/summary.json"))["tool"], tool);
  WriteFile(dir / "spec.yaml",
            "name: t\nduration: 30 ms\nvary:\n  axes:\n    - {path: controller, values: [ftsmc, smc]}\n");
  const ProcessResult campaign = RunHehpaEmu({"campaign", dir / "spec.yaml", "--no-plots", "--out", dir / "c"});
  ASSERT_TRUE(campaign.exit_code == 0 || campaign.exit_code == 6) << campaign.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "c/campaign.json"))["tool"], tool);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "c/report.json"))["tool"], tool);
  std::istringstream lines(ReadFile(dir / "c/results.jsonl"));
  int count = 0;
  for (std::string line; std::getline(lines, line); ++count) EXPECT_EQ(nlohmann::json::parse(line)["tool"], tool);
  EXPECT_EQ(count, 2);
}

TEST(CliTest, HelpShowsTheDefaultsAndTheExitCodes) {
  // --help showed neither (--jobs 2, --run-timeout 120); a sentinel default (--replay -1 for "none")
  // is not shown as if it were a value.
  const ProcessResult help = RunHehpaEmu({"campaign", "--help"});
  ASSERT_EQ(help.exit_code, 0) << help.err;
  EXPECT_TRUE(Contains(help.out, "--run-timeout FLOAT:in (0, 1e+06]=120")) << help.out;
  EXPECT_TRUE(Contains(help.out, "--worst INT:in [0, 100]=3")) << help.out;
  EXPECT_TRUE(Contains(help.out, "Exit codes: 0 success;")) << help.out;
  EXPECT_FALSE(Contains(help.out, "=-1")) << help.out;
  EXPECT_TRUE(Contains(help.out, "--jobs INT:in [1, 4096]  worker")) << help.out;  // its 0 means "2, or one per --can"
  const ProcessResult ctrl = testing::BackgroundProcess(HEHPA_CTRL_PATH, {"--help"}).Wait();
  EXPECT_TRUE(Contains(ctrl.out, "--timeout FLOAT:in (0, 1e+06]=30")) << ctrl.out;
  EXPECT_TRUE(Contains(ctrl.out, "Exit codes: 0 success;")) << ctrl.out;
}

TEST(CliTest, AnOutputPathThatIsNotARegularFileIsWrittenInPlace) {
  // Renaming the temporary file over the target replaced /dev/full, a FIFO or /dev/stdout with a file.
  TempDir dir;
  const std::string fifo = dir / "junit.fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  testing::BackgroundProcess reader("/bin/cat", {fifo});
  const ProcessResult r = RunHehpaEmu({"sim", "--duration", "0.005", "--out", dir / "out", "--junit", fifo});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(Contains(reader.Wait().out, "<testsuite")) << "the XML went through the FIFO";
  struct stat after = {};
  ASSERT_EQ(stat(fifo.c_str(), &after), 0);
  EXPECT_TRUE(S_ISFIFO(after.st_mode)) << "the FIFO is still a FIFO";
  // A write error there is exit 1 naming the file and errno.
  const ProcessResult full = RunHehpaEmu({"sim", "--duration", "0.005", "--out", dir / "o2", "--junit", "/dev/full"});
  EXPECT_EQ(full.exit_code, 1) << full.err;
  EXPECT_TRUE(Contains(full.err, "writing '/dev/full' failed: write: No space left on device")) << full.err;
  ASSERT_EQ(stat("/dev/full", &after), 0);
  EXPECT_TRUE(S_ISCHR(after.st_mode));
}

TEST(CliTest, ImpossibleAcceptanceCriteriaAreRefusedBeforeTheRun) {
  // settle_after at or past the run's end judged nothing (every run passed with a_error_max 0); a
  // supply band upside down failed every run.
  TempDir dir;
  WriteFile(dir / "late.yaml", "acceptance:\n  settle_after: 10 s\n  a_error_max: 1 m/s^2\n");
  const ProcessResult late = RunHehpaEmu({"sim", "--scenario", dir / "late.yaml", "--out", dir / "late"});
  EXPECT_EQ(late.exit_code, 2) << late.err;
  EXPECT_TRUE(Contains(late.err, "'settle_after' = 10 s is not before the run's end at 0.1 s")) << late.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "late/summary.json"));
  WriteFile(dir / "band.yaml", "acceptance:\n  p_S_min: 120 bar\n  p_S_max: 80 bar\n");
  const ProcessResult band = RunHehpaEmu({"sim", "--scenario", dir / "band.yaml", "--out", dir / "band"});
  EXPECT_EQ(band.exit_code, 2) << band.err;
  EXPECT_TRUE(Contains(band.err, "'p_S_min' = 1.2e+07 Pa is above 'p_S_max' = 8e+06 Pa")) << band.err;
  // Within the run, it is judged as before.
  WriteFile(dir / "fine.yaml", "acceptance:\n  settle_after: 50 ms\n  a_error_max: 100 m/s^2\n");
  EXPECT_EQ(RunHehpaEmu({"sim", "--scenario", dir / "fine.yaml", "--out", dir / "fine"}).exit_code, 0);
}

TEST(CliTest, FaultsThatCouldNeverActAreRefusedBeforeTheRun) {
  // A fault starting after the run's end, or waiting for a bus trigger under sim (no controller is on
  // a bus), was accepted without a word; a parameter fault above a cross-key constraint ran `ok`.
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"faults: [{kind: pad_wear, shape: step, start: 0.2 s, mu_d: 0.3}]\n",
       "faults[0]: 'start' = 0.2 s is not before the run's end at 0.1 s: the fault could never act"},
      {"faults: [{kind: pad_wear, shape: step, trigger: bus, mu_d: 0.3}]\n",
       "faults[0]: 'trigger: bus' waits for a FaultCommand from a controller on the bus"},
      {"faults: [{kind: parameter, key: a_R, value: 0.5, start: 10 ms}]\n",
       "at its target the parameters: 'plant.a_R' = 0.5 must be below 'plant.a_P' = 0.0189"},
  };
  for (const auto& [yaml, message] : cases) {
    SCOPED_TRACE(yaml);
    WriteFile(dir / "s.yaml", yaml);
    const ProcessResult r = RunHehpaEmu({"sim", "--scenario", dir / "s.yaml", "--out", dir / "out"});
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(Contains(r.err, message)) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out/summary.json"));
  }
  WriteFile(dir / "s.yaml", "faults: [{kind: pad_wear, shape: step, start: 99 ms, mu_d: 0.3}]\n");
  EXPECT_EQ(RunHehpaEmu({"sim", "--scenario", dir / "s.yaml", "--out", dir / "out"}).exit_code, 0);
}

TEST(CliTest, BadValuesGetAMessageNamingTheFlagOrFileTheLineAndTheValue) {
  TempDir dir;
  const auto refused = [&](const std::vector<std::string>& args, const std::string& message) {
    SCOPED_TRACE(args.empty() ? "" : args.back());
    const ProcessResult r = RunHehpaEmu(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(Contains(r.err, message)) << r.err;
  };
  // 'm_P= 80' was read as 80 (and 'm_P =80' named no key); '--duration ""' ran the default 0.1 s.
  refused({"sim", "--set", "m_P= 80", "--out", dir / "a"}, "without spaces around '='");
  refused({"sim", "--set", "m_P=", "--out", dir / "a"}, "--set m_P=: expected key=value");
  refused({"sim", "--duration", "", "--out", dir / "a"}, "--duration '': must be a number of seconds in (0, 3600]");
  // 1e400 overflowed to "inf bit/s".
  refused({"bus-load", "--bitrate", "1e400"}, "--bitrate: must be a number in (0, 1e+09], not '1e400'");
  // 1e23 s turned the watchdog off as surely as nan did.
  refused({"campaign", "spec.yaml", "--run-timeout", "1e23", "--out", dir / "c"},
          "--run-timeout: must be a number in (0, 1e+06], not '1e23'");
  // CLI11's NonNegativeNumber printed its bound, DBL_MAX, as 309 digits.
  refused({"sim", "--cpu", "-1", "--out", dir / "a"}, "--cpu: must be a whole number in [0, 1023], not '-1'");
  refused({"campaign", "spec.yaml", "--replay", "2.5", "--out", dir / "c"},
          "--replay: must be a whole number in [0, 9999999], not '2.5'");
  // CLI11 reads integers with strtoll base 0: "010" was an 8 us step, "0x10" 16; " 1" was trimmed.
  refused({"sim", "--step-us", "0x10", "--out", dir / "a"},
          "--step-us: must be a whole number in [1, 1000000], not '0x10'");
  refused({"sim", "--duration", " 0.01", "--out", dir / "a"}, "--duration ' 0.01': must be a number of seconds");
  refused({"sim", "--scenario", "", "--out", dir / "a"}, "--scenario: must not be empty");
  refused({"nosuch"}, "unknown subcommand 'nosuch'");
  const ProcessResult ten =
      RunHehpaEmu({"sim", "--step-us", "010", "--duration", "0.001", "--trace", "off", "--out", dir / "ten"});
  ASSERT_EQ(ten.exit_code, 0) << ten.err;  // 010 is ten microseconds, as written
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "ten/summary.json"))["run"]["step_us"], 10.0);
  EXPECT_LT(RunHehpaEmu({"campaign", "spec.yaml", "--replay", "-3", "--out", dir / "c"}).err.size(), 200u);
  // A seed past the range is out of range, not "not an integer"; unit errors name the line.
  WriteFile(dir / "seed.yaml", "seed: 18446744073709551615\n");
  refused({"sim", "--scenario", dir / "seed.yaml", "--out", dir / "a"},
          "(line 1): 'seed' = 18446744073709551615 is out of range [0, 9223372036854775807]");
  WriteFile(dir / "unit.yaml", "faults:\n  - kind: pad_wear\n    shape: step\n    start: 20 bar\n    mu_d: 0.3\n");
  refused({"sim", "--scenario", dir / "unit.yaml", "--out", dir / "a"},
          "faults[0] (pad_wear) (line 4): 'start' = '20 bar': unit 'bar' does not measure s");
  WriteFile(dir / "nan.yaml", "faults:\n  - kind: parameter\n    key: beta_E\n    value: .nan\n");
  refused({"sim", "--scenario", dir / "nan.yaml", "--out", dir / "a"}, "(line 4): 'value' = .nan is not finite");
  // Not UTF-8 text: yaml-cpp took it, and writing the fault's name to JSON later ended in exit 1.
  WriteFile(dir / "binary.yaml", "faults:\n  - name: \xff\xfe\n    kind: pad_wear\n");
  refused({"sim", "--scenario", dir / "binary.yaml", "--out", dir / "a"}, "(line 2): not UTF-8 text");
  WriteFile(dir / "nul.json", std::string("{\"plant\": {\"m_P\": 80}}") + '\0');
  refused({"sim", "--params", dir / "nul.json", "--out", dir / "a"}, "(line 1): control character 0");
  // A finite a_T of 1e300 overflowed v_T and x_T, and the run came out `ok` with no RMS.
  WriteFile(dir / "huge.csv", "t[s],a_T[m/s^2]\n0,0\n0.05,1e300\n");
  refused({"sim", "--profile", dir / "huge.csv", "--out", dir / "a"},
          "huge.csv' line 3, column 'a_T[m/s^2]': 1e+300 is outside [-1e4, 1e4] m/s^2");
}

TEST(CliTest, ParamsJsonPrintsTheEffectiveSet) {
  const ProcessResult r = RunHehpaEmu({"params", "--json", "--set", "mu_d0=0.471", "--duration", "0.2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto params = nlohmann::json::parse(r.out);
  EXPECT_EQ(params["plant"]["mu_d0"], 0.471);
  EXPECT_EQ(params["plant"]["m_P"], 75.0);
  EXPECT_EQ(params["scenario"]["t_end"], 0.2);
  EXPECT_EQ(params["controller"]["alpha_P"], 5);
  EXPECT_EQ(params["plant"]["eta_mode"], "constant");
  EXPECT_TRUE(params.contains("solver"));
}

TEST(CliTest, BenchJsonReportsStepPercentiles) {
  const ProcessResult r = RunHehpaEmu({"bench", "--json", "--repeats", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto bench = nlohmann::json::parse(r.out);
  for (const char* key : {"step_us_p50", "step_us_p99", "step_us_p999", "step_us_max", "scenario_ms"}) {
    ASSERT_TRUE(bench[key].is_number()) << key;
    EXPECT_GT(bench[key].get<double>(), 0) << key;
  }
  EXPECT_LE(bench["step_us_p50"].get<double>(), bench["step_us_p99"].get<double>());
  EXPECT_LE(bench["step_us_p99"].get<double>(), bench["step_us_max"].get<double>());
  EXPECT_EQ(bench["steps"], 2000);
}

TEST(CliTest, NoisySensorsAreDeterministicToo) {
  TempDir dir;
  const std::vector<std::string> noisy = {"sim",
                                          "--set",
                                          "sensors.x_P_noise=1e-6",
                                          "--set",
                                          "sensors.p_B_noise=2000",
                                          "--set",
                                          "sensors.p_B_quantum=500",
                                          "--set",
                                          "sensors.a_P_latency_steps=2"};
  auto a = noisy, b = noisy;
  a.insert(a.end(), {"--out", dir / "a"});
  b.insert(b.end(), {"--out", dir / "b"});
  ASSERT_EQ(RunHehpaEmu(a).exit_code, 0);
  ASSERT_EQ(RunHehpaEmu(b).exit_code, 0);
  EXPECT_EQ(ReadFile(dir / "a/trace.csv"), ReadFile(dir / "b/trace.csv"));
  ASSERT_EQ(RunHehpaEmu({"sim", "--out", dir / "ideal"}).exit_code, 0);
  EXPECT_NE(ReadFile(dir / "a/trace.csv"), ReadFile(dir / "ideal/trace.csv"));  // the noise acted
}

TEST(CliTest, MemoryIsBoundedByTheTraceNotByTheRunsLength) {
  // The metrics kept 13 doubles a step (and reserved them up front): 2 min at 10 kHz with --trace off
  // took 135 MB, an hour 3.4 GB. They are accumulated now: 4 MB.
  TempDir dir;
  const ProcessResult r = RunHehpaEmu({"sim", "--duration", "120", "--trace", "off", "--out", dir / "long"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  rusage usage{};
  ASSERT_EQ(getrusage(RUSAGE_CHILDREN, &usage), 0);
#if defined(__SANITIZE_ADDRESS__)
  constexpr long kBoundKiB = 1024L * 1024;  // ASan's shadow memory and quarantine: the release build holds the line
#else
  constexpr long kBoundKiB = 50L * 1024;  // the bound for an hour-long run
#endif
  EXPECT_LT(usage.ru_maxrss, kBoundKiB) << "peak RSS [KiB]";
  const auto summary = nlohmann::json::parse(ReadFile(dir / "long/summary.json"));
  EXPECT_EQ(summary["run"]["rows"], 1'200'001);
  EXPECT_TRUE(summary["tracking"]["acceleration"]["rms"].is_number());
}

TEST(CliTest, RealtimeSimReportsLatencyAndExecutionPercentiles) {
  TempDir dir;
  const ProcessResult r =
      RunHehpaEmu({"sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "0.05", "--out", dir / "rt"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "rt/summary.json"));
  const auto& rt = summary["realtime"];
  EXPECT_EQ(rt["steps"], 500);
  for (const char* series : {"wake_latency_us", "execution_us"}) {
    for (const char* q : {"p50", "p99", "p999", "max"}) EXPECT_TRUE(rt[series][q].is_number()) << series << q;
  }
  EXPECT_TRUE(rt["overruns"].is_number());
  EXPECT_TRUE(Contains(r.out, "rt wake-up"));
  EXPECT_EQ(ReadTrace(dir / "rt/trace.csv").rows(), 501u);  // written off the real-time thread, complete
}

TEST(CliTest, RealtimeCpuPinsThePlantsThreadOrNamesTheAllowedCpus) {
  TempDir dir;
  const ProcessResult pinned = RunHehpaEmu({"sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "0.01",
                                            "--cpu", "0", "--trace", "off", "--out", dir / "pinned"});
  ASSERT_EQ(pinned.exit_code, 0) << pinned.err;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir / "pinned/summary.json"))["realtime"]["cpu"], 0);
  const ProcessResult absent =
      RunHehpaEmu({"sim", "--mode", "realtime", "--cpu", "1000", "--duration", "0.01", "--out", dir / "absent"});
  EXPECT_EQ(absent.exit_code, 2) << absent.err;
  EXPECT_TRUE(Contains(absent.err, "--cpu 1000: not a CPU this process may run on (allowed: 0")) << absent.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "absent/summary.json"));
  const ProcessResult free_run = RunHehpaEmu({"sim", "--cpu", "0", "--duration", "0.01", "--out", dir / "free"});
  EXPECT_EQ(free_run.exit_code, 2) << free_run.err;
  EXPECT_TRUE(Contains(free_run.err, "for real-time runs only")) << free_run.err;
}

TEST(CliTest, ValveElectronicsRunsTheOuterLoopsAtTheIoCycleAndNeedsAController) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu(
      {"sim", "--io-us", "500", "--set", "controller.T_s=5e-4", "--valve-electronics", "on", "--out", dir / "ve"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(ReadFile(dir / "ve/summary.json"));
  EXPECT_EQ(summary["run"]["valve_electronics"], true);
  EXPECT_EQ(summary["run"]["io_us"], 500);
  // Spool loops at the plant step, the rest at 2 kHz: the acceleration holds where the integrated
  // controller at 2 kHz bangs (docs/bench.md has the figures).
  EXPECT_LT(summary["tracking"]["acceleration"]["rms"].get<double>(), 2.0);
  const testing::Trace trace = ReadTrace(dir / "ve/trace.csv");
  EXPECT_NE(trace["u_s"][1], trace["u_s"][2]);                  // a voltage every plant step, inside an I/O cycle
  EXPECT_EQ(trace["chi_SVT_cmd"][1], trace["chi_SVT_cmd"][2]);  // the setpoint held over it
  // The shipped bench configuration (500 Hz on a classic 1 Mbit/s bus, README): within twice the
  // 10 kHz figure (0.58 m/s^2), where the paper's piston gains at that rate do not hold.
  const ProcessResult bench = RunHehpaEmu({"sim", "--params", testing::SourcePath("params/bench-500hz.json"), "--io-us",
                                           "2000", "--valve-electronics", "on", "--out", dir / "bench"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  const auto bench_summary = nlohmann::json::parse(ReadFile(dir / "bench/summary.json"));
  EXPECT_LT(bench_summary["tracking"]["acceleration"]["rms"].get<double>(), 2 * 0.58);
  const ProcessResult paper_gains = RunHehpaEmu(
      {"sim", "--set", "controller.T_s=2e-3", "--io-us", "2000", "--valve-electronics", "on", "--out", dir / "paper"});
  ASSERT_EQ(paper_gains.exit_code, 0) << paper_gains.err;
  EXPECT_GT(
      nlohmann::json::parse(ReadFile(dir / "paper/summary.json"))["tracking"]["acceleration"]["rms"].get<double>(),
      10.0);
  const ProcessResult open_loop =
      RunHehpaEmu({"sim", "--controller", "none", "--valve-electronics", "on", "--out", dir / "none"});
  EXPECT_EQ(open_loop.exit_code, 2);
  EXPECT_TRUE(Contains(open_loop.err, "--valve-electronics on needs a controller")) << open_loop.err;
}

TEST(CliTest, NotANumberOrInfinityIsNoTimeoutAndADeviceIsNoProfile) {
  // "nan" passed CLI11's PositiveNumber (nan <= 0 is false) and turned the hung-run watchdog off.
  TempDir dir;
  WriteFile(dir / "c.yaml", "controller: ftsmc\n");
  for (const char* bad : {"nan", "inf", "-1", "0"}) {
    const ProcessResult r = RunHehpaEmu({"campaign", dir / "c.yaml", "--run-timeout", bad, "--out", dir / "c"});
    EXPECT_EQ(r.exit_code, 2) << bad << r.err;
    EXPECT_TRUE(Contains(r.err, "--run-timeout")) << r.err;
    EXPECT_TRUE(Contains(r.err, std::string("not '") + bad + "'")) << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "c/results.jsonl"));
  const ProcessResult watchdog =
      RunHehpaEmu({"run", "--can", "vcan0", "--mode", "lockstep", "--watchdog-ms", "nan", "--out", dir / "r"});
  EXPECT_EQ(watchdog.exit_code, 2) << watchdog.err;
  // A FIFO as the profile or valve-input CSV is refused at once instead of waited on forever.
  const std::string fifo = dir / "fifo.csv";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
  const ProcessResult profile = RunHehpaEmu({"sim", "--profile", fifo, "--out", dir / "z"});
  EXPECT_EQ(profile.exit_code, 2) << profile.err;
  EXPECT_TRUE(Contains(profile.err, "fifo.csv': not a regular file")) << profile.err;
  const ProcessResult inputs = RunHehpaEmu({"sim", "--controller", "none", "--valve-input", fifo, "--out", dir / "v"});
  EXPECT_EQ(inputs.exit_code, 2) << inputs.err;
  EXPECT_TRUE(Contains(inputs.err, "fifo.csv': not a regular file")) << inputs.err;
}

TEST(CliTest, BusLoadCountsWorstCaseFrames) {
  const ProcessResult r = RunHehpaEmu({"bus-load", "--bitrate", "1000000", "--data-bitrate", "5000000", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto load = nlohmann::json::parse(r.out);
  // An 8-byte classic frame is at most 135 bits: 111 + 24 stuff bits. Ten messages every 100 us (the
  // reference's two among them) and Diagnostics every 10 ms on 1 Mbit/s: 10 * 1.35 + 0.0135 = 13.51
  // of the bus.
  for (const auto& m : load["messages"]) EXPECT_EQ(m["classic_bits"], m["fd"] ? 0 : 135) << m["name"];
  EXPECT_NEAR(load["classic_load"].get<double>(), 10 * 1.35 + 0.0135, 1e-9);
  EXPECT_LT(load["fd_load"].get<double>(), load["classic_load"].get<double>());
  // At a 1 ms I/O cycle the ten go out every 1 ms, Diagnostics still every 10 ms: 10 * 0.135 + 0.0135.
  const ProcessResult slow = RunHehpaEmu({"bus-load", "--bitrate", "1000000", "--io-us", "1000", "--json"});
  ASSERT_EQ(slow.exit_code, 0) << slow.err;
  const auto slow_load = nlohmann::json::parse(slow.out);
  EXPECT_NEAR(slow_load["classic_load"].get<double>(), 10 * 0.135 + 0.0135, 1e-9);
  EXPECT_EQ(slow_load["io_us"], 1000);
  // CAN FD (--can-fd) at 1/5 Mbit/s and 1 ms: SensorsFd (32 bytes) is 17 arbitration bits + 4 stuff bits
  // + 13 (CRC delimiter, ACK, EOF, IFS) at 1 Mbit/s, and 5 + 256 data bits + 65 stuff bits + 25 (stuff
  // count, CRC-21) + 7 fixed stuff bits at 5 Mbit/s: 34 us + 71.6 us every 1 ms = 10.56 %; the classic
  // sensor frames it replaces are not on that bus.
  const ProcessResult fd = RunHehpaEmu(
      {"bus-load", "--bitrate", "1000000", "--data-bitrate", "5000000", "--io-us", "1000", "--can-fd", "--json"});
  ASSERT_EQ(fd.exit_code, 0) << fd.err;
  const auto fd_load = nlohmann::json::parse(fd.out);
  for (const auto& m : fd_load["messages"]) {
    if (m["name"] == "SensorsFd") {
      EXPECT_NEAR(m["fd_load"].get<double>(), 0.1056, 1e-12);
    }
    if (m["name"] == "SensorsPiston") {
      EXPECT_EQ(m["fd_load"].get<double>(), 0.0);
    }
  }
  EXPECT_EQ(fd_load["load"], fd_load["fd_load"]);
  EXPECT_TRUE(fd_load["can_fd"].get<bool>());
  // One command either way: ValveCommand (voltages) or, with valve electronics, ValveSetpoint.
  const auto names = [](const nlohmann::json& report) {
    std::vector<std::string> out;
    for (const auto& m : report["messages"]) out.push_back(m["name"]);
    return out;
  };
  const std::vector<std::string> voltages = names(load);
  EXPECT_NE(std::find(voltages.begin(), voltages.end(), "ValveCommand"), voltages.end());
  EXPECT_EQ(std::find(voltages.begin(), voltages.end(), "ValveSetpoint"), voltages.end());
  const ProcessResult ve = RunHehpaEmu({"bus-load", "--bitrate", "1000000", "--valve-electronics", "on", "--json"});
  ASSERT_EQ(ve.exit_code, 0) << ve.err;
  const auto ve_load = nlohmann::json::parse(ve.out);
  const std::vector<std::string> setpoints = names(ve_load);
  EXPECT_EQ(std::find(setpoints.begin(), setpoints.end(), "ValveCommand"), setpoints.end());
  EXPECT_NE(std::find(setpoints.begin(), setpoints.end(), "ValveSetpoint"), setpoints.end());
  EXPECT_NEAR(ve_load["classic_load"].get<double>(), 10 * 1.35 + 0.0135, 1e-9);
  EXPECT_EQ(ve_load["valve_electronics"], true);
}

TEST(CliTest, DbcCommandPrintsTheShippedFile) {
  const ProcessResult r = RunHehpaEmu({"dbc"});
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, ReadFile(testing::SourcePath("io_bridge/hehpa.dbc")));
}

// Debian's python3-canmatrix, a reader no one here wrote: every cyclic message has its cycle time at a
// bench cycle of 1 ms (and the 10 ms Diagnostics at the default), events are spontaneous, the CAN FD
// packings FD frames and the rest classic, the bus named.
constexpr const char* kCanmatrixDbcReader = R"(
import sys, canmatrix.formats
db = canmatrix.formats.loadp_flat(sys.argv[1])
print("bus", db.attribute("DBName"))
for f in sorted(db.frames, key=lambda f: f.arbitration_id.id):
    print(f.name, f.cycle_time, f.attribute("GenMsgSendType", db), f.attribute("VFrameFormat", db), int(f.is_fd))
)";

TEST(CliTest, DbcAttributesReadByCanmatrix) {
  TempDir dir;
  const ProcessResult bench = RunHehpaEmu({"dbc", "--io-us", "1000"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  EXPECT_EQ(bench.err, "");
  // Vector's value for a bus with FD frames (canmatrix's reader stops a global string at its space).
  EXPECT_TRUE(Contains(bench.out, "BA_ \"BusType\" \"CAN FD\";\n"));
  WriteFile(dir / "bench.dbc", bench.out);
  testing::BackgroundProcess bench_reader("/usr/bin/python3", {"-c", kCanmatrixDbcReader, dir / "bench.dbc"});
  const ProcessResult read = bench_reader.Wait();
  ASSERT_EQ(read.exit_code, 0) << read.err;
  EXPECT_EQ(read.out,
            "bus HEHPA\n"
            "Control 0 Spontaneous StandardCAN 0\n"
            "FaultCommand 0 Spontaneous StandardCAN 0\n"
            "ValveCommand 1 Cyclic StandardCAN 0\n"
            "ValveSetpoint 1 Cyclic StandardCAN 0\n"
            "Tick 1 Cyclic StandardCAN 0\n"
            "ReferencePiston 1 Cyclic StandardCAN 0\n"
            "ReferenceAcceleration 1 Cyclic StandardCAN 0\n"
            "ReferenceFd 1 Cyclic StandardCAN_FD 1\n"
            "SensorsPiston 1 Cyclic StandardCAN 0\n"
            "SensorsPressure 1 Cyclic StandardCAN 0\n"
            "SensorsServoSpool 1 Cyclic StandardCAN 0\n"
            "SensorsPcSpool 1 Cyclic StandardCAN 0\n"
            "SensorsAcceleration 1 Cyclic StandardCAN 0\n"
            "SensorsFd 1 Cyclic StandardCAN_FD 1\n"
            "Status 1 Cyclic StandardCAN 0\n"
            "Diagnostics 10 Cyclic StandardCAN 0\n");
  // At the default 100 us, GenMsgCycleTime (whole ms) cannot state the cycle: said on stderr.
  const ProcessResult fast = RunHehpaEmu({"dbc"});
  ASSERT_EQ(fast.exit_code, 0);
  EXPECT_TRUE(Contains(fast.err, "CycleTime_us only")) << fast.err;
  testing::BackgroundProcess fast_reader("/usr/bin/python3",
                                         {"-c", kCanmatrixDbcReader, testing::SourcePath("io_bridge/hehpa.dbc")});
  const ProcessResult fast_read = fast_reader.Wait();
  ASSERT_EQ(fast_read.exit_code, 0) << fast_read.err;
  EXPECT_TRUE(Contains(fast_read.out, "SensorsPiston 0 Cyclic StandardCAN 0\n")) << fast_read.out;
  EXPECT_TRUE(Contains(fast_read.out, "Diagnostics 10 Cyclic StandardCAN 0\n")) << fast_read.out;
  EXPECT_EQ(RunHehpaEmu({"dbc", "--io-us", "0"}).exit_code, 2);
}

// Waits until the directory's lock file names a holder (it is written once the lock is held).
bool WaitForLockHolder(const std::string& dir) {
  for (int i = 0; i < 500; ++i) {
    if (!ReadFile(dir + "/.hehpa.lock").empty()) return true;
    usleep(10'000);
  }
  return false;
}

TEST(CliTest, ASecondRunIntoAnOutputDirectoryInUseIsRefusedNamingTheHolder) {
  // Two sims into one --out at once used to interleave their traces; now the second is refused (exit
  // 2) with the first's pid, and the first's outputs are whole.
  TempDir dir;
  const std::string out = dir / "shared";
  testing::BackgroundProcess first(
      HEHPA_EMU_PATH, {"sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "1", "--out", out});
  ASSERT_TRUE(WaitForLockHolder(out));
  const ProcessResult second = RunHehpaEmu({"sim", "--duration", "0.01", "--out", out});
  EXPECT_EQ(second.exit_code, 2) << second.err;
  EXPECT_TRUE(Contains(second.err, "is in use by another hehpa-emu (pid " + std::to_string(first.pid()) + ")"))
      << second.err;
  const ProcessResult done = first.Wait();
  ASSERT_EQ(done.exit_code, 0) << done.err;
  EXPECT_EQ(ReadTrace(out + "/trace.csv").rows(), 10001u);  // the first run's rows, and only them
  EXPECT_EQ(nlohmann::json::parse(ReadFile(out + "/summary.json"))["run"]["duration_s"], 1.0);
  // Once the holder is gone the directory is free again (the kernel drops the lock with the process).
  EXPECT_EQ(RunHehpaEmu({"sim", "--duration", "0.01", "--out", out}).exit_code, 0);
}

TEST(CliTest, SigintOrSigtermEndsARunAtAStepBoundaryWithItsOutputs) {
  // Ctrl-C used to end a run at once: no summary.json, a trace cut mid-row. Now the run ends at the
  // next I/O instant, writes the trace up to it and summary.json with status "interrupted", and
  // exits 128 + the signal.
  for (const int signal : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(signal);
    TempDir dir;
    const std::string out = dir / "o";
    testing::BackgroundProcess run(
        HEHPA_EMU_PATH, {"sim", "--mode", "realtime", "--on-overrun", "warn", "--duration", "10", "--out", out});
    ASSERT_TRUE(WaitForLockHolder(out));
    usleep(300'000);
    ASSERT_EQ(kill(run.pid(), signal), 0);
    const ProcessResult r = run.Wait();
    EXPECT_EQ(r.exit_code, 128 + signal) << r.err;
    EXPECT_TRUE(Contains(r.err, "interrupted by signal " + std::to_string(signal))) << r.err;
    const auto summary = nlohmann::json::parse(ReadFile(out + "/summary.json"));
    EXPECT_EQ(summary["status"], "interrupted");
    const auto trace = ReadTrace(out + "/trace.csv");  // whole rows only: ReadTrace refuses a cut one
    EXPECT_GT(trace.rows(), 100u);
    EXPECT_LT(trace.rows(), 100001u);
    EXPECT_EQ(summary["run"]["rows"].get<std::size_t>(), trace.rows());
  }
}

TEST(CliTest, AFullStandardOutputIsAWriteErrorNotSuccess) {
  // `sim > /dev/full` used to exit 0 with its summary lost.
  TempDir dir;
  const std::string command = std::string(HEHPA_EMU_PATH) + " sim --duration 0.01 --out " + (dir / "o") +
                              " > /dev/full 2> " + (dir / "err.txt");
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_TRUE(Contains(ReadFile(dir / "err.txt"), "writing to standard output failed: No space left on device"))
      << ReadFile(dir / "err.txt");
}

TEST(CliTest, RunWithoutACanInterfaceIsAConfigurationError) {
  TempDir dir;
  const ProcessResult r = RunHehpaEmu({"run", "--can", "nosuchcan0", "--mode", "lockstep", "--out", dir / "run"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "nosuchcan0")) << r.err;
}

TEST(CliTest, HelpPrintsTheFlagsAndExitsWith0) {
  const ProcessResult r = RunHehpaEmu({"sim", "--help"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_TRUE(Contains(r.out, "--valve-input"));
}

}  // namespace
}  // namespace hehpa
