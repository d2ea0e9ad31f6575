#include "hehpa/apps/campaign.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "cli_common.h"
#include "hehpa/apps/cli.h"
#include "hehpa/apps/plots.h"
#include "hehpa/apps/session.h"
#include "hehpa/apps/trace.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/fault_injection/scenario.h"

namespace hehpa {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The figures the acceptance criteria judge, gathered row by row.
class CriteriaSink final : public TraceSink {
 public:
  explicit CriteriaSink(double settle_after_s) : settle_after_s_(settle_after_s) {}
  void Append(const TraceRow& row) override {
    p_B_max = std::max(p_B_max, row.x[kBrakeChamberPressure]);
    p_S_min = std::min(p_S_min, row.x[kSupplyPressure]);
    p_S_max = std::max(p_S_max, row.x[kSupplyPressure]);
    if (row.t + 1e-12 < settle_after_s_) return;
    const double e = row.outputs.a_P - row.reference.a_T;
    a_error_max = std::max(a_error_max, std::abs(e));
    sum_sq_ += e * e;
    ++count_;
  }
  double a_error_rms() const { return count_ ? std::sqrt(sum_sq_ / static_cast<double>(count_)) : 0; }
  double a_error_max = 0, p_B_max = -1e300, p_S_min = 1e300, p_S_max = -1e300;

