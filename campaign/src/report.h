// SPDX-License-Identifier: Apache-2.0
#pragma once
// A campaign's report: report.txt (its head printed), report.json, and report.html with every run
// worst first, the verdict plane and the worst runs' traces; every failing run with the command that
// replays it alone.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/campaign/campaign.h"

namespace hehpa::campaign {

/// A line's verdict is anything but "pass".
bool Failed(const nlohmann::ordered_json& line);

/// The command that replays run `run` of `spec` alone, into OUT/replay-RUN.
std::string ReplayCommand(const fault_injection::CampaignSpec& spec, std::int64_t run, const std::string& out_dir);

/// Writes the report of `lines` (of `expected_runs`) into out_dir; `spec` null when it is gone (a
/// merge of an old spec: no replays). Returns true when every run has a result and passed.
bool WriteReport(const std::string& out_dir, const fault_injection::CampaignSpec* spec,
                 const std::vector<nlohmann::ordered_json>& lines, std::int64_t expected_runs, double wall_s, int worst,
                 Plotter* plotter);

}  // namespace hehpa::campaign
