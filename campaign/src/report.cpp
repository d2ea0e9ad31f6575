// SPDX-License-Identifier: Apache-2.0
#include "report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>

#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/junit.h"
#include "hehpa/hil/output_files.h"

namespace hehpa::campaign {

using json = nlohmann::ordered_json;  // as results_file.cpp and runner.cpp (one unity translation unit)

namespace {

using emulator::FormatNumber;
namespace fs = std::filesystem;

std::string Short(double x) {
  if (std::isnan(x)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

double Figure(const json& line, const char* key) {
  const auto it = line.find("figures");
  if (it == line.end() || !it->contains(key) || !(*it)[key].is_number()) return std::nan("");
  return (*it)[key].get<double>();
}

// Worst first: runs that did not pass, then by the acceleration error.
std::vector<const json*> Ranked(const std::vector<json>& lines) {
  std::vector<const json*> ranked;
  ranked.reserve(lines.size());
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
    for (const auto& [k, v] : line["values"].items())
      text += (text.empty() ? "" : ", ") + k + "=" + v.get<std::string>();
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
std::vector<std::string> NumericAxes(const fault_injection::CampaignSpec* spec, const std::vector<json>& lines) {
  std::vector<std::string> axes;
  if (spec == nullptr || lines.empty()) return axes;
  for (const fault_injection::CampaignAxis& a : spec->axes) {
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

}  // namespace

bool Failed(const json& line) { return line.value("verdict", "") != "pass"; }

// Runs `todo` on `jobs` forked workers, appending each result as it comes.

namespace {

// One word for /bin/sh, whatever it holds.
std::string ShellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

}  // namespace

std::string ReplayFlags(const CampaignOptions& options) {
  if (!options.controller.enabled()) return options.bus_quantization ? " --bus-quantization" : "";
  std::string flags =
      (options.controller.attach ? std::string(" --controller-attach")
                                 : " --controller-cmd " + ShellQuoted(options.controller.command)) +
      (options.controller.dds ? " --dds --dds-domain " + std::to_string(options.controller.dds_options.domain_id)
                              : " --can " + options.controller.can_interfaces.front());
  if (options.controller.realtime) flags += " --mode realtime";
  flags += " --controller-timeout " + FormatNumber(options.controller.timeout_s);
  return flags;
}

std::string ReplayCommand(const fault_injection::CampaignSpec& spec, std::int64_t run, const std::string& out_dir,
                          const ReplaySetup& replay) {
  return "hehpa-emu campaign " + spec.path + " --replay " + std::to_string(run) + " --out " +
         (fs::path(out_dir) / ("replay-" + std::to_string(run))).string() + replay.flags;
}

void WriteJUnit(const std::string& path, const std::string& suite_name, const std::vector<json>& lines, double wall_s,
                const fault_injection::CampaignSpec* spec, const std::string& out_dir, const ReplaySetup& replay) {
  std::vector<hil::JUnitCase> cases;
  cases.reserve(lines.size());
  for (const json& l : lines) {
    const std::int64_t run = l.value("run", std::int64_t{-1});
    const std::string verdict = l.value("verdict", "?");
    hil::JUnitCase c;
    c.name = "run " + std::to_string(run) + ": " + ValuesText(l);
    c.time_s = l.value("wall_ms", 0.0) / 1000;
    if (verdict != "pass") {
      // The firmware's failures (criteria, crash, timeout) are failures; the emulator's are errors.
      const bool error = verdict == "crashed" || verdict == "killed" || verdict == "timeout" || verdict == "invalid";
      c.outcome = error ? hil::JUnitCase::Outcome::kError : hil::JUnitCase::Outcome::kFailure;
      c.type = verdict;
      c.message = hil::FailureMessage(
          verdict, l.contains("failed") ? l["failed"].get<std::vector<std::string>>() : std::vector<std::string>{});
      if (l.contains("message")) c.message += ": " + l.value("message", "");
      const std::string replay_command = spec != nullptr ? ReplayCommand(*spec, run, out_dir, replay) : "";
      c.details = c.message + (replay_command.empty() ? "" : "\nreplay: " + replay_command);
      if (l.contains("external_controller")) c.system_out = l["external_controller"].value("stderr_tail", "");
    }
    cases.push_back(std::move(c));
  }
  hil::WriteJUnitFile(path, suite_name, cases, wall_s > 0 ? wall_s : -1);
}

bool WriteReport(const std::string& out_dir, const fault_injection::CampaignSpec* spec, const std::vector<json>& lines,
                 std::int64_t expected_runs, double wall_s, int worst, Plotter* plotter, const ReplaySetup& replay) {
  std::map<std::string, std::size_t> verdicts;
  for (const json& l : lines) ++verdicts[l.value("verdict", "?")];
  const std::vector<const json*> ranked = Ranked(lines);
  std::size_t failures = 0;
  for (const json& l : lines) failures += Failed(l) ? 1 : 0;

  // Worst runs, replayed with their traces for the plots.
  std::vector<std::pair<std::string, std::string>> worst_traces;
  if (spec != nullptr && replay.rerun_worst) {
    for (int i = 0; i < worst && i < static_cast<int>(ranked.size()); ++i) {
      const std::int64_t run = ranked[static_cast<std::size_t>(i)]->value("run", std::int64_t{-1});
      const std::string verdict = ranked[static_cast<std::size_t>(i)]->value("verdict", "");
      // Runs that did not end by themselves (a crash, a hang, a kill from outside) are not run again
      // here, in the campaign's own process and without a timeout: their replay command is printed.
      if (run < 0 || verdict == "crashed" || verdict == "timeout" || verdict == "killed" ||
          verdict.rfind("controller_", 0) == 0) {
        continue;
      }
      const fs::path dir = fs::path(out_dir) / "worst" / ("run-" + std::to_string(run));
      fs::create_directories(dir);
      try {
        RunEnvironment environment = replay.environment;
        if (environment.controller != nullptr) environment.run_dir = dir.string();
        ExecuteCampaignRun(*spec, fault_injection::MaterializeRun(*spec, run), (dir / "trace.csv").string(),
                           environment);
        worst_traces.emplace_back("run " + std::to_string(run), (dir / "trace.csv").string());
      } catch (const std::exception& e) {
        std::cerr << "hehpa-emu: report: replaying run " << run << ": " << e.what() << "\n";
      }
    }
  }
  std::string plot_note;
  if (plotter != nullptr && !lines.empty()) {
    try {
      plotter->DrawCampaign(out_dir, (fs::path(out_dir) / "results.jsonl").string(), NumericAxes(spec, lines),
                            worst_traces);
    } catch (const std::exception& e) {
      plot_note = std::string("plots not drawn: ") + e.what();
      std::cerr << "hehpa-emu: report: " << plot_note << "\n";
    }
  }

  std::ostringstream text;
  text << "campaign " << (spec ? spec->name : "?") << ": " << lines.size() << " of " << expected_runs << " runs";
  if (wall_s > 0) text << " in " << emulator::FormatNumber(std::round(wall_s * 100) / 100) << " s";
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
      text << "\n    " << (spec ? ReplayCommand(*spec, l->value("run", std::int64_t{0}), out_dir, replay) : "") << "\n";
    }
  }
  if (static_cast<std::int64_t>(lines.size()) < expected_runs) {
    text << "missing: " << expected_runs - static_cast<std::int64_t>(lines.size()) << " runs have no result\n";
  }
  hil::WriteTextFile(fs::path(out_dir) / "report.txt", text.str());
  // The terminal gets the head of the report; report.txt and report.html have every failing run.
  std::istringstream lines_of_text(text.str());
  std::string terminal, one;
  int shown = 0;
  while (std::getline(lines_of_text, one) && shown < 40) {
    terminal += one + "\n";
    ++shown;
  }
  if (shown == 40) terminal += "  ... (all of it in " + (fs::path(out_dir) / "report.txt").string() + ")\n";

  json report = {{"tool", hil::ToolJson()}, {"campaign", spec ? spec->name : ""},
                 {"runs", expected_runs},   {"results", lines.size()},
                 {"verdicts", verdicts},    {"wall_s", wall_s}};
  json worst_json = json::array();
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) worst_json.push_back(*ranked[i]);
  report["worst"] = worst_json;
  hil::WriteJsonFile(fs::path(out_dir) / "report.json", report);

  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset='utf-8'><title>HEHPA campaign "
       << HtmlEscape(spec ? spec->name : "")
       << "</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
          "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.fail{color:#b00}.pass{color:#070}"
          "code{background:#f4f4f4}</style></head><body>\n";
  html << "<h1>Campaign " << HtmlEscape(spec ? spec->name : "") << "</h1>\n<p>" << lines.size() << " of "
       << expected_runs << " runs" << (spec ? ", spec <code>" + HtmlEscape(spec->path) + "</code>" : "") << "</p>\n";
  html << "<h2>Verdicts</h2><table><tr><th>verdict</th><th>runs</th></tr>";
  for (const auto& [verdict, count] : verdicts) html << "<tr><td>" << verdict << "</td><td>" << count << "</td></tr>";
  html << "</table>\n";
  if (!plot_note.empty()) html << "<p>" << HtmlEscape(plot_note) << "</p>\n";
  if (fs::exists(fs::path(out_dir) / "verdicts.png"))
    html << "<h2>Verdict over the fault parameters</h2><img src='verdicts.png'>\n";
  if (fs::exists(fs::path(out_dir) / "worst-runs.png"))
    html << "<h2>Traces of the worst runs</h2><img src='worst-runs.png'>\n";
  html << "<h2>Runs, worst first</h2><table><tr><th>run</th><th>verdict</th><th>a_error_max [m/s^2]</th>"
          "<th>a_error_rms [m/s^2]</th><th>p_B_max [Pa]</th><th>values</th><th>why</th><th>replay</th></tr>\n";
  for (const json* l : ranked) {
    std::string why;
    if (l->contains("failed")) {
      for (const auto& f : (*l)["failed"]) why += (why.empty() ? "" : "; ") + f.get<std::string>();
    }
    if (l->contains("message")) why += (why.empty() ? "" : "; ") + (*l)["message"].get<std::string>();
    const std::int64_t run = l->value("run", std::int64_t{-1});
    html << "<tr><td>" << run << "</td><td class='" << (Failed(*l) ? "fail" : "pass") << "'>"
         << l->value("verdict", "?") << "</td><td>" << Short(Figure(*l, "a_error_max")) << "</td><td>"
         << Short(Figure(*l, "a_error_rms")) << "</td><td>" << Short(Figure(*l, "p_B_max")) << "</td><td>"
         << HtmlEscape(ValuesText(*l)) << "</td><td>" << HtmlEscape(why) << "</td><td><code>"
         << (spec ? HtmlEscape(ReplayCommand(*spec, run, out_dir, replay)) : "") << "</code></td></tr>\n";
  }
  html << "</table></body></html>\n";
  hil::WriteTextFile(fs::path(out_dir) / "report.html", html.str());

  std::cout << terminal << "report: " << (fs::path(out_dir) / "report.html").string() << "\n";
  return failures == 0 && static_cast<std::int64_t>(lines.size()) >= expected_runs;
}

}  // namespace hehpa::campaign
