// SPDX-License-Identifier: Apache-2.0
#include "hehpa/campaign/campaign.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <set>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/interrupt.h"
#include "hehpa/hil/metrics.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/hil/session.h"
#include "hehpa/hil/plant_bus_node.h"
#include "hehpa/hil/trace_csv.h"
#include "hehpa/io_bridge/links.h"
#include "hehpa/io_bridge/message_gate.h"
#include "hehpa/io_bridge/socketcan.h"
#include "axis_values.h"
#include "controller_process.h"
#include "report.h"
#include "results_file.h"

namespace hehpa::campaign {

using json = nlohmann::ordered_json;  // as results_file.cpp and report.cpp (one unity translation unit)

namespace {

using emulator::ConfigError;
using emulator::FormatNumber;
using emulator::SetupError;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

json BaseLine(const fault_injection::CampaignRun& run) {
  json values = json::object(), texts = json::object();
  for (std::size_t a = 0; a < run.values.size(); ++a) {
    values[run.values[a].first] = AxisValueOf(run, a).value;
    texts[run.values[a].first] = run.values[a].second;
  }
  return {{"run", run.index},
          {"values", values},
          {"values_text", texts},
          {"seed", run.seed},
          {"controller", run.controller},
          {"profile", run.profile},
          {"tool", hil::ToolJson()}};
}

// ----- the workers -----
// A pool of forked worker processes, one per job, each running run after run: the parent writes a
// run's index as a line to the worker, the worker writes the run's result as one JSON line back. A
// process per run cost more than the run itself (fork, copy-on-write faults, a cold heap: 8 ms
// against 2 ms of simulation); a pool keeps the isolation that matters: a run that crashes or hangs
// takes only its worker down, is recorded so, and a fresh worker takes the next run.

struct Worker {
  pid_t pid = -1;
  int to_worker = -1;     ///< run indices, one per line
  int from_worker = -1;   ///< result lines
  std::size_t slot = 0;   ///< its bus, with an external controller
  std::int64_t run = -1;  ///< the run it is on; -1: idle
  std::string output;     ///< the result line so far
  Clock::time_point started;
  bool killed_for_time = false;
  bool killed_for_stop = false;  ///< the campaign was interrupted and its grace period ran out
};

std::string RunResultLine(const fault_injection::CampaignSpec& spec, std::int64_t index,
                          const RunEnvironment& environment) {
  try {
    if (const char* crash = std::getenv("HEHPA_CAMPAIGN_CRASH_RUN"); crash && std::to_string(index) == crash) {
      std::abort();  // test hook: a run that dies the way a real bug would
    }
    const fault_injection::CampaignRun run = fault_injection::MaterializeRun(spec, index);
    return ExecuteCampaignRun(spec, run, {}, environment).dump();
  } catch (const std::exception& e) {
    return json({{"run", index}, {"verdict", "invalid"}, {"message", e.what()}, {"tool", hil::ToolJson()}}).dump();
  }
}

RunEnvironment EnvironmentFor(const CampaignOptions& options, std::int64_t run, std::size_t slot);

// In the worker: a run per index line until the parent closes the pipe, then leave without running
// the parent's atexit work.
[[noreturn]] void WorkerMain(const fault_injection::CampaignSpec& spec, const CampaignOptions& options,
                             std::size_t slot, int in_fd, int out_fd, pid_t parent) {
  // A worker does not outlive its campaign (killed with -9, it cannot close the pipes in time).
  if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(3);
  // Ctrl-C reaches the terminal's whole process group: the campaign decides for its workers (it lets
  // their runs finish). A SIGTERM sent to a worker ends it (a scheduler's: `killed`), not the
  // campaign's handler it inherited.
  std::signal(SIGINT, SIG_IGN);
  std::signal(SIGTERM, SIG_DFL);
  std::string pending;
  for (;;) {
    std::size_t newline = pending.find('\n');
    while (newline == std::string::npos) {
      char buffer[256];
      const ssize_t n = read(in_fd, buffer, sizeof buffer);
      if (n == 0) _exit(0);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) _exit(3);
      pending.append(buffer, static_cast<std::size_t>(n));
      newline = pending.find('\n');
    }
    const std::int64_t index = std::stoll(pending.substr(0, newline));
    pending.erase(0, newline + 1);
    try {
      WriteAll(out_fd, RunResultLine(spec, index, EnvironmentFor(options, index, slot)) + "\n", "campaign worker");
    } catch (...) {
      _exit(3);
    }
  }
}

// Progress as the campaign goes: on a terminal one line rewritten in place; in a log (Slurm, CI) a
// line every `every_s` seconds or `every_runs` runs, timestamped by the logger; none with -q.
class Progress {
 public:
  Progress(std::size_t total, const ProgressSettings& settings)
      : total_(total), settings_(settings), started_(Clock::now()), last_(started_) {}
  void Update(std::size_t done, std::size_t failed, bool final = false) {
    if (settings_.mode == ProgressSettings::Mode::kOff) return;
    const auto now = Clock::now();
    if (settings_.mode == ProgressSettings::Mode::kTerminal) {
      if (!final && now - last_ < std::chrono::milliseconds(200)) return;
      last_ = now;
      std::fprintf(stderr, "\r%s   %s", Line(done, failed, now).c_str(), final ? "\n" : "");
      std::fflush(stderr);
      return;
    }
    const bool by_time = settings_.every_runs == 0 && now - last_ >= std::chrono::duration<double>(settings_.every_s);
    const bool by_runs = settings_.every_runs > 0 && done >= last_done_ + settings_.every_runs;
    if (!(by_time || by_runs || (final && done != last_done_))) return;
    last_ = now;
    last_done_ = done;
    hil::LogInfo(Line(done, failed, now));
  }

