// SPDX-License-Identifier: Apache-2.0
#pragma once
// A campaign's report: report.txt (its head printed), report.json, report.md and report.html with
// every run worst first, the verdicts per category, the verdict plots and the worst runs' traces;
// every failing run with the command that replays it alone.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/campaign/campaign.h"

namespace hehpa::campaign {

/// A line's verdict is anything but "pass".
bool Failed(const nlohmann::ordered_json& line);

/// How the report's runs are replayed: the flags each replay command needs besides the spec (the
/// controller and its bus), and how the worst runs are rerun for their traces.
struct ReplaySetup {
  std::string flags;
  RunEnvironment environment;  ///< its run_dir is set per replay
  bool rerun_worst = true;     ///< false: nothing to rerun them with (a merge of runs on a bus)
};

/// The flags that make a replay run as `options` ran the campaign ("" in-process).
std::string ReplayFlags(const CampaignOptions& options);

/// The command that replays run `run` of `spec` alone, into OUT/replay-RUN.
std::string ReplayCommand(const fault_injection::CampaignSpec& spec, std::int64_t run, const std::string& out_dir,
                          const ReplaySetup& replay);

/// A JUnit XML file of `lines` as CI systems (Jenkins, GitLab) read it: one testsuite named
/// `suite_name` (tests, failures, errors, time), one testcase per run named by its axis values, with
/// its time; a run that did not pass has a <failure> (its criteria, or the controller's crash or
/// timeout) or, when the emulator could not run it (crashed, timeout, invalid), an <error>, each
/// message naming the command that replays it; <system-out> holds an external controller's stderr tail.
void WriteJUnit(const std::string& path, const std::string& suite_name,
                const std::vector<nlohmann::ordered_json>& lines, double wall_s,
                const fault_injection::CampaignSpec* spec, const std::string& out_dir, const ReplaySetup& replay);

/// Writes the report of `lines` (of `expected_runs`) into out_dir: report.txt (its head printed),
/// report.json, report.md (for a CI job's summary) and report.html (one file, its plots embedded),
/// with the verdicts per value of each category axis of `axes` (campaign.json's) and every failing
/// run's replay command; `spec` null when it is gone (a merge of an old spec: no replays, no
/// criteria). Returns true when every run has a result and passed.
bool WriteReport(const std::string& out_dir, const fault_injection::CampaignSpec* spec,
                 const nlohmann::ordered_json& axes, const std::vector<nlohmann::ordered_json>& lines,
                 std::int64_t expected_runs, double wall_s, int worst, Plotter* plotter, const ReplaySetup& replay);

}  // namespace hehpa::campaign
