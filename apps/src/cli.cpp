#include "hehpa/apps/cli.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hehpa/apps/plots.h"
#include "hehpa/apps/session.h"
#include "hehpa/apps/trace.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

// Options every command that builds a parameter set shares.
struct ParameterOptions {
  std::string params_file;
  std::vector<std::string> overrides;
  std::string duration_text;  // kept as text so "nan" is caught with the flag named
  int step_us = 100;

  void AddTo(CLI::App& command, bool with_duration) {
    command.add_option("--params", params_file, "parameter file (JSON, layout of profiles/params/hehpa_reference.json)");
    command.add_option("--set", overrides, "override one parameter: key=value or section.key=value (repeatable)")
        ->allow_extra_args(false);
    if (with_duration) command.add_option("--duration", duration_text, "run duration [s] (default scenario.t_end)");
    command.add_option("--step-us", step_us, "fixed I/O step [us]")->check(CLI::Range(1, 1000000));
  }

  std::int64_t step_ns() const { return static_cast<std::int64_t>(step_us) * 1000; }

  ParameterSet Load() const {
    ParameterSet set = ReferenceParameters();
    if (!params_file.empty()) ApplyParameterFile(set, params_file);
    for (const auto& o : overrides) ApplyParameterOverride(set, o);
    if (!duration_text.empty()) {
      double duration = 0;
      std::istringstream in(duration_text);
      in >> duration;
      if (!in || !in.eof() || !std::isfinite(duration) || duration <= 0 || duration > 3600) {
        throw ConfigError("--duration " + duration_text + ": must be a number of seconds in (0, 3600]");
      }
      set.scenario.t_end = duration;
    }
    ValidateParameterSet(set);
    return set;
  }
};

