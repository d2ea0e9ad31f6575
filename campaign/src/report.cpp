// SPDX-License-Identifier: Apache-2.0
#include "report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <sstream>

#include "hehpa/emulator/input_file.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/log.h"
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
  if (it->value("rows", 1) == 0) return std::nan("");  // a run that never stepped has no figures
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

// A line's axis values as the user wrote them ("faults[0].amplitude=500 N, controller=smc").
std::string ValuesText(const json& line) {
  std::string text;
  const char* key = line.contains("values_text") ? "values_text" : "values";  // results of before 0.2
  if (line.contains(key)) {
    for (const auto& [k, v] : line[key].items())
      text += (text.empty() ? "" : ", ") + k + "=" + (v.is_string() ? v.get<std::string>() : v.dump());
  }
  return text.empty() ? "(base run)" : text;
}

std::string AxisText(const json& line, const std::string& path) {
  for (const char* key : {"values_text", "values"}) {
    if (line.contains(key) && line[key].contains(path)) {
      const json& v = line[key][path];
      return v.is_string() ? v.get<std::string>() : v.dump();
    }
  }
  return "-";
}

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

// Markdown table cells: a '|' would end the cell, a newline the row.
std::string MdCell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

std::string Base64(const std::string& bytes) {
  static constexpr char kDigits[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto n = (static_cast<unsigned>(static_cast<unsigned char>(bytes[i])) << 16) |
                   (static_cast<unsigned>(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                   static_cast<unsigned char>(bytes[i + 2]);
    for (int shift = 18; shift >= 0; shift -= 6) out += kDigits[(n >> shift) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const auto n = (static_cast<unsigned>(static_cast<unsigned char>(bytes[i])) << 16) |
                   (two ? static_cast<unsigned>(static_cast<unsigned char>(bytes[i + 1])) << 8 : 0u);
    out += kDigits[(n >> 18) & 63];
    out += kDigits[(n >> 12) & 63];
    out += two ? kDigits[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A PNG of the report as a data URI, so that report.html is one file (a CI artifact); "" if absent.
std::string PngDataUri(const fs::path& path) {
  if (!fs::exists(path)) return "";
  std::ifstream in = emulator::OpenInputFile(path.string(), "plot", emulator::kMaxTableFileBytes);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return "data:image/png;base64," + Base64(bytes);
}

// The figures as the report shows them: accelerations in m/s^2, pressures in bar (as the criteria
// are written and as the bench's gauges read).
struct Column {
  const char* key;
  const char* label;
  double scale;
};
constexpr Column kColumns[] = {{"a_error_max", "a_error_max [m/s^2]", 1},
                               {"a_error_rms", "a_error_rms [m/s^2]", 1},
                               {"p_B_max", "p_B_max [bar]", 1e-5},
                               {"p_S_min", "p_S_min [bar]", 1e-5},
                               {"p_S_max", "p_S_max [bar]", 1e-5}};

std::string FigureText(const json& line, const Column& c) { return Short(Figure(line, c.key) * c.scale); }

// The criteria every run was judged by, in the report's units.
std::vector<std::string> CriteriaText(const fault_injection::CampaignSpec* spec) {
  std::vector<std::string> out;
  if (spec == nullptr) return out;
  const fault_injection::AcceptanceCriteria& c = spec->acceptance;
  const auto add = [&](const char* what, const std::optional<double>& limit, double scale, const char* unit) {
    if (limit) out.push_back(std::string(what) + " " + Short(*limit * scale) + " " + unit);
  };
  add("a_error_max <=", c.a_error_max, 1, "m/s^2");
  add("a_error_rms <=", c.a_error_rms_max, 1, "m/s^2");
  add("p_B_max <=", c.p_B_max, 1e-5, "bar");
  add("p_S >=", c.p_S_min, 1e-5, "bar");
  add("p_S <=", c.p_S_max, 1e-5, "bar");
  if (c.no_solver_failure) out.emplace_back("no solver failure");
  out.push_back("the error criteria from t = " + Short(c.settle_after_s * 1e3) + " ms");
  return out;
}

// Per value of each category axis (a controller, a profile): runs, passes and failures. The answer
// of most campaigns is there ("all 9 failures are SMC").
struct CategoryCount {
  std::string axis, value;
  std::size_t runs = 0, passed = 0;
};
std::vector<CategoryCount> CountByCategory(const json& axes, const std::vector<json>& lines) {
  std::vector<CategoryCount> counts;
  for (const json& axis : axes) {
    if (axis.value("kind", "") != "category") continue;
    const std::string path = axis.value("path", "");
    std::vector<std::string> order = axis.value("values_text", std::vector<std::string>{});
    std::map<std::string, CategoryCount> by_value;
    for (const json& l : lines) {
      const std::string value = AxisText(l, path);
      CategoryCount& c = by_value[value];
      c.axis = path;
      c.value = value;
      ++c.runs;
      c.passed += Failed(l) ? 0 : 1;
      if (std::find(order.begin(), order.end(), value) == order.end()) order.push_back(value);
    }
    for (const std::string& value : order) {
      if (by_value.contains(value)) counts.push_back(by_value[value]);
    }
  }
  return counts;
}

std::vector<std::string> AxisPaths(const json& axes) {
  std::vector<std::string> paths;
  for (const json& axis : axes) paths.push_back(axis.value("path", ""));
  return paths;
}

std::string FailureText(const json& l) {
  std::string why;
  if (l.contains("failed")) {
    for (const auto& f : l["failed"]) why += (why.empty() ? "" : "; ") + f.get<std::string>();
  }
  if (l.contains("message")) why += (why.empty() ? "" : "; ") + l["message"].get<std::string>();
  return why;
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

bool WriteReport(const std::string& out_dir, const fault_injection::CampaignSpec* spec, const json& axes,
                 const std::vector<json>& lines, std::int64_t expected_runs, double wall_s, int worst, Plotter* plotter,
                 const ReplaySetup& replay) {
  std::map<std::string, std::size_t> verdicts;
  for (const json& l : lines) ++verdicts[l.value("verdict", "?")];
  const std::vector<const json*> ranked = Ranked(lines);
  std::size_t failures = 0;
  for (const json& l : lines) failures += Failed(l) ? 1 : 0;
  const std::vector<CategoryCount> by_category = CountByCategory(axes, lines);
  const std::vector<std::string> criteria = CriteriaText(spec);
  const std::vector<std::string> paths = AxisPaths(axes);
  const std::string name = spec ? spec->name : "?";
  const auto replay_of = [&](const json& l) {
    return spec ? ReplayCommand(*spec, l.value("run", std::int64_t{0}), out_dir, replay) : std::string();
  };
  const auto run_label = [](const json& l) {
    return "run " + std::to_string(l.value("run", std::int64_t{-1})) + ": " + ValuesText(l);
  };

  // Worst runs, replayed with their traces for the plots.
  std::vector<std::pair<std::string, std::string>> worst_traces;
  if (spec != nullptr && replay.rerun_worst) {
    for (int i = 0; i < worst && i < static_cast<int>(ranked.size()); ++i) {
      const json& l = *ranked[static_cast<std::size_t>(i)];
      const std::int64_t run = l.value("run", std::int64_t{-1});
      const std::string verdict = l.value("verdict", "");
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
        ExecuteCampaignRun(*spec, fault_injection::MaterializeRun(*spec, run), TraceOutput{dir.string()}, environment);
        worst_traces.emplace_back(run_label(l) + " (" + verdict + ")", (dir / "trace.csv").string());
      } catch (const std::exception& e) {
        hil::LogWarning("report: replaying run " + std::to_string(run) + ": " + e.what());
      }
    }
  }
  std::string plot_note;
  if (plotter != nullptr && !lines.empty()) {
    try {
      plotter->DrawCampaign(out_dir, (fs::path(out_dir) / "results.jsonl").string(),
                            (fs::path(out_dir) / "campaign.json").string(), worst_traces);
    } catch (const std::exception& e) {
      plot_note = std::string("plots not drawn: ") + e.what();
      hil::LogWarning("report: " + plot_note);
    }
  }
  const std::string missing =
      static_cast<std::int64_t>(lines.size()) < expected_runs
          ? std::to_string(expected_runs - static_cast<std::int64_t>(lines.size())) + " runs have no result"
          : "";
  std::string wall;
  if (wall_s > 0) wall = " in " + emulator::FormatNumber(std::round(wall_s * 100) / 100) + " s";

  // report.txt
  std::ostringstream text;
  text << "campaign " << name << ": " << lines.size() << " of " << expected_runs << " runs" << wall << "\n";
  if (!criteria.empty()) {
    text << "criteria:";
    for (std::size_t i = 0; i < criteria.size(); ++i) text << (i ? "; " : " ") << criteria[i];
    text << "\n";
  }
  for (const auto& [verdict, count] : verdicts) text << "  " << verdict << ": " << count << "\n";
  for (const CategoryCount& c : by_category) {
    text << "  " << c.axis << "=" << c.value << ": " << c.passed << " of " << c.runs << " passed\n";
  }
  text << "worst runs:\n";
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) {
    const json& l = *ranked[i];
    text << "  run " << l.value("run", std::int64_t{-1}) << "  " << l.value("verdict", "?") << "  a_error_max "
         << FigureText(l, kColumns[0]) << " m/s^2  p_B_max " << FigureText(l, kColumns[2]) << " bar  " << ValuesText(l)
         << "\n";
  }
  if (failures > 0) {
    text << "failing runs, each replayed alone by its command:\n";
    for (const json* l : ranked) {
      if (!Failed(*l)) break;
      text << "  run " << l->value("run", std::int64_t{-1}) << " " << l->value("verdict", "?");
      const std::string why = FailureText(*l);
      if (!why.empty()) text << "; " << why;
      text << "\n    " << replay_of(*l) << "\n";
    }
  }
  if (!missing.empty()) text << "missing: " << missing << "\n";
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

  // report.json
  json by_category_json = json::array();
  for (const CategoryCount& c : by_category) {
    by_category_json.push_back({{"axis", c.axis}, {"value", c.value}, {"runs", c.runs}, {"passed", c.passed}});
  }
  json report = {{"tool", hil::ToolJson()}, {"campaign", spec ? spec->name : ""},
                 {"runs", expected_runs},   {"results", lines.size()},
                 {"verdicts", verdicts},    {"by_category", by_category_json},
                 {"criteria", criteria},    {"wall_s", wall_s}};
  json worst_json = json::array();
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) worst_json.push_back(*ranked[i]);
  report["worst"] = worst_json;
  hil::WriteJsonFile(fs::path(out_dir) / "report.json", report);

  // report.md: the same for a CI job's summary (GitHub's $GITHUB_STEP_SUMMARY, a GitLab note).
  std::ostringstream md;
  md << "# Campaign " << MdCell(name) << "\n\n"
     << lines.size() << " of " << expected_runs << " runs" << wall << ": **"
     << (failures == 0 && missing.empty() ? "all passed" : std::to_string(failures) + " did not pass") << "**.";
  if (!missing.empty()) md << " " << missing << ".";
  md << "\n\n";
  if (!criteria.empty()) {
    md << "Criteria:";
    for (std::size_t i = 0; i < criteria.size(); ++i) md << (i ? "; " : " ") << MdCell(criteria[i]);
    md << ".\n\n";
  }
  md << "| verdict | runs |\n|---|---|\n";
  for (const auto& [verdict, count] : verdicts) md << "| " << verdict << " | " << count << " |\n";
  if (!by_category.empty()) {
    md << "\n| axis | value | runs | passed | did not pass |\n|---|---|---|---|---|\n";
    for (const CategoryCount& c : by_category) {
      md << "| " << MdCell(c.axis) << " | " << MdCell(c.value) << " | " << c.runs << " | " << c.passed << " | "
         << c.runs - c.passed << " |\n";
    }
  }
  md << "\n## Worst runs\n\n| run | verdict |";
  for (const Column& c : kColumns) md << " " << c.label << " |";
  for (const std::string& p : paths) md << " " << MdCell(p) << " |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < std::size(kColumns) + paths.size(); ++i) md << "---|";
  md << "\n";
  for (std::size_t i = 0; i < ranked.size() && i < 10; ++i) {
    const json& l = *ranked[i];
    md << "| " << l.value("run", std::int64_t{-1}) << " | " << l.value("verdict", "?") << " |";
    for (const Column& c : kColumns) md << " " << FigureText(l, c) << " |";
    for (const std::string& p : paths) md << " " << MdCell(AxisText(l, p)) << " |";
    md << "\n";
  }
  if (failures > 0) {
    md << "\n## Failing runs, each replayed alone by its command\n\n";
    std::size_t listed = 0;
    for (const json* l : ranked) {
      if (!Failed(*l)) break;
      if (++listed > 50) {
        md << "\n(" << failures - 50 << " more in report.txt)\n";
        break;
      }
      md << "- run " << l->value("run", std::int64_t{-1}) << " (" << MdCell(ValuesText(*l))
         << "): " << l->value("verdict", "?");
      const std::string why = FailureText(*l);
      if (!why.empty()) md << "; " << MdCell(why);
      if (spec) md << "\n  `" << replay_of(*l) << "`";
      md << "\n";
    }
  }
  if (fs::exists(fs::path(out_dir) / "verdicts.png") || fs::exists(fs::path(out_dir) / "worst-runs.png")) {
    md << "\nPlots: `verdicts.png`, `worst-runs.png`; all of it in one file: `report.html`.\n";
  }
  hil::WriteTextFile(fs::path(out_dir) / "report.md", md.str());

  // report.html: one file, its plots embedded.
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset='utf-8'><title>HEHPA campaign " << HtmlEscape(name)
       << "</title><style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:0.5em 0}"
          "td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.fail{color:#b00}.pass{color:#070}"
          "code{background:#f4f4f4}img{max-width:100%}</style></head><body>\n";
  html << "<h1>Campaign " << HtmlEscape(name) << "</h1>\n<p>" << lines.size() << " of " << expected_runs << " runs"
       << HtmlEscape(wall) << (spec ? ", spec <code>" + HtmlEscape(spec->path) + "</code>" : "") << ": <b class='"
       << (failures == 0 && missing.empty() ? "pass'>all passed"
                                            : "fail'>" + std::to_string(failures) + " did not pass")
       << "</b>" << (missing.empty() ? "" : ", " + missing) << ".</p>\n";
  if (!criteria.empty()) {
    html << "<p>Criteria:";
    for (std::size_t i = 0; i < criteria.size(); ++i) html << (i ? "; " : " ") << HtmlEscape(criteria[i]);
    html << ".</p>\n";
  }
  html << "<h2>Verdicts</h2><table id='verdicts'><tr><th>verdict</th><th>runs</th></tr>";
  for (const auto& [verdict, count] : verdicts) html << "<tr><td>" << verdict << "</td><td>" << count << "</td></tr>";
  html << "</table>\n";
  if (!by_category.empty()) {
    html << "<table id='by-category'><tr><th>axis</th><th>value</th><th>runs</th><th>passed</th><th>did not "
            "pass</th></tr>";
    for (const CategoryCount& c : by_category) {
      html << "<tr><td>" << HtmlEscape(c.axis) << "</td><td>" << HtmlEscape(c.value) << "</td><td>" << c.runs
           << "</td><td>" << c.passed << "</td><td class='" << (c.passed < c.runs ? "fail" : "pass") << "'>"
           << c.runs - c.passed << "</td></tr>";
    }
    html << "</table>\n";
  }
  if (!plot_note.empty()) html << "<p>" << HtmlEscape(plot_note) << "</p>\n";
  if (const std::string uri = PngDataUri(fs::path(out_dir) / "verdicts.png"); !uri.empty()) {
    html << "<h2>Verdict over the axes</h2><img alt='verdict of each run' src='" << uri << "'>\n";
  }
  if (const std::string uri = PngDataUri(fs::path(out_dir) / "worst-runs.png"); !uri.empty()) {
    html << "<h2>Traces of the worst runs</h2><img alt='traces of the worst runs' src='" << uri << "'>\n";
  }
  html << "<h2>Runs, worst first</h2><table id='runs'><tr><th>run</th><th>verdict</th>";
  for (const Column& c : kColumns) html << "<th>" << HtmlEscape(c.label) << "</th>";
  for (const std::string& p : paths) html << "<th>" << HtmlEscape(p) << "</th>";
  html << "<th>why</th><th>replay</th></tr>\n";
  for (const json* l : ranked) {
    html << "<tr><td>" << l->value("run", std::int64_t{-1}) << "</td><td class='" << (Failed(*l) ? "fail" : "pass")
         << "'>" << HtmlEscape(l->value("verdict", "?")) << "</td>";
    for (const Column& c : kColumns) html << "<td>" << FigureText(*l, c) << "</td>";
    for (const std::string& p : paths) html << "<td>" << HtmlEscape(AxisText(*l, p)) << "</td>";
    html << "<td>" << HtmlEscape(FailureText(*l)) << "</td><td><code>" << (Failed(*l) ? HtmlEscape(replay_of(*l)) : "")
         << "</code></td></tr>\n";
  }
  html << "</table></body></html>\n";
  hil::WriteTextFile(fs::path(out_dir) / "report.html", html.str());

  std::cout << terminal << "report: " << (fs::path(out_dir) / "report.html").string() << "\n";
  return failures == 0 && missing.empty();
}

}  // namespace hehpa::campaign