 private:
  std::string Line(std::size_t done, std::size_t failed, Clock::time_point now) const {
    const double elapsed = std::chrono::duration<double>(now - started_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
    const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
    char text[200];
    std::snprintf(text, sizeof text,
                  "campaign: %zu/%zu runs (%.0f %%), %zu passed, %zu failed, %.1f runs/s, ETA %.0f s", done, total_,
                  total_ > 0 ? 100.0 * static_cast<double>(done) / static_cast<double>(total_) : 100.0, done - failed,
                  failed, rate, left);
    return text;
  }
  std::size_t total_;
  ProgressSettings settings_;
  Clock::time_point started_, last_;
  std::size_t last_done_ = 0;
};

// The run's own folder, for what an external controller leaves.
std::string RunDir(const CampaignOptions& options, std::int64_t run) {
  return (fs::path(options.out_dir) / "runs" / ("run-" + std::to_string(run))).string();
}

RunEnvironment EnvironmentFor(const CampaignOptions& options, std::int64_t run, std::size_t slot) {
  RunEnvironment environment;
  environment.bus_quantization = options.bus_quantization;
  if (options.controller.enabled()) {
    environment.controller = &options.controller;
    environment.slot = slot;
    environment.run_dir = RunDir(options, run);
  }
  return environment;
}

void RunWorkers(const fault_injection::CampaignSpec& spec, const CampaignOptions& options,
                const std::vector<std::int64_t>& todo, int jobs, ResultsFile& results, std::size_t& failed) {
  const double timeout_s = options.run_timeout_s;
  std::vector<Worker> workers;
  std::size_t next = 0, done = 0;
  Progress progress(todo.size(), options.progress);
  const auto record = [&](const json& line) {
    if (Failed(line)) ++failed;
    results.Append(line);
    ++done;
    if (hil::LogEnabled(hil::LogLevel::kDebug)) {
      hil::LogDebug("campaign: run " + std::to_string(line.value("run", std::int64_t{-1})) + " " +
                    line.value("verdict", std::string("?")) + " in " +
                    emulator::FormatNumber(std::round(line.value("wall_ms", 0.0) * 1000) / 1000) + " ms");
    }
    progress.Update(done, failed);
  };
  const auto spawn = [&](std::size_t slot) {
    int to_worker[2], from_worker[2];
    if (pipe2(to_worker, O_CLOEXEC) != 0 || pipe2(from_worker, O_CLOEXEC) != 0) {
      throw SetupError(std::string("campaign: pipe: ") + std::strerror(errno));
    }
    std::fflush(nullptr);  // nothing buffered is written twice by the child
    const pid_t parent = getpid();
    const pid_t pid = fork();
    if (pid < 0) throw SetupError(std::string("campaign: fork: ") + std::strerror(errno));
    if (pid == 0) {
      // The other workers' pipe ends: held here, they would keep those workers from seeing their end.
      for (const Worker& other : workers) {
        close(other.to_worker);
        close(other.from_worker);
      }
      close(to_worker[1]);
      close(from_worker[0]);
      WorkerMain(spec, options, slot, to_worker[0], from_worker[1], parent);
    }
    close(to_worker[0]);
    close(from_worker[1]);
    Worker w;
    w.pid = pid;
    w.to_worker = to_worker[1];
    w.from_worker = from_worker[0];
    w.slot = slot;
    workers.push_back(std::move(w));
  };
  // A worker's end: reaped, and the run it was on recorded as what ended it.
  const auto bury = [&](Worker& w) {
    close(w.to_worker);  // first: an idle worker ends at this end of file
    int status = 0;
    while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
    close(w.from_worker);
    if (w.run < 0) return;
    json line;
    try {  // the run's own description, from the spec (it is deterministic), with what ended it
      line = BaseLine(fault_injection::MaterializeRun(spec, w.run));
    } catch (const std::exception&) {
      line = {{"run", w.run}};
    }
    // A signal the run cannot have raised itself came from outside (the OOM killer, a scheduler, a
    // user): not the run's fault, and --resume runs it again. A run's own faults (SIGSEGV, SIGABRT,
    // SIGFPE, ...) are `crashed`.
    const bool from_outside = !w.killed_for_time && !w.killed_for_stop && WIFSIGNALED(status) &&
                              (WTERMSIG(status) == SIGKILL || WTERMSIG(status) == SIGTERM ||
                               WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGHUP);
    line["verdict"] = w.killed_for_time ? "timeout" : from_outside || w.killed_for_stop ? "killed" : "crashed";
    line["message"] = w.killed_for_time   ? "killed after " + emulator::FormatNumber(timeout_s) + " s"
                      : w.killed_for_stop ? "still running " + emulator::FormatNumber(options.stop_grace_s) +
                                                " s after the campaign was interrupted; --resume runs it again"
                      : from_outside ? "the worker was killed by " + SignalName(WTERMSIG(status)) +
                                           " from outside the run; --resume runs it again"
                      : WIFSIGNALED(status) ? "the worker died of " + SignalName(WTERMSIG(status))
                                            : "the worker exited with status " + std::to_string(WEXITSTATUS(status)) +
                                                  " without a result";
    record(line);
  };
  const std::size_t pool = std::min(todo.size(), static_cast<std::size_t>(std::max(jobs, 1)));
  const auto interrupted = [&] { return options.interrupt != nullptr && *options.interrupt != 0; };
  std::optional<Clock::time_point> stop_asked;
  // Until every started run is recorded, and while not interrupted, until every run is started.
  while (done < next || (next < todo.size() && !interrupted())) {
    if (interrupted() && !stop_asked) {
      stop_asked = Clock::now();
      std::fprintf(stderr, "\ncampaign: %s: no more runs start; the %zu running get %s s to finish\n",
                   hil::SignalName(*options.interrupt).c_str(), next - done,
                   emulator::FormatNumber(options.stop_grace_s).c_str());
    }
    const bool starting = !interrupted();
    // Every slot has a worker while runs are left to start; every idle worker gets the next run.
    for (std::size_t slot = 0; starting && slot < pool && next < todo.size(); ++slot) {
      if (std::none_of(workers.begin(), workers.end(), [&](const Worker& w) { return w.slot == slot; })) spawn(slot);
    }
    for (Worker& w : workers) {
      if (!starting || w.run >= 0 || next >= todo.size()) continue;
      w.run = todo[next++];
      w.started = Clock::now();
      w.killed_for_time = false;
      WriteAll(w.to_worker, std::to_string(w.run) + "\n", "campaign: to a worker");
    }
    std::vector<pollfd> polls;
    polls.reserve(workers.size());
    for (const Worker& w : workers) polls.push_back({w.from_worker, POLLIN, 0});
    // Once interrupted, wake when the grace period ends, not at the next 100 ms.
    int wait_ms = 100;
    if (stop_asked) {
      const double left_ms =
          options.stop_grace_s * 1e3 - std::chrono::duration<double, std::milli>(Clock::now() - *stop_asked).count();
      wait_ms = static_cast<int>(std::clamp(std::ceil(left_ms), 1.0, 100.0));
    }
    const int ready = poll(polls.data(), polls.size(), wait_ms);
    if (ready < 0 && errno != EINTR) throw SetupError(std::string("campaign: poll: ") + std::strerror(errno));
    progress.Update(done, failed);  // a line by time, also while long runs go on
    for (std::size_t i = workers.size(); i-- > 0;) {
      Worker& w = workers[i];
      bool ended = false;
      if (ready > 0 && (polls[i].revents & (POLLIN | POLLHUP | POLLERR))) {
        char buffer[4096];
        const ssize_t n = read(w.from_worker, buffer, sizeof buffer);
        if (n > 0) {
          w.output.append(buffer, static_cast<std::size_t>(n));
        } else if (n == 0 || errno != EINTR) {
          ended = true;
        }
      }
      if (const std::size_t newline = w.output.find('\n'); newline != std::string::npos && w.run >= 0) {
        json line;
        bool parsed = false;
        try {
          line = json::parse(w.output.substr(0, newline));
          parsed = line.is_object() && line.value("run", std::int64_t{-1}) == w.run;
        } catch (const json::exception&) {
        }
        w.output.erase(0, newline + 1);
        if (parsed) {
          record(line);
          w.run = -1;
        } else {  // a worker that writes something else is broken: end it, its run crashed
          kill(w.pid, SIGKILL);
        }
      }
      if (!ended && w.run >= 0 && !w.killed_for_time &&
          std::chrono::duration<double>(Clock::now() - w.started).count() > timeout_s) {
        kill(w.pid, SIGKILL);
        w.killed_for_time = true;
      }
      if (!ended && w.run >= 0 && !w.killed_for_time && !w.killed_for_stop && stop_asked &&
          std::chrono::duration<double>(Clock::now() - *stop_asked).count() > options.stop_grace_s) {
        kill(w.pid, SIGKILL);
        w.killed_for_stop = true;
      }
      if (ended) {
        bury(w);
        workers.erase(workers.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  for (Worker& w : workers) {  // idle: closing its pipe ends it
    w.run = -1;
    bury(w);
  }
  progress.Update(done, failed, true);
}

json CampaignInfo(const fault_injection::CampaignSpec& spec, const fault_injection::Shard& shard) {
  return {{"spec", fs::absolute(spec.path).string()},
          {"digest", spec.digest},
          {"name", spec.name},
          {"runs", fault_injection::RunCount(spec)},
          {"shard", shard.ToString()},
          {"axes", AxesJson(spec)},
          {"tool", hil::ToolJson()}};
}

}  // namespace

void CheckParameterOverrides(const std::vector<std::string>& overrides) {
  hil::ParameterSet probe = hil::ReferenceParameters();
  for (const std::string& o : overrides) hil::ApplyParameterOverride(probe, o);
}

fault_injection::CampaignSpec LoadCampaign(const std::string& path) {
  return fault_injection::LoadCampaignSpec(path, CheckParameterOverrides,
                                           [](const std::string& key) { return hil::IsIntegerParameter(key); });
}

namespace {

// Worker `slot`'s DDS domain.
std::uint32_t DdsDomainOf(const ExternalController& controller, std::size_t slot) {
  return controller.dds_options.domain_id + static_cast<std::uint32_t>(slot);
}

// The profile as the run names it, a CSV relative to the spec's folder made absolute.
std::string ProfileName(const fault_injection::CampaignSpec& spec, const fault_injection::CampaignRun& run) {
  std::string name = run.profile;
  if (name != "sine" && name != "pulse" && !fs::path(name).is_absolute() && !spec.base_dir.empty()) {
    name = (fs::path(spec.base_dir) / name).string();
  }
  return name;
}

std::string ExternalControllerCommand(const ExternalController& controller, const fault_injection::CampaignSpec& spec,
                                      const fault_injection::CampaignRun& run, std::size_t slot,
                                      const std::string& run_dir) {
  return SubstitutePlaceholders(controller.command,
                                {{"iface", controller.dds ? "" : controller.can_interfaces.at(slot)},
                                 {"dds_domain", controller.dds ? std::to_string(DdsDomainOf(controller, slot)) : ""},
                                 {"step_us", std::to_string(spec.io_us > 0 ? spec.io_us : spec.step_us)},
                                 // Absolute: the command runs in the run's folder, not the campaign's.
                                 {"params", (fs::absolute(run_dir) / "params.json").string()},
                                 {"profile", ProfileName(spec, run)},
                                 {"controller", run.controller},
                                 {"run", std::to_string(run.index)},
                                 {"seed", std::to_string(run.seed)},
                                 {"run_dir", fs::absolute(run_dir).string()},
                                 {"spec_dir", fs::absolute(spec.base_dir.empty() ? "." : spec.base_dir).string()}},
                                "--controller-cmd");
}

// Everything a run is set up from, built (and checked: ConfigError) the same way when a run executes
// and when the spec is loaded. Not movable: the binding holds the parameter set by reference.
class RunSetup {
 public:
  RunSetup(const fault_injection::CampaignSpec& spec, const fault_injection::CampaignRun& run, bool on_a_bus)
      : set(hil::LoadParameterSet(spec.params_file, run.overrides, spec.duration_s)),
        config(ConfigOf(spec, run, set)),
        profile(profiles::MakeAccelerationProfile(ProfileName(spec, run), set.scenario)),
        faults(run.scenario, set, config.step_ns) {
    if (run.scenario.HasBusFaults() && !on_a_bus) {
      throw emulator::ConfigError(spec.origin +
                                  ": bus faults need a transport: give the campaign --controller-cmd and --can");
    }
    config.faults = &faults;
    const std::int64_t steps = emulator::StepCount(config.duration_s, config.step_ns);  // a whole number of steps
    if (steps % config.io_steps != 0) {
      throw emulator::ConfigError(spec.origin + ": the duration " + FormatNumber(config.duration_s) +
                                  " s is not a whole number of I/O cycles of " + std::to_string(spec.io_us) + " us");
    }
    // The campaign's criteria judge every run (a run's scenario has none of its own).
    fault_injection::CheckAcceptanceFitsRun(spec.acceptance, config.duration_s, spec.origin);
    fault_injection::CheckScenarioFitsRun(run.scenario, config.duration_s, on_a_bus);
  }
  RunSetup(const RunSetup&) = delete;
  RunSetup& operator=(const RunSetup&) = delete;

  const hil::ParameterSet set;
  hil::SessionConfig config;
  const std::unique_ptr<profiles::AccelerationProfile> profile;
  hil::ScenarioBinding faults;

 private:
  static hil::SessionConfig ConfigOf(const fault_injection::CampaignSpec& spec, const fault_injection::CampaignRun& run,
                                     const hil::ParameterSet& set) {
    hil::SessionConfig config;
    config.step_ns = static_cast<std::int64_t>(spec.step_us) * 1000;
    config.io_steps = spec.io_us > 0 ? spec.io_us / spec.step_us : 1;
    config.valve_electronics = spec.valve_electronics;
    config.duration_s = set.scenario.t_end;
    config.disturbance = run.disturbance;
    return config;
  }
};

}  // namespace

void CheckCampaignSetup(const fault_injection::CampaignSpec& spec, bool on_a_bus) {
  for (const fault_injection::CampaignRun& probe : fault_injection::ProbeRuns(spec)) {
    try {
      const RunSetup setup(spec, probe, on_a_bus);
    } catch (const emulator::ConfigError& e) {
      const std::string values = fault_injection::DescribeValues(probe);
      throw emulator::ConfigError("campaign spec, checked before any run on " +
                                  (probe.index >= 0 ? "run " + std::to_string(probe.index) : std::string("a probe")) +
                                  (values.empty() ? "" : " (" + values + ")") + ": " + e.what());
    }
  }
}

json ExecuteCampaignRun(const fault_injection::CampaignSpec& spec, const fault_injection::CampaignRun& run,
                        const TraceOutput& trace, const RunEnvironment& environment) {
  json line = BaseLine(run);
  const ExternalController* external = environment.controller;
  RunSetup setup(spec, run, external != nullptr);
  const hil::ParameterSet& set = setup.set;
  hil::SessionConfig& config = setup.config;
  const auto& profile = setup.profile;
  hil::ScenarioBinding& faults = setup.faults;
  hil::MetricsRecorder metrics(
      hil::PlanMetrics(set, config.step_ns, config.disturbance, spec.acceptance.settle_after_s));
  std::vector<hil::TraceSink*> sinks = {&metrics};
  std::unique_ptr<hil::TraceFile> writer;
  std::optional<hil::DecimatingTraceSink> decimated;
  if (!trace.dir.empty()) {
    hil::TraceFileSetup trace_setup;
    trace_setup.columns = hil::TraceColumnsFor(/*controller_internal=*/true);
    trace_setup.metadata_json = json{
        {"tool", hil::ToolJson()},
        {"parameters", hil::ParameterSetToJson(set)},
        {"run", line},
        {"scenario_yaml",
         run.scenario_yaml}}.dump();
    writer = hil::OpenTraceFile(trace.format, trace.dir, trace_setup);
    hil::TraceSink* sink = writer.get();
    if (trace.every > 1) {
      sink = &decimated.emplace(*sink, static_cast<std::int64_t>(trace.every) * (config.io_ns() / config.step_ns));
    }
    sinks.push_back(sink);
  }

  hil::SessionResult result;
  std::optional<std::string> controller_verdict;  // controller_crashed or controller_timeout
  std::string controller_message;
  if (external == nullptr) {
    hil::ControllerSource controller(
        run.controller == "smc" ? controller_ref::ControllerKind::kSmc : controller_ref::ControllerKind::kFtsmc, set,
        config.io_ns(), config.valve_electronics);
    std::optional<hil::QuantizingSource> quantized;
    hil::ValveSource& source =
        environment.bus_quantization ? static_cast<hil::ValveSource&>(quantized.emplace(controller)) : controller;
    result = hil::RunSession(set, config, *profile, source, sinks);
  } else {
    // The plant as a bus node on this worker's interface, the user's controller on the other end.
    const std::string& run_dir = environment.run_dir;
    std::error_code error;
    fs::create_directories(run_dir, error);
    if (error) throw emulator::SetupError("campaign: run folder '" + run_dir + "': " + error.message());
    hil::WriteJsonFile(fs::path(run_dir) / "params.json", hil::ParameterSetToJson(set));
    config.realtime = external->realtime;
    hil::PlantBusNodeOptions node_options = hil::PlantBusNodeOptionsFor(
        set, external->realtime ? io_bridge::RunMode::kRealtime : io_bridge::RunMode::kLockstep, config.io_ns());
    node_options.valve_electronics = config.valve_electronics;
    // The worker's bus. A scenario's bus faults act on CAN frames, or on DDS samples.
    std::unique_ptr<io_bridge::CanController> can;
    std::unique_ptr<io_bridge::PlantLink> link;
    hil::BusFaultGate* gate = faults.EnableBusFaults(/*controller_on_can=*/!external->dds);
    if (external->dds) {
      io_bridge::DdsOptions dds = external->dds_options;
      dds.domain_id = DdsDomainOf(*external, environment.slot);
      dds.valve_electronics = config.valve_electronics;
      link = io_bridge::RegisteredDdsTransport().make_plant_link(dds, node_options.mode, node_options.watchdog_s);
      if (gate != nullptr) link->SetFaultGate(gate);
    } else {
      can = std::make_unique<io_bridge::SocketCanController>(
          io_bridge::SocketCanController::Options{external->can_interfaces.at(environment.slot), false, 0});
      can->Start();
      if (gate != nullptr) can = io_bridge::WithMessageGate(std::move(can), *gate);
      link = std::make_unique<io_bridge::CanPlantLink>(*can);
    }
    node_options.start_timeout_s = external->timeout_s;
    node_options.lockstep_timeout_s = external->timeout_s;
    hil::PlantBusNode node(*link, node_options);
    const std::string command =
        external->attach ? "" : ExternalControllerCommand(*external, spec, run, environment.slot, run_dir);
    std::optional<ControllerProcess> controller;
    if (!external->attach) controller.emplace(command, run_dir);
    bool started = true;
    try {
      result = hil::RunSession(set, config, *profile, node, sinks);
    } catch (const hil::BusPeerError& e) {
      started = false;
      controller_message = e.what();
    }
    const bool lost = !started || node.lost_controller();
    if (lost) {
      // Ended by itself (a crash, or an early exit: long gone after a timeout), or still there and
      // silent; an attached controller is not ours to watch, so it is only ever silent.
      const bool ended_by_itself = controller && controller->WaitForExit(0.2);
      if (controller) controller->Stop(0);
      controller_verdict = ended_by_itself ? "controller_crashed" : "controller_timeout";
      if (controller_message.empty()) controller_message = result.stop_reason;
      controller_message =
          ended_by_itself
              ? "the controller ended (" + controller->ExitDescription() + "): " + controller_message
              : (started ? "the controller stopped answering: " : "the controller never started the run: ") +
                    controller_message;
    } else if (controller) {
      controller->Stop(2.0);  // it ends by itself on Status(stopped); if not, it is stopped
    }
    line["external_controller"] = json::object();
    if (external->dds) {
      line["external_controller"]["dds_domain"] = DdsDomainOf(*external, environment.slot);
    } else {
      line["external_controller"]["interface"] = external->can_interfaces.at(environment.slot);
    }
    if (controller) {
      line["external_controller"]["command"] = command;
      line["external_controller"]["exit"] = controller->ExitDescription();
      line["external_controller"]["stderr_tail"] = controller->StderrTail(20);
    } else {
      line["external_controller"]["attached"] = true;
    }
  }
  const hil::AcceptanceFigures f = hil::ComputeAcceptanceFigures(metrics, result);
  const json figures = hil::AcceptanceFiguresToJson(f);
  const std::vector<std::string> failed = hil::FailedCriteria(spec.acceptance, f, result);
  if (controller_verdict) {
    line["verdict"] = *controller_verdict;
    line["message"] = controller_message;
  } else {
    line["verdict"] = failed.empty() ? "pass" : "fail";
  }
  if (!failed.empty()) line["failed"] = failed;
  line["figures"] = figures;
  line["wall_ms"] = result.wall_time_s * 1e3;
  if (writer) writer->Close(line.dump());
  return line;
}

namespace {

// Everything an external controller's runs need, checked before any run: an interface per worker
// that opens, a command that exists, placeholders that are known. Returns the worker count.
int CheckRunSetup(const CampaignOptions& options, const fault_injection::CampaignSpec& spec) {
  const ExternalController& controller = options.controller;
  if (!controller.enabled()) {
    if (!controller.can_interfaces.empty())
      throw emulator::ConfigError("--can is for runs against --controller-cmd or --controller-attach");
    return options.jobs == 0 ? 2 : options.jobs;
  }
  if (controller.attach && !controller.command.empty()) {
    throw emulator::ConfigError(
        "--controller-attach is for a controller that stays up; --controller-cmd starts one per "
        "run: give one of them");
  }
  if (controller.dds && !controller.can_interfaces.empty()) {
    throw emulator::ConfigError("give the runs one kind of bus: --can IFACE[,IFACE...] or --dds");
  }
  if (controller.can_interfaces.empty() && !controller.dds) {
    throw emulator::ConfigError(controller.attach
                                    ? "--controller-attach needs the controller's bus: --can IFACE or --dds"
                                    : "--controller-cmd needs a bus: --can IFACE[,IFACE...] (one per "
                                      "worker) or --dds (a domain per worker)");
  }
  if (controller.attach && (controller.can_interfaces.size() > 1 || options.jobs > 1)) {
    throw emulator::ConfigError(
        "--controller-attach runs one run after another on one bus: one --can interface (or one DDS domain) and "
        "--jobs 1");
  }
  if (options.bus_quantization) {
    throw emulator::ConfigError("--bus-quantization is for in-process runs; on a bus the codecs quantize");
  }
  // One bus per worker: a DDS domain each from --dds-domain up, or one of the --can interfaces each.
  const int interfaces = static_cast<int>(controller.can_interfaces.size());
  const int jobs = controller.dds ? (controller.attach ? 1 : (options.jobs == 0 ? 2 : options.jobs))
                                  : (options.jobs == 0 ? interfaces : options.jobs);
  if (controller.dds) {
    const std::uint32_t last = DdsDomainOf(controller, static_cast<std::size_t>(jobs - 1));
    if (last > 230) {
      throw emulator::ConfigError("--dds-domain " + std::to_string(controller.dds_options.domain_id) + " with " +
                                  std::to_string(jobs) + " workers needs domains up to " + std::to_string(last) +
                                  "; DDS domains end at 230");
    }
    if (!io_bridge::RegisteredDdsTransport().available()) {
      throw emulator::ConfigError("--dds: this build has no DDS transport");
    }
  } else if (jobs > interfaces) {
    throw emulator::ConfigError("--jobs " + std::to_string(jobs) +
                                " needs as many CAN interfaces, one per worker; --can gives " +
                                std::to_string(interfaces));
  }
  if (!controller.attach) {
    const std::string command =
        ExternalControllerCommand(controller, spec, fault_injection::MaterializeRun(spec, 0), 0, RunDir(options, 0));
    CheckCommandExists(command, "--controller-cmd");
  }
  for (const std::string& name : controller.can_interfaces) {
    try {
      io_bridge::SocketCanController probe({name, false, 0});
      probe.Start();
    } catch (const io_bridge::TransportError& e) {
      throw emulator::ConfigError(std::string("--can: ") + e.what());
    }
  }
  return jobs;
}

json ControllerInfo(const CampaignOptions& options) {
  if (!options.controller.enabled()) return {{"in_process", true}, {"bus_quantization", options.bus_quantization}};
  const char* transport = options.controller.dds ? "dds" : "can";
  if (options.controller.attach) {
    return {
        {"attached", true}, {"transport", transport}, {"mode", options.controller.realtime ? "realtime" : "lockstep"}};
  }
  return {{"command", options.controller.command},
          {"transport", transport},
          {"mode", options.controller.realtime ? "realtime" : "lockstep"}};
}

}  // namespace

bool RunCampaign(const CampaignOptions& options) {
  const fault_injection::CampaignSpec spec = LoadCampaign(options.spec_path);
  const fault_injection::Shard shard = fault_injection::ParseShard(options.shard);
  if (options.jobs < 0) throw emulator::ConfigError("--jobs " + std::to_string(options.jobs) + " must be at least 1");
  const int jobs = CheckRunSetup(options, spec);
  CheckCampaignSetup(spec, options.controller.enabled());
  const std::int64_t total = fault_injection::RunCount(spec);
  const fs::path dir(options.out_dir);
  // One campaign per directory: a second (a --resume started beside a running one) is refused.
  const hil::DirectoryLock lock(dir, "--out");

  if (options.replay >= 0) {
    if (options.replay >= total) {
      throw emulator::ConfigError("--replay " + std::to_string(options.replay) + ": the campaign has runs 0 to " +
                                  std::to_string(total - 1));
    }
    const fault_injection::CampaignRun run = fault_injection::MaterializeRun(spec, options.replay);
    RunEnvironment environment = EnvironmentFor(options, options.replay, 0);
    if (environment.controller != nullptr) environment.run_dir = dir.string();
    TraceOutput trace = options.replay_trace;
    trace.dir = dir.string();
    const json line = ExecuteCampaignRun(spec, run, trace, environment);
    hil::WriteJsonFile(dir / "result.json", line);
    hil::WriteTextFile(dir / "scenario.yaml", run.scenario_yaml);
    std::cout << line.dump(1) << "\n  trace " << (dir / hil::TraceFileName(trace.format)).string() << "\n";
    if (options.plotter != nullptr) {
      options.plotter->DrawTraces((dir / "plots").string(), {{"run " + std::to_string(options.replay),
                                                              (dir / hil::TraceFileName("csv")).string()}});
    }
    return !Failed(line);
  }

  const fs::path info_path = dir / "campaign.json";
  const fs::path results_path = dir / "results.jsonl";
  json info = CampaignInfo(spec, shard);
  info["controller"] = ControllerInfo(options);
  if (fs::exists(results_path) || fs::exists(info_path)) {
    if (!options.resume) {
      throw emulator::ConfigError(
          "--out '" + options.out_dir +
          "' already holds campaign results: add --resume to finish them, or choose another --out");
    }
    const json previous = hil::ReadJsonFile(info_path);
    if (previous.value("digest", "") != spec.digest || previous.value("shard", "") != shard.ToString() ||
        // Results from before campaign.json recorded the controller are in-process ones.
        previous.value("controller", json{{"in_process", true}, {"bus_quantization", false}}) != info["controller"]) {
      throw emulator::ConfigError("--resume: '" + options.out_dir + "' holds results of another spec or shard (" +
                                  previous.value("spec", "?") + ", shard " + previous.value("shard", "?") +
                                  ", controller " + previous.value("controller", json()).dump() + ")");
    }
  }
  hil::WriteJsonFile(info_path, info);
  std::set<std::int64_t> done;
  std::vector<json> kept;
  std::size_t killed = 0;
  for (json& l : ReadCampaignResults(results_path.string(), /*repair=*/true, total)) {
    if (l.value("verdict", "") == "killed") {
      ++killed;
      continue;
    }
    done.insert(l["run"].get<std::int64_t>());
    kept.push_back(std::move(l));
  }
  if (killed > 0) {  // their lines go, so each run keeps one line; they run again below
    std::string text;
    for (const json& l : kept) text += l.dump() + "\n";
    hil::WriteTextFile(results_path, text);
  }
  std::vector<std::int64_t> todo;
  std::int64_t in_shard = 0;
  for (std::int64_t i = 0; i < total; ++i) {
    if (!shard.Contains(i)) continue;
    ++in_shard;
    if (!done.contains(i)) todo.push_back(i);
  }
  if (options.resume && (!done.empty() || killed > 0)) {
    hil::LogInfo("campaign: resuming: " + std::to_string(done.size()) + " runs already done, " +
                 std::to_string(todo.size()) + " to go" +
                 (killed > 0 ? " (" + std::to_string(killed) + " killed from outside, run again)" : ""));
  }
  const auto started = Clock::now();
  std::size_t failed = 0;
  {
    ResultsFile results(results_path.string());
    RunWorkers(spec, options, todo, jobs, results, failed);
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  if (!todo.empty()) {
    hil::LogInfo("campaign: " + std::to_string(todo.size()) + " runs in " +
                 emulator::FormatNumber(std::round(wall_s * 1000) / 1000) + " s (" +
                 emulator::FormatNumber(std::round(static_cast<double>(todo.size()) / wall_s * 10) / 10) +
                 " runs/s on " + std::to_string(jobs) + " workers)");
  }
  ReplaySetup replay;
  replay.flags = ReplayFlags(options);
  replay.environment = EnvironmentFor(options, 0, 0);
  const std::vector<json> lines = ReadCampaignResults(results_path.string(), false, total);
  const bool passed = WriteReport(options.out_dir, &spec, info.value("axes", json::array()), lines, in_shard, wall_s,
                                  options.worst, options.plotter, replay);
  if (!options.junit_path.empty()) {
    WriteJUnit(options.junit_path, spec.name, lines, wall_s, &spec, options.out_dir, replay);
  }
  return passed;
}

bool RunCampaignMerge(const std::string& out_dir, const std::vector<std::string>& shard_dirs, Plotter* plotter,
                      const std::string& junit_path) {
  if (shard_dirs.empty()) throw emulator::ConfigError("merge needs the shards' result folders");
  std::map<std::int64_t, json> merged;
  json first_info;
  std::set<fs::path> seen;
  for (const std::string& shard_dir : shard_dirs) {
    std::error_code error;
    const fs::path canonical = fs::weakly_canonical(shard_dir, error);
    if (!error && !seen.insert(canonical).second) {
      throw emulator::ConfigError("merge: '" + shard_dir + "' is given twice: each shard is merged once");
    }
    const json info = hil::ReadJsonFile(fs::path(shard_dir) / "campaign.json");
    if (first_info.is_null()) {
      first_info = info;
    } else if (info.value("digest", "") != first_info.value("digest", "") ||
               info.value("controller", json()) != first_info.value("controller", json())) {
      throw emulator::ConfigError("merge: '" + shard_dir + "' holds results of another spec or controller (" +
                                  info.value("spec", "?") + ", " + info.value("controller", json()).dump() +
                                  ") than '" + shard_dirs.front() + "'");
    }
    for (json& line : ReadCampaignResults((fs::path(shard_dir) / "results.jsonl").string(), false,
                                          info.value("runs", std::int64_t{-1}))) {
      const std::int64_t run = line["run"].get<std::int64_t>();
      const auto [it, inserted] = merged.emplace(run, line);
      if (!inserted) {
        json a = it->second, b = line;
        for (const char* key : {"wall_ms", "tool"}) {  // shards built from another commit may agree
          a.erase(key);
          b.erase(key);
        }
        if (a != b)
          throw emulator::ConfigError("merge: run " + std::to_string(run) + " has different results in two shards");
      }
    }
  }
  const hil::DirectoryLock lock(out_dir, "merge --out");
  std::string text;
  std::vector<json> lines;
  for (auto& [run, line] : merged) {
    text += line.dump() + "\n";
    lines.push_back(line);
  }
  hil::WriteTextFile(fs::path(out_dir) / "results.jsonl", text);
  json info = first_info;
  info["shard"] = "merged";
  info["merged_from"] = shard_dirs;
  hil::WriteJsonFile(fs::path(out_dir) / "campaign.json", info);
  std::optional<fault_injection::CampaignSpec> spec;
  try {
    spec = LoadCampaign(info.value("spec", ""));
    if (spec->digest != info.value("digest", "")) spec.reset();
  } catch (const emulator::ConfigError&) {
  }
  if (!spec)
    hil::LogWarning("merge: the spec " + info.value("spec", std::string("?")) +
                    " is gone or changed: no worst-run traces");
  // How the shards ran: in-process runs are rerun so for the worst traces; runs against a controller
  // on a bus are not (a merge has no bus), and their replay commands name the interface as IFACE.
  ReplaySetup replay;
  const json controller = info.value("controller", json::object());
  if (controller.contains("command") || controller.contains("attached")) {
    CampaignOptions as_run;
    as_run.controller.command = controller.value("command", "");
    as_run.controller.attach = controller.value("attached", false);
    as_run.controller.dds = controller.value("transport", "") == "dds";
    if (!as_run.controller.dds) as_run.controller.can_interfaces = {"IFACE"};
    as_run.controller.realtime = controller.value("mode", "") == "realtime";
    replay.flags = ReplayFlags(as_run);
    replay.rerun_worst = false;
  } else {
    replay.environment.bus_quantization = controller.value("bus_quantization", false);
    replay.flags = replay.environment.bus_quantization ? " --bus-quantization" : "";
  }
  const bool passed = WriteReport(out_dir, spec ? &*spec : nullptr, info.value("axes", json::array()), lines,
                                  info.value("runs", std::int64_t{0}), 0, 3, plotter, replay);
  if (!junit_path.empty()) {
    WriteJUnit(junit_path, info.value("name", std::string("campaign")), lines, 0, spec ? &*spec : nullptr, out_dir,
               replay);
  }
  return passed;
}

}  // namespace hehpa::campaign
