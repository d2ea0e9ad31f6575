// SPDX-License-Identifier: Apache-2.0
#pragma once
// PNG plots of one or more traces, drawn by the plot script compiled into the binary and run by
// Debian's python3 with matplotlib (HEHPA_PYTHON overrides the interpreter).

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hehpa/campaign/campaign.h"

namespace hehpa::apps {

class PlotError : public std::runtime_error {
 public:
  explicit PlotError(const std::string& message) : std::runtime_error(message) {}
};

/// Draws `traces` (label, trace.csv path) into out_dir/*.png. Throws PlotError.
void RenderPlots(const std::string& out_dir, const std::vector<std::pair<std::string, std::string>>& traces);

/// A campaign report's plots into out_dir: verdicts.png (each run's verdict over the first two
/// numeric axes, or over the run index) and worst-runs.png (acceleration and brake pressure of the
/// worst runs' traces). Throws PlotError.
void RenderCampaignPlots(const std::string& out_dir, const std::string& results_path,
                         const std::string& campaign_json_path,
                         const std::vector<std::pair<std::string, std::string>>& worst_traces);

/// The campaign report's plotter, over the two functions above.
class PythonPlotter final : public campaign::Plotter {
 public:
  void DrawTraces(const std::string& out_dir, const campaign::TraceList& traces) override {
    RenderPlots(out_dir, traces);
  }
  void DrawCampaign(const std::string& out_dir, const std::string& results_path, const std::string& campaign_json_path,
                    const campaign::TraceList& worst_traces) override {
    RenderCampaignPlots(out_dir, results_path, campaign_json_path, worst_traces);
  }
};

}  // namespace hehpa::apps