std::string Milliseconds(const json& seconds) {
  if (!seconds.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", seconds.get<double>() * 1e3);
  return text;
}

std::string Scaled(const json& value, double factor, const char* format = "%.4g") {
  if (!value.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, format, value.get<double>() * factor);
  return text;
}

// The readable summary on the terminal: one column per run.
void PrintSummary(std::ostream& out, const std::vector<std::pair<std::string, json>>& runs) {
  const json& first = runs.front().second;
  const json& run = first["run"];
  out << "HEHPA run: profile " << run["profile"].get<std::string>() << ", "
      << FormatNumber(run["duration_s"].get<double>()) << " s at " << FormatNumber(run["step_us"].get<double>())
      << " us steps, disturbance " << (run["disturbance"].get<bool>() ? "on" : "off") << "\n";
  struct Line {
    const char* label;
    std::string (*cell)(const json&);
  };
  const Line lines[] = {
      {"acceleration error RMS [m/s^2]", [](const json& s) { return Scaled(s["tracking"]["acceleration"]["rms"], 1); }},
      {"acceleration error max [m/s^2]",
       [](const json& s) { return Scaled(s["tracking"]["acceleration"].value("max_abs", json()), 1); }},
      {"acceleration 5% settling [ms]",
       [](const json& s) { return Milliseconds(s["tracking"]["acceleration"].value("settling_time_s", json())); }},
      {"velocity error RMS [mm/s]", [](const json& s) { return Scaled(s["tracking"]["velocity"]["rms"], 1e3); }},
      {"position error RMS [um]", [](const json& s) { return Scaled(s["tracking"]["position"]["rms"], 1e6); }},
      {"brake pressure error RMS [bar]",
       [](const json& s) { return Scaled(s["tracking"]["brake_pressure"]["rms"], 1e-5); }},
      {"brake pressure 5% settling [ms]",
       [](const json& s) { return Milliseconds(s["tracking"]["brake_pressure"].value("settling_time_s", json())); }},
      {"servo spool 5% settling [ms]",
       [](const json& s) { return Milliseconds(s["tracking"]["servo_spool"].value("settling_time_s", json())); }},
      {"supply pressure error RMS [bar]",
       [](const json& s) { return Scaled(s["tracking"]["supply_pressure"]["rms"], 1e-5); }},
      {"disturbance recovery [ms]",
       [](const json& s) { return s["disturbance"].is_object() ? Milliseconds(s["disturbance"]["recovery_s"]) : "-"; }},
      {"release recovery [ms]",
       [](const json& s) {
         return s["disturbance"].is_object() ? Milliseconds(s["disturbance"]["release_recovery_s"]) : "-";
       }},
      {"solver steps / rhs / jac",
       [](const json& s) {
         const json& v = s["solver"];
         return std::to_string(v["steps"].get<long>()) + "/" + std::to_string(v["rhs_evaluations"].get<long>()) +
                "/" + std::to_string(v["jacobian_evaluations"].get<long>());
       }},
      {"error-test / convergence fails",
       [](const json& s) {
         const json& v = s["solver"];
         return std::to_string(v["error_test_failures"].get<long>()) + "/" +
                std::to_string(v["nonlinear_convergence_failures"].get<long>());
       }},
      {"wall time [ms]", [](const json& s) { return Milliseconds(s["wall_time_s"]); }},
  };
  char text[160];
  std::snprintf(text, sizeof text, "  %-34s", "");
  out << text;
  for (const auto& [label, summary] : runs) {
    std::snprintf(text, sizeof text, "%16s", label.c_str());
    out << text;
  }
  out << "\n";
  for (const Line& line : lines) {
    std::snprintf(text, sizeof text, "  %-34s", line.label);
    out << text;
    for (const auto& [label, summary] : runs) {
      std::snprintf(text, sizeof text, "%16s", line.cell(summary).c_str());
      out << text;
    }
    out << "\n";
  }
}

void WriteJsonFile(const fs::path& path, const json& value) {
  std::ofstream out(path);
  out << value.dump(1) << "\n";
  if (!out) throw SetupError("writing '" + path.string() + "' failed");
}

struct SimOptions {
  ParameterOptions parameters;
  std::string profile = "sine";
  std::string controller = "ftsmc";
  std::string valve_input;
  std::string disturbance = "on";
  std::string out_dir;
  bool plots = false;
  bool compare = false;
};

struct RunOutcome {
  json summary;
  bool solver_failed = false;
};

RunOutcome RunOne(const SimOptions& options, const ParameterSet& set, const std::string& controller,
                  const AccelerationProfile& profile, const std::shared_ptr<const ValveInputSchedule>& schedule,
                  const fs::path& dir) {
  fs::create_directories(dir);
  SessionConfig config;
  config.step_ns = options.parameters.step_ns();
  config.duration_s = set.scenario.t_end;
  config.disturbance = options.disturbance == "on";
  std::unique_ptr<ValveDriver> driver;
  if (controller == "none") {
    driver = std::make_unique<ScheduleDriver>(schedule);
  } else {
    driver = std::make_unique<InProcessControllerDriver>(
        controller == "ftsmc" ? ControllerKind::kFtsmc : ControllerKind::kSmc, set, config.step_ns);
  }
  CsvTraceWriter writer((dir / "trace.csv").string());
  MetricsRecorder metrics;
  const SessionResult result = RunSession(set, config, profile, *driver, {&writer, &metrics});
  writer.Close();
  RunDescription description{options.profile,       controller,
                             config.disturbance,    config.duration_s,
                             config.step_s(),       options.parameters.params_file,
                             options.parameters.overrides};
  RunOutcome outcome{SummarizeRun(description, set, metrics, result), result.solver_failed};
  WriteJsonFile(dir / "summary.json", outcome.summary);
  if (result.solver_failed) {
    std::cerr << "hehpa-emu: solver failure (" << controller << "): CVODE returned " << result.failure.FlagName()
              << " at t = " << FormatNumber(result.failure.t) << " s, last step size "
              << FormatNumber(result.failure.last_step_size) << " s"
              << (result.failure.message.empty() ? "" : ": " + result.failure.message) << "\n"
              << "hehpa-emu: the trace up to the failure is in " << (dir / "trace.csv").string() << "\n";
  }
  return outcome;
}

int RunSim(const SimOptions& options) {
  if (options.compare && options.controller == "none") {
    throw ConfigError("--compare runs ftsmc against smc; it cannot be combined with --controller none");
  }
  if (!options.valve_input.empty() && options.controller != "none") {
    throw ConfigError("--valve-input replays recorded inputs open loop; it needs --controller none");
  }
  const ParameterSet set = options.parameters.Load();
  StepCount(set.scenario.t_end, options.parameters.step_ns());  // a whole number of steps, checked up front
  const std::unique_ptr<AccelerationProfile> profile = MakeAccelerationProfile(options.profile, set.scenario);
  std::shared_ptr<const ValveInputSchedule> schedule;
  if (!options.valve_input.empty()) {
    schedule = std::make_shared<ValveInputSchedule>(ValveInputSchedule::FromCsv(options.valve_input, set.plant));
  }
  const fs::path out_dir(options.out_dir);
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error) throw ConfigError("--out '" + options.out_dir + "': cannot create the directory: " + error.message());

  const std::vector<std::string> controllers =
      options.compare ? std::vector<std::string>{"ftsmc", "smc"} : std::vector<std::string>{options.controller};
  std::vector<std::pair<std::string, json>> summaries;
  std::vector<std::pair<std::string, std::string>> traces;
  bool solver_failed = false;
  for (const auto& controller : controllers) {
    const fs::path dir = options.compare ? out_dir / controller : out_dir;
    RunOutcome outcome = RunOne(options, set, controller, *profile, schedule, dir);
    solver_failed |= outcome.solver_failed;
    summaries.emplace_back(controller, std::move(outcome.summary));
    traces.emplace_back(controller, (dir / "trace.csv").string());
  }
  if (options.compare) {
    json combined;
    for (const auto& [label, summary] : summaries) combined[label] = summary;
    WriteJsonFile(out_dir / "compare.json", combined);
  }
  PrintSummary(std::cout, summaries);
  for (const auto& [label, trace] : traces) {
    std::cout << "  trace " << trace << "\n";
  }
  if (options.plots) {
    RenderPlots((out_dir / "plots").string(), traces);
    std::cout << "  plots " << (out_dir / "plots").string() << "/ (acceleration.png, overview.png, ...)\n";
  }
  return solver_failed ? kExitSolverFailure : kExitSuccess;
}