 private:
  double settle_after_s_;
  double sum_sq_ = 0;
  std::size_t count_ = 0;
};

// Four significant digits: a report is read, not parsed (results.jsonl keeps the full numbers).
std::string Short(double x) {
  if (std::isnan(x)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

std::string ReplayCommand(const faults::CampaignSpec& spec, std::int64_t run, const std::string& out_dir) {
  return "hehpa-emu campaign " + spec.path + " --replay " + std::to_string(run) + " --out " +
         (fs::path(out_dir) / ("replay-" + std::to_string(run))).string();
}

void WriteAll(int fd, const std::string& text, const std::string& what) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw SetupError(what + ": write: " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

// The results file: each line goes out in one write() on an O_APPEND descriptor, so lines never
// interleave; a kill can at worst leave a torn last line, which readers drop and --resume cuts off.
class ResultsFile {
 public:
  explicit ResultsFile(const std::string& path) : path_(path) {
    fd_ = open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw ConfigError("results file '" + path + "': " + std::strerror(errno));
  }
  ~ResultsFile() {
    if (fd_ >= 0) close(fd_);
  }
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  void Append(const json& line) {
    const std::string text = line.dump() + "\n";
    const ssize_t n = write(fd_, text.data(), text.size());
    if (n != static_cast<ssize_t>(text.size())) {
      throw SetupError("results file '" + path_ + "': " + (n < 0 ? std::strerror(errno) : "short write"));
    }
  }

 private:
  std::string path_;
  int fd_ = -1;
};

json BaseLine(const faults::CampaignRun& run) {
  json values = json::object();
  for (const auto& [path, value] : run.values) values[path] = value;
  return {{"run", run.index}, {"values", values}, {"seed", run.seed}, {"controller", run.controller},
          {"profile", run.profile}};
}

// ----- the workers -----

struct Worker {
  pid_t pid = -1;
  int fd = -1;
  std::int64_t run = 0;
  std::string output;
  Clock::time_point started;
  bool killed_for_time = false;
};

// In the child: run, write the line to the pipe, leave without running the parent's atexit work.
[[noreturn]] void ChildMain(const faults::CampaignSpec& spec, std::int64_t index, int fd) {
  std::string text;
  try {
    if (const char* crash = std::getenv("HEHPA_CAMPAIGN_CRASH_RUN"); crash && std::to_string(index) == crash) {
      std::abort();  // test hook: a run that dies the way a real bug would
    }
    const faults::CampaignRun run = faults::MaterializeRun(spec, index);
    text = ExecuteCampaignRun(spec, run).dump();
  } catch (const std::exception& e) {
    json line = {{"run", index}, {"verdict", "invalid"}, {"message", e.what()}};
    text = line.dump();
  }
  try {
    WriteAll(fd, text, "campaign worker");
  } catch (...) {
    _exit(3);
  }
  _exit(0);
}

std::string SignalName(int signal) {
  const char* name = strsignal(signal);
  return "signal " + std::to_string(signal) + (name ? std::string(" (") + name + ")" : "");
}

class Progress {
 public:
  Progress(std::size_t total, bool enabled) : total_(total), enabled_(enabled), started_(Clock::now()) {}
  void Update(std::size_t done, std::size_t failed, bool final = false) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (!final && now - last_ < std::chrono::milliseconds(200)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - started_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0;
    const double left = rate > 0 ? static_cast<double>(total_ - done) / rate : 0;
    std::fprintf(stderr, "\rcampaign: %zu/%zu done, %zu failed, %.1f runs/s, %.0f s left   %s", done, total_, failed,
                 rate, left, final ? "\n" : "");
    std::fflush(stderr);
  }

 private:
  std::size_t total_;
  bool enabled_;
  Clock::time_point started_, last_;
};

bool Failed(const json& line) { return line.value("verdict", "") != "pass"; }

// Runs `todo` on `jobs` forked workers, appending each result as it comes.
void RunWorkers(const faults::CampaignSpec& spec, const std::vector<std::int64_t>& todo, int jobs,
                double timeout_s, ResultsFile& results, std::size_t& failed) {
  std::vector<Worker> workers;
  std::size_t next = 0, done = 0;
  Progress progress(todo.size(), isatty(STDERR_FILENO) != 0);
  const auto finish = [&](Worker& w) {
    int status = 0;
    while (waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
    }
    json line;
    bool parsed = false;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      try {
        line = json::parse(w.output);
        parsed = line.is_object() && line.value("run", std::int64_t{-1}) == w.run;
      } catch (const json::exception&) {
      }
    }
    if (!parsed) {
      // The run's own description, from the spec (it is deterministic), with what ended it.
      try {
        line = BaseLine(faults::MaterializeRun(spec, w.run));
      } catch (const std::exception&) {
        line = {{"run", w.run}};
      }
      line["verdict"] = w.killed_for_time ? "timeout" : "crashed";
      line["message"] = w.killed_for_time ? "killed after " + FormatNumber(timeout_s) + " s"
                        : WIFSIGNALED(status) ? "the worker died of " + SignalName(WTERMSIG(status))
                                              : "the worker exited with status " + std::to_string(WEXITSTATUS(status)) +
                                                    " without a result";
    }
    if (Failed(line)) ++failed;
    results.Append(line);
    close(w.fd);
    ++done;
    progress.Update(done, failed);
  };
  while (next < todo.size() || !workers.empty()) {
    while (next < todo.size() && static_cast<int>(workers.size()) < jobs) {
      int fds[2];
      if (pipe2(fds, O_CLOEXEC) != 0) throw SetupError(std::string("campaign: pipe: ") + std::strerror(errno));
      std::fflush(nullptr);  // nothing buffered is written twice by the child
      const pid_t pid = fork();
      if (pid < 0) throw SetupError(std::string("campaign: fork: ") + std::strerror(errno));
      if (pid == 0) {
        close(fds[0]);
        ChildMain(spec, todo[next], fds[1]);
      }
      close(fds[1]);
      workers.push_back({pid, fds[0], todo[next], {}, Clock::now(), false});
      ++next;
    }
    std::vector<pollfd> polls;
    for (const Worker& w : workers) polls.push_back({w.fd, POLLIN, 0});
    const int ready = poll(polls.data(), polls.size(), 100);
    if (ready < 0 && errno != EINTR) throw SetupError(std::string("campaign: poll: ") + std::strerror(errno));
    for (std::size_t i = workers.size(); i-- > 0;) {
      Worker& w = workers[i];
      bool ended = false;
      if (polls[i].revents & (POLLIN | POLLHUP | POLLERR)) {
        char buffer[4096];
        const ssize_t n = read(w.fd, buffer, sizeof buffer);
        if (n > 0) {
          w.output.append(buffer, static_cast<std::size_t>(n));
        } else if (n == 0 || errno != EINTR) {
          ended = true;
        }
      }
      if (!ended && !w.killed_for_time && std::chrono::duration<double>(Clock::now() - w.started).count() > timeout_s) {
        kill(w.pid, SIGKILL);
        w.killed_for_time = true;
      }
      if (ended) {
        finish(w);
        workers.erase(workers.begin() + static_cast<std::ptrdiff_t>(i));
      }
    }
  }
  progress.Update(done, failed, true);
}

// ----- the report -----

double Figure(const json& line, const char* key) {
  const auto it = line.find("figures");
  if (it == line.end() || !it->contains(key) || !(*it)[key].is_number()) return std::nan("");
  return (*it)[key].get<double>();
}

// Worst first: runs that did not pass, then by the acceleration error.
std::vector<const json*> Ranked(const std::vector<json>& lines) {
  std::vector<const json*> ranked;
  for (const json& l : lines) ranked.push_back(&l);
  std::stable_sort(ranked.begin(), ranked.end(), [](const json* a, const json* b) {
    if (Failed(*a) != Failed(*b)) return Failed(*a);
    const double ea = Figure(*a, "a_error_max"), eb = Figure(*b, "a_error_max");
    return (std::isnan(eb) ? -1 : eb) < (std::isnan(ea) ? -1 : ea);
  });
  return ranked;
}

std::string ValuesText(const json& line) {
  std::string text;
  if (line.contains("values")) {
    for (const auto& [k, v] : line["values"].items()) text += (text.empty() ? "" : ", ") + k + "=" + v.get<std::string>();
  }
  return text.empty() ? "(base run)" : text;
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// The first two axes whose values are numbers: the plane the verdict plot is drawn over.
std::vector<std::string> NumericAxes(const faults::CampaignSpec* spec, const std::vector<json>& lines) {
  std::vector<std::string> axes;
  if (spec == nullptr || lines.empty()) return axes;
  for (const faults::CampaignAxis& a : spec->axes) {
    bool numeric = true;
    for (const json& l : lines) {
      if (!l.contains("values") || !l["values"].contains(a.path)) continue;
      const std::string v = l["values"][a.path].get<std::string>();
      char* end = nullptr;
      std::strtod(v.c_str(), &end);
      numeric = numeric && end != v.c_str();
    }
    if (numeric) axes.push_back(a.path);
    if (axes.size() == 2) break;
  }
  return axes;
}

int WriteReport(const std::string& out_dir, const faults::CampaignSpec* spec, const std::vector<json>& lines,
                std::int64_t expected_runs, double wall_s, int worst, bool plots) {
  std::map<std::string, std::size_t> verdicts;
  for (const json& l : lines) ++verdicts[l.value("verdict", "?")];
  const std::vector<const json*> ranked = Ranked(lines);
  std::size_t failures = 0;
  for (const json& l : lines) failures += Failed(l) ? 1 : 0;

  // Worst runs, replayed with their traces for the plots.
  std::vector<std::pair<std::string, std::string>> worst_traces;
  if (spec != nullptr) {
    for (int i = 0; i < worst && i < static_cast<int>(ranked.size()); ++i) {
      const std::int64_t run = ranked[static_cast<std::size_t>(i)]->value("run", std::int64_t{-1});
      if (run < 0 || ranked[static_cast<std::size_t>(i)]->value("verdict", "") == "crashed") continue;
      const fs::path dir = fs::path(out_dir) / "worst" / ("run-" + std::to_string(run));
      fs::create_directories(dir);
      try {
        ExecuteCampaignRun(*spec, faults::MaterializeRun(*spec, run), (dir / "trace.csv").string());
        worst_traces.emplace_back("run " + std::to_string(run), (dir / "trace.csv").string());
      } catch (const std::exception& e) {
        std::cerr << "hehpa-emu: report: replaying run " << run << ": " << e.what() << "\n";
      }
    }
  }
  std::string plot_note;
  if (plots && !lines.empty()) {
    try {
      RenderCampaignPlots(out_dir, (fs::path(out_dir) / "results.jsonl").string(), NumericAxes(spec, lines),
                          worst_traces);
    } catch (const PlotError& e) {
      plot_note = std::string("plots not drawn: ") + e.what();
      std::cerr << "hehpa-emu: report: " << plot_note << "\n";
    }
  }

  std::ostringstream text;
  text << "campaign " << (spec ? spec->name : "?") << ": " << lines.size() << " of " << expected_runs << " runs";
  if (wall_s > 0) text << " in " << FormatNumber(std::round(wall_s * 100) / 100) << " s";
  text << "\n";
  for (const auto& [verdict, count] : verdicts) text << "  " << verdict << ": " << count << "\n";
  text << "worst runs:\n";
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) {
    const json& l = *ranked[i];
    text << "  run " << l.value("run", std::int64_t{-1}) << "  " << l.value("verdict", "?") << "  a_error_max "
         << Short(Figure(l, "a_error_max")) << " m/s^2  " << ValuesText(l) << "\n";
  }
  if (failures > 0) {
    text << "failing runs, each replayed alone by its command:\n";
    for (const json* l : ranked) {
      if (!Failed(*l)) break;
      text << "  run " << l->value("run", std::int64_t{-1}) << " " << l->value("verdict", "?");
      if (l->contains("failed")) {
        for (const auto& f : (*l)["failed"]) text << "; " << f.get<std::string>();
      }
      if (l->contains("message")) text << "; " << (*l)["message"].get<std::string>();
      text << "\n    " << (spec ? ReplayCommand(*spec, l->value("run", std::int64_t{0}), out_dir) : "") << "\n";
    }
  }
  if (static_cast<std::int64_t>(lines.size()) < expected_runs) {
    text << "missing: " << expected_runs - static_cast<std::int64_t>(lines.size()) << " runs have no result\n";
  }
  cli::WriteTextFile(fs::path(out_dir) / "report.txt", text.str());
  // The terminal gets the head of the report; report.txt and report.html have every failing run.
  std::istringstream lines_of_text(text.str());
  std::string terminal, one;
  int shown = 0;
  while (std::getline(lines_of_text, one) && shown < 40) {
    terminal += one + "\n";
    ++shown;
  }
  if (shown == 40) terminal += "  ... (all of it in " + (fs::path(out_dir) / "report.txt").string() + ")\n";

  json report = {{"campaign", spec ? spec->name : ""}, {"runs", expected_runs}, {"results", lines.size()},
                 {"verdicts", verdicts}, {"wall_s", wall_s}};
  json worst_json = json::array();
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) worst_json.push_back(*ranked[i]);
  report["worst"] = worst_json;
  cli::WriteJsonFile(fs::path(out_dir) / "report.json", report);

  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset='utf-8'><title>HEHPA campaign " << HtmlEscape(spec ? spec->name : "")
       << "</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
          "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.fail{color:#b00}.pass{color:#070}"
          "code{background:#f4f4f4}</style></head><body>\n";
  html << "<h1>Campaign " << HtmlEscape(spec ? spec->name : "") << "</h1>\n<p>" << lines.size() << " of " << expected_runs
       << " runs" << (spec ? ", spec <code>" + HtmlEscape(spec->path) + "</code>" : "") << "</p>\n";
  html << "<h2>Verdicts</h2><table><tr><th>verdict</th><th>runs</th></tr>";
  for (const auto& [verdict, count] : verdicts) html << "<tr><td>" << verdict << "</td><td>" << count << "</td></tr>";
  html << "</table>\n";
  if (!plot_note.empty()) html << "<p>" << HtmlEscape(plot_note) << "</p>\n";
  if (fs::exists(fs::path(out_dir) / "verdicts.png")) html << "<h2>Verdict over the fault parameters</h2><img src='verdicts.png'>\n";
  if (fs::exists(fs::path(out_dir) / "worst-runs.png")) html << "<h2>Traces of the worst runs</h2><img src='worst-runs.png'>\n";
  html << "<h2>Runs, worst first</h2><table><tr><th>run</th><th>verdict</th><th>a_error_max [m/s^2]</th>"
          "<th>a_error_rms [m/s^2]</th><th>p_B_max [Pa]</th><th>values</th><th>why</th><th>replay</th></tr>\n";
  for (const json* l : ranked) {
    std::string why;
    if (l->contains("failed")) {
      for (const auto& f : (*l)["failed"]) why += (why.empty() ? "" : "; ") + f.get<std::string>();
    }
    if (l->contains("message")) why += (why.empty() ? "" : "; ") + (*l)["message"].get<std::string>();
    const std::int64_t run = l->value("run", std::int64_t{-1});
    html << "<tr><td>" << run << "</td><td class='" << (Failed(*l) ? "fail" : "pass") << "'>" << l->value("verdict", "?")
         << "</td><td>" << Short(Figure(*l, "a_error_max")) << "</td><td>" << Short(Figure(*l, "a_error_rms"))
         << "</td><td>" << Short(Figure(*l, "p_B_max")) << "</td><td>" << HtmlEscape(ValuesText(*l)) << "</td><td>"
         << HtmlEscape(why) << "</td><td><code>" << (spec ? HtmlEscape(ReplayCommand(*spec, run, out_dir)) : "")
         << "</code></td></tr>\n";
  }
  html << "</table></body></html>\n";
  cli::WriteTextFile(fs::path(out_dir) / "report.html", html.str());

  std::cout << terminal << "report: " << (fs::path(out_dir) / "report.html").string() << "\n";
  return failures > 0 || static_cast<std::int64_t>(lines.size()) < expected_runs ? kExitCampaignFailures : kExitSuccess;
}

json CampaignInfo(const faults::CampaignSpec& spec, const faults::Shard& shard) {
  return {{"spec", fs::absolute(spec.path).string()}, {"digest", spec.digest}, {"name", spec.name},
          {"runs", faults::RunCount(spec)}, {"shard", shard.ToString()}};
}

json ReadJsonFile(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("'" + path.string() + "': cannot be read: " + std::strerror(errno));
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw ConfigError("'" + path.string() + "': not valid JSON: " + e.what());
  }
}

}  // namespace

