#pragma once
// Running a fault campaign: every run of a spec in a forked worker process (one crash or hang is
// that run's verdict, never the campaign's end), each finished run appended at once to
// OUT/results.jsonl as one whole line, resumable after any kill, sliceable into shards for a
// cluster, and a report (text, JSON, HTML with plots) that names the command replaying each failure.

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/fault_injection/campaign.h"

namespace hehpa {

struct CampaignOptions {
  std::string spec_path;
  std::string out_dir;
  int jobs = 2;
  bool resume = false;
  std::string shard = "0/1";
  std::int64_t replay = -1;     ///< >= 0: run only this one, with its trace, into out_dir
  double run_timeout_s = 120;   ///< a run still going after this is killed and recorded as "timeout"
  int worst = 3;                ///< worst runs replayed with traces for the report
  bool plots = true;            ///< draw the report's PNGs (python3-matplotlib)
};

/// One run in this process: the line results.jsonl gets for it. With `trace_path`, its trace too.
nlohmann::ordered_json ExecuteCampaignRun(const faults::CampaignSpec& spec, const faults::CampaignRun& run,
                                          const std::string& trace_path = {});

/// `hehpa-emu campaign`. Returns the exit code: 0 when every run passed, 6 when some did not.
int RunCampaign(const CampaignOptions& options);

/// `hehpa-emu merge`: joins the results of shards (same spec) into out_dir and reports.
int RunCampaignMerge(const std::string& out_dir, const std::vector<std::string>& shard_dirs, bool plots);

/// The lines of a results file, in file order; a torn last line (a kill in mid-write) is dropped and,
/// with `repair`, cut off the file. Throws ConfigError for a line that is not a result.
std::vector<nlohmann::ordered_json> ReadCampaignResults(const std::string& path, bool repair);

inline constexpr int kExitCampaignFailures = 6;

}  // namespace hehpa
