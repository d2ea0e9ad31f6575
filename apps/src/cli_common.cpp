// SPDX-License-Identifier: Apache-2.0
#include "cli_common.h"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/log.h"
#include "hehpa/io_bridge/can_log.h"
#include "hehpa/io_bridge/socketcan.h"

namespace hehpa::apps::cli {

void ParameterOptions::AddTo(CLI::App& command, bool with_duration) {
  command.add_option("--params", params_file, "parameter file (JSON, layout of params/hehpa_reference.json)")
      ->check(cli::kNonEmpty);
  command.add_option("--set", overrides, "override one parameter: key=value or section.key=value (repeatable)")
      ->allow_extra_args(false);
  if (with_duration) {
    duration_option = command.add_option("--duration", duration_text, "run duration [s] (default scenario.t_end)");
  }
  // sim and run own the plant (with a duration); hehpa-ctrl only sees its bus.
  command
      .add_option("--step-us", step_us,
                  with_duration ? "the plant's fixed integration step [us]"
                                : "the plant's I/O cycle [us] (its --io-us, else its --step-us)")
      ->transform(cli::WholeIn(1, 1000000));
}

hil::ParameterSet ParameterOptions::Load() const {
  std::optional<double> duration;
  if (!duration_text.empty() || (duration_option != nullptr && duration_option->count() > 0)) {
    if (!HasOuterSpace(duration_text)) duration = emulator::ParseNumber(duration_text);
    if (!duration || !std::isfinite(*duration) || *duration <= 0 || *duration > 3600) {
      throw emulator::ConfigError("--duration '" + duration_text + "': must be a number of seconds in (0, 3600]");
    }
  }
  return hil::LoadParameterSet(params_file, overrides, duration);
}

void CanOptions::AddTo(CLI::App& command, bool required) {
  auto* option = command.add_option("--can", interface, "SocketCAN interface (vcan0, can0)")->check(cli::kNonEmpty);
  if (required) option->required();
  command.add_flag("--can-fd", fd,
                   "CAN FD (the interface must carry it): frames with bit-rate switch, the sensors and the reference "
                   "packed in one frame each (SensorsFd, ReferenceFd); both ends must be given it");
  command.add_option("--can-log", log_path, "write every frame sent and received in candump -L format")
      ->check(cli::kNonEmpty);
}

std::unique_ptr<io_bridge::CanController> CanOptions::Open() const {
  std::unique_ptr<io_bridge::CanController> can =
      std::make_unique<io_bridge::SocketCanController>(io_bridge::SocketCanController::Options{interface, fd, 0});
  if (!log_path.empty()) can = std::make_unique<io_bridge::LoggingCanController>(std::move(can), log_path);
  can->Start();
  return can;
}

void DdsCliOptions::AddTo(CLI::App& command) {
  command.add_flag("--dds", enabled, "publish and subscribe on DDS topics (Cyclone DDS)");
  command.add_option("--dds-domain", domain_id, "DDS domain id")->transform(cli::WholeIn(0, 230));
  command
      .add_option("--dds-config", config_path,
                  "Cyclone DDS configuration XML (default: CYCLONEDDS_URI if set, else loopback only)")
      ->check(cli::kNonEmpty);
  command.add_flag("--ros2-names", ros2_names, "ROS 2 names: topics rt/hehpa/..., types hehpa::msg::dds_::Name_");
}

void ContinueInDdsTwin(char** argv) {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  const std::filesystem::path me = error ? std::filesystem::path(argv[0]) : self;
  const std::filesystem::path twin = me.parent_path() / "hehpa-emu-dds";
  std::string twin_text = twin.string();
  // The twin itself, or a build without one (the main job's), cannot hand the run on.
  if (me.filename() == "hehpa-emu-dds" || !std::filesystem::exists(twin)) {
    throw emulator::ConfigError("--dds or --trace-format hdf5|mat: this build has none of them (" + twin_text +
                                " is what carries them: build with HEHPA_DDS and HEHPA_HDF5 on)");
  }
  argv[0] = twin_text.data();
  execv(twin_text.c_str(), argv);
  throw emulator::SetupError("--dds or --trace-format hdf5: cannot start " + twin_text +
                             " (hehpa-emu's twin with the DDS transport and HDF5): " + std::strerror(errno));
}

io_bridge::DdsOptions DdsCliOptions::Resolve() const {
  io_bridge::DdsOptions options;
  options.domain_id = static_cast<std::uint32_t>(domain_id);
  options.ros2_names = ros2_names;
  if (!config_path.empty()) {
    std::ifstream in(config_path);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in || text.str().empty())
      throw emulator::ConfigError("--dds-config '" + config_path + "': cannot read the file");
    options.config = text.str();
    options.config_source = "configuration " + config_path;
  } else if (const char* uri = std::getenv("CYCLONEDDS_URI"); uri != nullptr && *uri != '\0') {
    options.config.clear();  // Cyclone reads it
    options.config_source = std::string("CYCLONEDDS_URI=") + uri;
  }
  return options;
}

void ShowValidDefaults(CLI::App& app) {
  for (CLI::Option* option : app.get_options()) {
    std::string text = option->get_default_str();
    bool valid = !text.empty() && text != "[]";
    for (int i = 0; valid; ++i) {
      try {
        std::string copy = text;
        valid = (*option->get_validator(i))(copy).empty();
      } catch (const CLI::OptionNotFound&) {
        break;
      }
    }
    if (!valid) option->default_str("");
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) ShowValidDefaults(*sub);
}

void LogFlags::AddTo(CLI::App& app) {
  CLI::Option* quiet_flag =
      app.add_flag("-q,--quiet", quiet, "warnings and errors only on standard error: no progress, no notes");
  app.add_flag("-v,--verbose", verbose, "debug messages too (each campaign run as it ends)")->excludes(quiet_flag);
  // Subcommands made after this hand the flags up to the program: `hehpa-emu campaign SPEC -q` works.
  app.fallthrough();
}

void LogFlags::Apply(const std::string& program) const {
  hil::ConfigureLog(program, quiet ? hil::LogLevel::kWarning : verbose ? hil::LogLevel::kDebug : hil::LogLevel::kInfo);
}

bool ParseCommandLine(CLI::App& app, int argc, char** argv, const char* program, int& exit_code) {
  hil::ConfigureLog(program, hil::LogLevel::kInfo);
  ShowValidDefaults(app);
  // CLI11 answers a misspelt subcommand with "A subcommand is required".
  const std::vector<CLI::App*> subcommands = app.get_subcommands([](CLI::App*) { return true; });
  if (argc > 1 && argv[1][0] != '-' && !subcommands.empty() &&
      std::none_of(subcommands.begin(), subcommands.end(), [&](CLI::App* s) { return s->check_name(argv[1]); })) {
    hil::LogError("unknown subcommand '" + std::string(argv[1]) + "'\nRun '" + program + " --help' for usage.");
    exit_code = kExitUsageError;
    return true;
  }
  try {
    app.parse(argc, argv);
    return false;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      exit_code = app.exit(e);  // --help
    } else {
      hil::LogError(std::string(e.what()) + "\nRun '" + program + " --help' for usage.");
      exit_code = kExitUsageError;
    }
    return true;
  }
}

}  // namespace hehpa::apps::cli