int RunParams(const ParameterOptions& options, bool as_json) {
  const ParameterSet set = options.Load();
  if (as_json) {
    std::cout << ParameterSetToJson(set).dump(1) << "\n";
    return kExitSuccess;
  }
  const json values = ParameterSetToJson(set);
  for (const ParameterInfo& info : ParameterSchema()) {
    std::printf("%-10s %-18s %-14s %-8s %-16s %s\n", info.section.c_str(), info.key.c_str(),
                values[info.section][info.key].dump().c_str(), info.unit.c_str(),
                info.range.empty() ? "" : info.range.c_str(), info.note.c_str());
  }
  return kExitSuccess;
}

// Per-step timing: the time between successive rows is the cost of one closed-loop step (measure,
// reference, controller, integrate).
class StepTimer final : public TraceSink {
 public:
  void Append(const TraceRow& /*row*/) override {
    const auto now = std::chrono::steady_clock::now();
    if (has_last_) step_us.push_back(std::chrono::duration<double, std::micro>(now - last_).count());
    last_ = now;
    has_last_ = true;
  }
  void Restart() { has_last_ = false; }
  std::vector<double> step_us;

 private:
  std::chrono::steady_clock::time_point last_;
  bool has_last_ = false;
};

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto index = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(index, sorted.size() - 1)];
}

