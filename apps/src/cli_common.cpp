#include "cli_common.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "hehpa/apps/cli.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/io_bridge/can_log.h"
#include "hehpa/io_bridge/socketcan.h"

namespace hehpa::cli {

void ParameterOptions::AddTo(CLI::App& command, bool with_duration) {
  command.add_option("--params", params_file, "parameter file (JSON, layout of profiles/params/hehpa_reference.json)");
  command.add_option("--set", overrides, "override one parameter: key=value or section.key=value (repeatable)")
      ->allow_extra_args(false);
  if (with_duration) command.add_option("--duration", duration_text, "run duration [s] (default scenario.t_end)");
  command.add_option("--step-us", step_us, "fixed I/O step [us]")->check(CLI::Range(1, 1000000));
}

ParameterSet ParameterOptions::Load() const {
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

void CanOptions::AddTo(CLI::App& command, bool required) {
  auto* option = command.add_option("--can", interface, "SocketCAN interface (vcan0, can0)");
  if (required) option->required();
  command.add_flag("--can-fd", fd, "send CAN FD frames with bit-rate switch (the interface must carry CAN FD)");
  command.add_option("--can-log", log_path, "write every frame sent and received in candump -L format");
}

std::unique_ptr<bus::CanController> CanOptions::Open() const {
  std::unique_ptr<bus::CanController> can =
      std::make_unique<bus::SocketCanController>(bus::SocketCanController::Options{interface, fd, 0});
  if (!log_path.empty()) can = std::make_unique<bus::LoggingCanController>(std::move(can), log_path);
  can->Start();
  return can;
}

void DdsCliOptions::AddTo(CLI::App& command) {
  command.add_flag("--dds", enabled, "publish and subscribe on DDS topics (Cyclone DDS)");
  command.add_option("--dds-domain", domain_id, "DDS domain id")->check(CLI::Range(0, 230));
  command.add_option("--dds-config", config_path,
                     "Cyclone DDS configuration XML (default: CYCLONEDDS_URI if set, else loopback only)");
  command.add_flag("--ros2-names", ros2_names, "ROS 2 names: topics rt/hehpa/..., types hehpa::msg::dds_::Name_");
}

bus::DdsOptions DdsCliOptions::Resolve() const {
  bus::DdsOptions options;
  options.domain_id = static_cast<std::uint32_t>(domain_id);
  options.ros2_names = ros2_names;
  if (!config_path.empty()) {
    std::ifstream in(config_path);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in || text.str().empty()) throw ConfigError("--dds-config '" + config_path + "': cannot read the file");
    options.config = text.str();
    options.config_source = "configuration " + config_path;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    options.config.clear();  // Cyclone reads it
    options.config_source = std::string("CYCLONEDDS_URI=") + uri;
  }
  return options;
}

namespace {

std::string Milliseconds(const json& seconds) {
  if (!seconds.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", seconds.get<double>() * 1e3);
  return text;
}

std::string Scaled(const json& value, double factor) {
  if (!value.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value.get<double>() * factor);
  return text;
}

const json& Field(const json& j, std::initializer_list<const char*> path) {
  static const json missing;
  const json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return missing;
    at = &(*at)[key];
  }
  return *at;
}

}  // namespace

void PrintSummary(std::ostream& out, const std::vector<std::pair<std::string, json>>& runs) {
  const json& run = runs.front().second["run"];
  out << "HEHPA run: profile " << run["profile"].get<std::string>() << ", "
      << FormatNumber(run["duration_s"].get<double>()) << " s at " << FormatNumber(run["step_us"].get<double>())
      << " us steps, disturbance " << (run["disturbance"].get<bool>() ? "on" : "off") << "\n";
  struct Line {
    const char* label;
    std::string (*cell)(const json&);
  };
  const Line lines[] = {
      {"status", [](const json& s) { return s["status"].get<std::string>(); }},
      {"acceleration error RMS [m/s^2]", [](const json& s) { return Scaled(Field(s, {"tracking", "acceleration", "rms"}), 1); }},
      {"acceleration error max [m/s^2]", [](const json& s) { return Scaled(Field(s, {"tracking", "acceleration", "max_abs"}), 1); }},
      {"acceleration 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "acceleration", "settling_time_s"})); }},
      {"velocity error RMS [mm/s]", [](const json& s) { return Scaled(Field(s, {"tracking", "velocity", "rms"}), 1e3); }},
      {"position error RMS [um]", [](const json& s) { return Scaled(Field(s, {"tracking", "position", "rms"}), 1e6); }},
      {"brake pressure error RMS [bar]",
       [](const json& s) { return Scaled(Field(s, {"tracking", "brake_pressure", "rms"}), 1e-5); }},
      {"brake pressure 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "brake_pressure", "settling_time_s"})); }},
      {"servo spool 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "servo_spool", "settling_time_s"})); }},
      {"supply pressure error RMS [bar]",
       [](const json& s) { return Scaled(Field(s, {"tracking", "supply_pressure", "rms"}), 1e-5); }},
      {"disturbance recovery [ms]", [](const json& s) { return Milliseconds(Field(s, {"disturbance", "recovery_s"})); }},
      {"release recovery [ms]", [](const json& s) { return Milliseconds(Field(s, {"disturbance", "release_recovery_s"})); }},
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
      {"rt wake-up p50/p99.9/max [us]",
       [](const json& s) {
         const json& w = Field(s, {"realtime", "wake_latency_us"});
         return w.is_object() ? Scaled(w["p50"], 1) + "/" + Scaled(w["p999"], 1) + "/" + Scaled(w["max"], 1) : "-";
       }},
      {"rt execution p50/p99.9/max [us]",
       [](const json& s) {
         const json& w = Field(s, {"realtime", "execution_us"});
         return w.is_object() ? Scaled(w["p50"], 1) + "/" + Scaled(w["p999"], 1) + "/" + Scaled(w["max"], 1) : "-";
       }},
      {"rt overruns", [](const json& s) {
         const json& o = Field(s, {"realtime", "overruns"});
         return o.is_number() ? std::to_string(o.get<long>()) : "-";
       }},
      {"bus rejected frames", [](const json& s) {
         const json& r = Field(s, {"bus", "rejected_total"});
         return r.is_number() ? std::to_string(r.get<long>()) : "-";
       }},
  };
  char text[160];
  std::snprintf(text, sizeof text, "  %-34s", "");
  out << text;
  for (const auto& [label, summary] : runs) {
    std::snprintf(text, sizeof text, "%18s", label.c_str());
    out << text;
  }
  out << "\n";
  for (const Line& line : lines) {
    bool any = false;
    for (const auto& [label, summary] : runs) any |= line.cell(summary) != "-";
    if (!any) continue;  // a run kind without this figure (no realtime, no bus)
    std::snprintf(text, sizeof text, "  %-34s", line.label);
    out << text;
    for (const auto& [label, summary] : runs) {
      std::snprintf(text, sizeof text, "%18s", line.cell(summary).c_str());
      out << text;
    }
    out << "\n";
  }
  for (const auto& [label, summary] : runs) {
    for (const auto& e : summary["events"]) {
      out << "  event " << label << " t = " << FormatNumber(e["t_s"].get<double>()) << " s: "
          << e["what"].get<std::string>() << "\n";
    }
  }
}

void WriteJsonFile(const std::filesystem::path& path, const json& value) { WriteTextFile(path, value.dump(1) + "\n"); }

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw SetupError("writing '" + path.string() + "' failed");
}

bool ParseCommandLine(CLI::App& app, int argc, char** argv, const char* program, int& exit_code) {
  try {
    app.parse(argc, argv);
    return false;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      exit_code = app.exit(e);  // --help
    } else {
      std::cerr << program << ": " << e.what() << "\nRun '" << program << " --help' for usage.\n";
      exit_code = kExitUsageError;
    }
    return true;
  }
}

}  // namespace hehpa::cli
