// SPDX-License-Identifier: Apache-2.0
#pragma once
// Running a fault campaign: every run of a spec in a forked worker process (one crash or hang is
// that run's verdict, never the campaign's end), each finished run appended at once to
// OUT/results.jsonl as one whole line, resumable after any kill, sliceable into shards for a
// cluster, and a report (text, JSON, HTML with plots) that names the command replaying each failure.

#include <csignal>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/io_bridge/dds_options.h"

namespace hehpa::campaign {

/// (label, trace.csv path) of the traces a plot draws.
using TraceList = std::vector<std::pair<std::string, std::string>>;

/// The report's and the replays' plots, drawn by the front end (apps/plots.h). A plotter throws a
/// std::exception when it cannot draw; the report then says so and goes on without them.
class Plotter {
 public:
  virtual ~Plotter() = default;
  /// One or more traces into out_dir/*.png (a replay's plots).
  virtual void DrawTraces(const std::string& out_dir, const TraceList& traces) = 0;
  /// The report's verdicts.png (each run's verdict over the axes campaign.json describes: the first
  /// two numbers as the plane, a panel per value of the category axes) and worst-runs.png (the
  /// worst runs' traces, labelled).
  virtual void DrawCampaign(const std::string& out_dir, const std::string& results_path,
                            const std::string& campaign_json_path, const TraceList& worst_traces) = 0;
};

/// The user's controller, a process on the bus, in place of the built-in one in-process. Each run
/// starts `command` (through /bin/sh) with its placeholders replaced, runs the plant as a bus node
/// against it, and stops it; each worker has its own bus: a CAN interface, or a DDS domain.
/// Where a run's trace goes (hil/trace_file.h): none without a folder.
struct TraceOutput {
  std::string dir;             ///< the trace file is DIR/trace.csv (.h5, .mat)
  std::string format = "csv";  ///< csv, hdf5, mat
  int every = 1;               ///< every N-th I/O step, and each fault's start and end
};

/// How a campaign reports its progress on standard error.
struct ProgressSettings {
  enum class Mode { kOff, kTerminal, kLines };
  Mode mode = Mode::kOff;
  double every_s = 10;         ///< kLines: a line this often
  std::size_t every_runs = 0;  ///< kLines: a line every this many runs instead (0: by time)
};

struct ExternalController {
  /// {iface} (CAN) {dds_domain} (DDS) {step_us} {params} (the run's parameter set, a JSON file)
  /// {profile} {controller} (the run's ftsmc/smc) {run} {seed} {run_dir} (where controller.stdout and
  /// .stderr are kept) {spec_dir} (the spec's folder, absolute)
  std::string command;
  std::vector<std::string> can_interfaces;  ///< one per worker
  bool dds = false;                         ///< on DDS instead: worker i in domain dds_options.domain_id + i
  io_bridge::DdsOptions dds_options;
  /// No command: a controller that stays up (a box) on the one interface; runs go one after another,
  /// each starting when it answers the plant's Status(waiting) with Control(start).
  bool attach = false;
  bool realtime = false;  ///< wall-clock pacing instead of lockstep
  double timeout_s = 10;  ///< for Control(start), and in lockstep for each Tick: longer is controller_timeout
  bool enabled() const { return !command.empty() || attach; }
};

/// How one run is executed: in-process (optionally quantized as the bus would), or against an
/// external controller on the bus of worker `slot`, keeping its files in `run_dir`.
struct RunEnvironment {
  const ExternalController* controller = nullptr;
  std::size_t slot = 0;
  std::string run_dir;
  bool bus_quantization = false;
};

struct CampaignOptions {
  std::string spec_path;
  std::string out_dir;
  int jobs = 0;  ///< 0: one per CAN interface with an external controller, else 2
  bool resume = false;
  std::string shard = "0/1";
  std::int64_t replay = -1;    ///< >= 0: run only this one, with its trace, into out_dir
  double run_timeout_s = 120;  ///< a run still going after this is killed and recorded as "timeout"
  int worst = 3;               ///< worst runs replayed with traces for the report
  TraceOutput replay_trace;    ///< --replay's trace format and decimation (its dir is out_dir)
  ProgressSettings progress;   ///< the front end sets it from the terminal, -q and --progress-every
  Plotter* plotter = nullptr;  ///< null: no plots
  ExternalController controller;
  bool bus_quantization = false;  ///< in-process: commands and sensors quantized as the bus codecs do
  std::string junit_path;         ///< non-empty: a JUnit XML file of the results (of the shard), for CI systems
  /// Set to a signal's number by a SIGINT/SIGTERM handler: no more runs start, the running ones get
  /// `stop_grace_s` to finish and are then killed (recorded `killed`: --resume runs them again).
  const volatile std::sig_atomic_t* interrupt = nullptr;
  double stop_grace_s = 10;
};

/// hil's check of a run's parameter overrides (fault_injection::OverrideCheck): each applies to the
/// reference set. Throws ConfigError for a bad one.
void CheckParameterOverrides(const std::vector<std::string>& overrides);

/// A campaign spec file with every run's overrides checked. Throws ConfigError.
fault_injection::CampaignSpec LoadCampaign(const std::string& path);

/// The settings a run is set up from (the spec's parameter file and overrides, step and I/O cycle,
/// profile, faults, acceptance window), checked by setting up each of fault_injection::ProbeRuns as it
/// would run: every axis value against the cross-key constraints, the profile files, faults that
/// could never act. ConfigError (exit 2) before anything runs, instead of runs coming out `invalid`.
void CheckCampaignSetup(const fault_injection::CampaignSpec& spec, bool on_a_bus);

/// One run from this process: the line results.jsonl gets for it. With `trace.dir`, its trace too
/// (its format's summary is the line). Against an external controller, a controller that crashes,
/// exits early, never starts the run or stops answering gives the verdict controller_crashed or
/// controller_timeout, with its stderr's tail.
nlohmann::ordered_json ExecuteCampaignRun(const fault_injection::CampaignSpec& spec,
                                          const fault_injection::CampaignRun& run, const TraceOutput& trace = {},
                                          const RunEnvironment& environment = {});

/// `hehpa-emu campaign`: true when every run (of the shard) has a result and passed. Throws
/// emulator::ConfigError for a bad spec or option, emulator::SetupError when the results cannot be
/// written.
bool RunCampaign(const CampaignOptions& options);

/// `hehpa-emu merge`: joins the results of shards (same spec) into out_dir and reports; true when
/// every run of the campaign has a result and passed.
bool RunCampaignMerge(const std::string& out_dir, const std::vector<std::string>& shard_dirs, Plotter* plotter,
                      const std::string& junit_path = {});

/// The lines of a results file, in file order; a torn last line (a kill in mid-write) is dropped and,
/// with `repair`, cut off the file. Throws ConfigError for a line that is not a result, or (with
/// `run_count` >= 0) whose run is not one of the campaign's 0 .. run_count - 1.
std::vector<nlohmann::ordered_json> ReadCampaignResults(const std::string& path, bool repair,
                                                        std::int64_t run_count = -1);

}  // namespace hehpa::campaign