json ExecuteCampaignRun(const faults::CampaignSpec& spec, const faults::CampaignRun& run, const std::string& trace_path) {
  json line = BaseLine(run);
  ParameterSet set = ReferenceParameters();
  if (!spec.params_file.empty()) ApplyParameterFile(set, spec.params_file);
  for (const std::string& o : run.overrides) ApplyParameterOverride(set, o);
  if (spec.duration_s) set.scenario.t_end = *spec.duration_s;
  ValidateParameterSet(set);
  const faults::Scenario& scenario = run.scenario;
  if (scenario.HasBusFaults()) {
    throw ConfigError(spec.origin + ": bus faults need a transport; campaign runs are in-process (use run --scenario)");
  }
  SessionConfig config;
  config.step_ns = static_cast<std::int64_t>(spec.step_us) * 1000;
  config.duration_s = set.scenario.t_end;
  config.disturbance = run.disturbance;
  config.scenario = &scenario;
  std::string profile_name = run.profile;
  if (profile_name != "sine" && profile_name != "pulse" && !fs::path(profile_name).is_absolute() && !spec.base_dir.empty()) {
    profile_name = (fs::path(spec.base_dir) / profile_name).string();
  }
  const auto profile = MakeAccelerationProfile(profile_name, set.scenario);
  InProcessControllerDriver driver(run.controller == "smc" ? ControllerKind::kSmc : ControllerKind::kFtsmc, set,
                                   config.step_ns);
  CriteriaSink criteria(spec.acceptance.settle_after_s);
  std::vector<TraceSink*> sinks = {&criteria};
  std::unique_ptr<CsvTraceWriter> writer;
  if (!trace_path.empty()) {
    writer = std::make_unique<CsvTraceWriter>(trace_path);
    sinks.push_back(writer.get());
  }
  const SessionResult result = RunSession(set, config, *profile, driver, sinks);
  if (writer) writer->Close();

  std::size_t safe_state_entries = 0;
  for (const SessionEvent& e : result.events) safe_state_entries += e.what.find("safe state") != std::string::npos;
  json figures = {{"a_error_max", criteria.a_error_max}, {"a_error_rms", criteria.a_error_rms()},
                  {"p_B_max", criteria.p_B_max},         {"p_S_min", criteria.p_S_min},
                  {"p_S_max", criteria.p_S_max},         {"solver_failed", result.solver_failed},
                  {"safe_state_entries", safe_state_entries}, {"rows", result.rows}};
  json failed = json::array();
  const auto& a = spec.acceptance;
  const auto check = [&](bool ok, const std::string& what) {
    if (!ok) failed.push_back(what);
  };
  const auto n = [](double x) { return Short(x); };
  if (a.no_solver_failure && result.solver_failed) {
    failed.push_back("solver failure: " + result.failure.FlagName() + " at t = " + n(result.failure.t) + " s");
  }
  check(!a.no_safe_state || safe_state_entries == 0, "entered the safe state " + std::to_string(safe_state_entries) + " times");
  if (a.a_error_max) check(criteria.a_error_max <= *a.a_error_max, "a_error_max " + n(criteria.a_error_max) + " > " + n(*a.a_error_max) + " m/s^2");
  if (a.a_error_rms_max) check(criteria.a_error_rms() <= *a.a_error_rms_max, "a_error_rms " + n(criteria.a_error_rms()) + " > " + n(*a.a_error_rms_max) + " m/s^2");
  if (a.p_B_max) check(criteria.p_B_max <= *a.p_B_max, "p_B_max " + n(criteria.p_B_max) + " > " + n(*a.p_B_max) + " Pa");
  if (a.p_S_min) check(criteria.p_S_min >= *a.p_S_min, "p_S_min " + n(criteria.p_S_min) + " < " + n(*a.p_S_min) + " Pa");
  if (a.p_S_max) check(criteria.p_S_max <= *a.p_S_max, "p_S_max " + n(criteria.p_S_max) + " > " + n(*a.p_S_max) + " Pa");
  line["verdict"] = failed.empty() ? "pass" : "fail";
  if (!failed.empty()) line["failed"] = failed;
  line["figures"] = figures;
  line["wall_ms"] = result.wall_time_s * 1e3;
  return line;
}