int RunBench(const ParameterOptions& options, int repeats, bool as_json) {
  const ParameterSet set = options.Load();
  SessionConfig config;
  config.step_ns = options.step_ns();
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);
  StepTimer timer;
  std::vector<double> scenario_ms;
  for (int r = 0; r < repeats; ++r) {
    InProcessControllerDriver driver(ControllerKind::kFtsmc, set, config.step_ns);
    timer.Restart();
    const SessionResult result = RunSession(set, config, profile, driver, {&timer});
    if (result.solver_failed) throw SetupError("bench: the scenario failed: " + result.failure.FlagName());
    scenario_ms.push_back(result.wall_time_s * 1e3);
  }
  std::vector<double> steps = timer.step_us;
  std::sort(steps.begin(), steps.end());
  std::sort(scenario_ms.begin(), scenario_ms.end());
  json out = {{"step_us_p50", Percentile(steps, 0.5)},
              {"step_us_p99", Percentile(steps, 0.99)},
              {"step_us_p999", Percentile(steps, 0.999)},
              {"step_us_max", steps.empty() ? 0.0 : steps.back()},
              {"scenario_ms", Percentile(scenario_ms, 0.5)},
              {"steps", steps.size()},
              {"repeats", repeats},
              {"step_us", options.step_us}};
  if (as_json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("closed-loop step (sine, ftsmc, disturbance on), %zu steps over %d runs:\n", steps.size(), repeats);
    std::printf("  p50 %.3f us   p99 %.3f us   p99.9 %.3f us   max %.3f us\n", out["step_us_p50"].get<double>(),
                out["step_us_p99"].get<double>(), out["step_us_p999"].get<double>(), out["step_us_max"].get<double>());
    std::printf("  whole %s s scenario (median of %d): %.3f ms\n", FormatNumber(config.duration_s).c_str(), repeats,
                out["scenario_ms"].get<double>());
  }
  return kExitSuccess;
}

}  // namespace

int RunHehpaEmu(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe is a write error to report, not a silent death
  CLI::App app{"HEHPA-HIL: plant emulator of the hybrid electro-hydraulic/pneumatic actuator"};
  app.require_subcommand(1);

  SimOptions sim;
  CLI::App* sim_command = app.add_subcommand("sim", "closed- or open-loop run as fast as possible");
  sim.parameters.AddTo(*sim_command, true);
  sim_command->add_option("--profile", sim.profile, "sine, pulse, or a CSV file with columns t[s],a_T[m/s^2]");
  sim_command->add_option("--controller", sim.controller, "ftsmc, smc, or none (open loop)")
      ->check(CLI::IsMember({"ftsmc", "smc", "none"}));
  sim_command->add_option("--valve-input", sim.valve_input,
                          "CSV with columns t[s],u_s[V],u_PC[V], each row held until the next (--controller none)");
  sim_command->add_option("--disturbance", sim.disturbance, "composite disturbance Phi_D: on or off")
      ->check(CLI::IsMember({"on", "off"}));
  sim_command->add_option("--out", sim.out_dir, "output directory (trace.csv, summary.json, plots/)")->required();
  sim_command->add_flag("--plots", sim.plots, "draw PNG plots into OUT/plots");
  sim_command->add_flag("--compare", sim.compare, "run ftsmc and smc and draw them together");

  ParameterOptions params;
  bool params_json = false;
  CLI::App* params_command = app.add_subcommand("params", "print the effective parameter set");
  params.AddTo(*params_command, true);
  params_command->add_flag("--json", params_json, "as {section: {key: value}} in SI");

  ParameterOptions bench;
  bool bench_json = false;
  int repeats = 20;
  CLI::App* bench_command = app.add_subcommand("bench", "time the closed-loop step and the whole scenario");
  bench.AddTo(*bench_command, true);
  bench_command->add_flag("--json", bench_json, "one JSON object");
  bench_command->add_option("--repeats", repeats, "runs of the scenario")->check(CLI::Range(1, 100000));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    std::cerr << "hehpa-emu: " << e.what() << "\nRun 'hehpa-emu --help' for usage.\n";
    return kExitUsageError;
  }

  try {
    if (*sim_command) return RunSim(sim);
    if (*params_command) return RunParams(params, params_json);
    if (*bench_command) return RunBench(bench, repeats, bench_json);
  } catch (const ConfigError& e) {
    std::cerr << "hehpa-emu: " << e.what() << "\n";
    return kExitUsageError;
  } catch (const PlotError& e) {
    std::cerr << "hehpa-emu: plots: " << e.what() << "\n";
    return kExitOtherError;
  } catch (const std::exception& e) {
    std::cerr << "hehpa-emu: " << e.what() << "\n";
    return kExitOtherError;
  }
  return kExitOtherError;
}

}  // namespace hehpa