std::vector<json> ReadCampaignResults(const std::string& path, bool repair) {
  std::vector<json> lines;
  const int fd = open(path.c_str(), repair ? O_RDWR | O_CLOEXEC : O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return lines;
    throw ConfigError("results file '" + path + "': " + std::strerror(errno));
  }
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      close(fd);
      throw ConfigError("results file '" + path + "': " + std::strerror(errno));
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  const std::size_t whole = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (repair && whole < text.size() && ftruncate(fd, static_cast<off_t>(whole)) != 0) {
    close(fd);
    throw SetupError("results file '" + path + "': cutting the torn last line: " + std::strerror(errno));
  }
  close(fd);
  std::size_t start = 0, number = 0;
  while (start < whole) {
    const std::size_t end = text.find('\n', start);
    ++number;
    try {
      json line = json::parse(text.substr(start, end - start));
      if (!line.is_object() || !line.contains("run") || !line["run"].is_number_integer()) throw json::other_error::create(0, "no run", nullptr);
      lines.push_back(std::move(line));
    } catch (const json::exception&) {
      throw ConfigError("results file '" + path + "': line " + std::to_string(number) + " is not a run's result");
    }
    start = end + 1;
  }
  return lines;
}

int RunCampaign(const CampaignOptions& options) {
  const faults::CampaignSpec spec = faults::LoadCampaignSpec(options.spec_path);
  const faults::Shard shard = faults::ParseShard(options.shard);
  if (options.jobs < 1) throw ConfigError("--jobs " + std::to_string(options.jobs) + " must be at least 1");
  const std::int64_t total = faults::RunCount(spec);
  const fs::path dir(options.out_dir);
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw ConfigError("--out '" + options.out_dir + "': " + error.message());

  if (options.replay >= 0) {
    if (options.replay >= total) {
      throw ConfigError("--replay " + std::to_string(options.replay) + ": the campaign has runs 0 to " + std::to_string(total - 1));
    }
    const faults::CampaignRun run = faults::MaterializeRun(spec, options.replay);
    const json line = ExecuteCampaignRun(spec, run, (dir / "trace.csv").string());
    cli::WriteJsonFile(dir / "result.json", line);
    cli::WriteTextFile(dir / "scenario.yaml", run.scenario_yaml);
    std::cout << line.dump(1) << "\n  trace " << (dir / "trace.csv").string() << "\n";
    if (options.plots) RenderPlots((dir / "plots").string(), {{"run " + std::to_string(options.replay), (dir / "trace.csv").string()}});
    return Failed(line) ? kExitCampaignFailures : kExitSuccess;
  }

  const fs::path info_path = dir / "campaign.json";
  const fs::path results_path = dir / "results.jsonl";
  const json info = CampaignInfo(spec, shard);
  if (fs::exists(results_path) || fs::exists(info_path)) {
    if (!options.resume) {
      throw ConfigError("--out '" + options.out_dir + "' already holds campaign results: add --resume to finish them, or choose another --out");
    }
    const json previous = ReadJsonFile(info_path);
    if (previous.value("digest", "") != spec.digest || previous.value("shard", "") != shard.ToString()) {
      throw ConfigError("--resume: '" + options.out_dir + "' holds results of another spec or shard (" +
                        previous.value("spec", "?") + ", shard " + previous.value("shard", "?") + ")");
    }
  }
  cli::WriteJsonFile(info_path, info);
  std::set<std::int64_t> done;
  for (const json& l : ReadCampaignResults(results_path.string(), /*repair=*/true)) done.insert(l["run"].get<std::int64_t>());
  std::vector<std::int64_t> todo;
  std::int64_t in_shard = 0;
  for (std::int64_t i = 0; i < total; ++i) {
    if (!shard.Contains(i)) continue;
    ++in_shard;
    if (!done.count(i)) todo.push_back(i);
  }
  if (options.resume && !done.empty()) {
    std::cerr << "campaign: resuming: " << done.size() << " runs already done, " << todo.size() << " to go\n";
  }
  const auto started = Clock::now();
  std::size_t failed = 0;
  {
    ResultsFile results(results_path.string());
    RunWorkers(spec, todo, options.jobs, options.run_timeout_s, results, failed);
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - started).count();
  if (!todo.empty()) {
    std::cerr << "campaign: " << todo.size() << " runs in " << FormatNumber(std::round(wall_s * 1000) / 1000) << " s ("
              << FormatNumber(std::round(static_cast<double>(todo.size()) / wall_s * 10) / 10) << " runs/s on "
              << options.jobs << " workers)\n";
  }
  return WriteReport(options.out_dir, &spec, ReadCampaignResults(results_path.string(), false), in_shard, wall_s,
                     options.worst, options.plots);
}

int RunCampaignMerge(const std::string& out_dir, const std::vector<std::string>& shard_dirs, bool plots) {
  if (shard_dirs.empty()) throw ConfigError("merge needs the shards' result folders");
  std::map<std::int64_t, json> merged;
  json first_info;
  for (const std::string& shard_dir : shard_dirs) {
    const json info = ReadJsonFile(fs::path(shard_dir) / "campaign.json");
    if (first_info.is_null()) {
      first_info = info;
    } else if (info.value("digest", "") != first_info.value("digest", "")) {
      throw ConfigError("merge: '" + shard_dir + "' holds results of another spec (" + info.value("spec", "?") + ") than '" +
                        shard_dirs.front() + "'");
    }
    for (json& line : ReadCampaignResults((fs::path(shard_dir) / "results.jsonl").string(), false)) {
      const std::int64_t run = line["run"].get<std::int64_t>();
      const auto [it, inserted] = merged.emplace(run, line);
      if (!inserted) {
        json a = it->second, b = line;
        a.erase("wall_ms");
        b.erase("wall_ms");
        if (a != b) throw ConfigError("merge: run " + std::to_string(run) + " has different results in two shards");
      }
    }
  }
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error) throw ConfigError("--out '" + out_dir + "': " + error.message());
  std::string text;
  std::vector<json> lines;
  for (auto& [run, line] : merged) {
    text += line.dump() + "\n";
    lines.push_back(line);
  }
  cli::WriteTextFile(fs::path(out_dir) / "results.jsonl", text);
  json info = first_info;
  info["shard"] = "merged";
  info["merged_from"] = shard_dirs;
  cli::WriteJsonFile(fs::path(out_dir) / "campaign.json", info);
  std::optional<faults::CampaignSpec> spec;
  try {
    spec = faults::LoadCampaignSpec(info.value("spec", ""));
    if (spec->digest != info.value("digest", "")) spec.reset();
  } catch (const ConfigError&) {
  }
  if (!spec) std::cerr << "hehpa-emu: merge: the spec " << info.value("spec", "?") << " is gone or changed: no worst-run traces\n";
  return WriteReport(out_dir, spec ? &*spec : nullptr, lines, info.value("runs", std::int64_t{0}), 0, 3, plots);
}

}  // namespace hehpa
