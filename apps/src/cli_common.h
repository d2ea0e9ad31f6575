// SPDX-License-Identifier: Apache-2.0
#pragma once
// Pieces the command lines of hehpa-emu and hehpa-ctrl share.

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/io_bridge/can_bus.h"
#include "hehpa/io_bridge/dds_options.h"

namespace hehpa::apps::cli {

using json = nlohmann::ordered_json;

/// -q/--quiet and -v/--verbose, on the program and (given after it) on any subcommand.
struct LogFlags {
  bool quiet = false, verbose = false;
  void AddTo(CLI::App& app);
  /// Configures the logger (hil/log.h) for `program` at the level the flags ask.
  void Apply(const std::string& program) const;
};

/// True if text has a space or tab at either end ("--duration ' 1'"): refused rather than trimmed, as
/// `--set 'm_P= 80'` is, so that a value is taken only as written.
inline bool HasOuterSpace(const std::string& text) {
  return !text.empty() && (std::isspace(static_cast<unsigned char>(text.front())) != 0 ||
                           std::isspace(static_cast<unsigned char>(text.back())) != 0);
}

/// A path, an interface, a command: given, it is not empty (`--scenario ''` ran without one).
inline const CLI::Validator kNonEmpty(
    [](std::string& text) -> std::string { return text.empty() ? "must not be empty" : std::string(); }, "");

/// A number in (0, max], for durations, timeouts and rates (CLI::PositiveNumber lets "nan" through,
/// which would turn a timeout off, and 1e23 s is a timeout turned off too).
inline CLI::Validator PositiveUpTo(double max) {
  const std::string range = "(0, " + emulator::FormatNumber(max) + "]";
  return CLI::Validator(
      [max, range](std::string& text) -> std::string {
        const std::optional<double> value = HasOuterSpace(text) ? std::nullopt : emulator::ParseNumber(text);
        if (!value || !std::isfinite(*value) || *value <= 0 || *value > max) {
          return "must be a number in " + range + ", not '" + text + "'";
        }
        return {};
      },
      "in " + range);
}

/// A whole number in [lo, hi] in decimal digits. CLI11 reads integers with strtoll base 0, so alone it
/// takes "010" as 8 and "0x10" as 16, and it says "1.5 not in range 1 to 10"; the text is rewritten
/// in canonical decimal before CLI11 converts it (so it is given with ->transform, not ->check, whose
/// validators work on a copy).
inline CLI::Validator WholeIn(long long lo, long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        long long value = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < lo || value > hi) {
          return "must be a whole number in " + range + ", not '" + text + "'";
        }
        text = std::to_string(value);
        return {};
      },
      "in " + range);
}

/// The exit codes (apps/exit_codes.h, README "Exit codes") as --help ends with them.
inline constexpr const char* kExitCodeFooter =
    "Exit codes: 0 success; 1 another error (a plot, a write); 2 a bad flag, parameter or file (nothing was run); "
    "3 solver failure; 4 real-time overrun with --on-overrun halt; 5 the bus peer never started or stopped "
    "answering; 6 runs that did not pass (campaign, merge) or failed acceptance criteria (sim, run); 130, 143 "
    "interrupted by SIGINT, SIGTERM.";

/// --help shows each option's default (CLI11's always_capture_default), except where the default is a
/// sentinel its own validators refuse (--io-us 0 for "the step", --replay -1 for "none", an empty
/// list): the help text says what those mean. Call once every option is added.
void ShowValidDefaults(CLI::App& app);

/// Options every command that builds a parameter set shares.
struct ParameterOptions {
  std::string params_file;
  std::vector<std::string> overrides;
  std::string duration_text;               ///< kept as text so "nan" is caught with the flag named
  CLI::Option* duration_option = nullptr;  ///< given (even as '') or not
  int step_us = 100;

  void AddTo(CLI::App& command, bool with_duration);
  std::int64_t step_ns() const { return static_cast<std::int64_t>(step_us) * 1000; }
  /// The reference set, the file, the overrides, the duration; validated. Throws ConfigError.
  hil::ParameterSet Load() const;
};

/// Options of a CAN transport.
struct CanOptions {
  std::string interface;
  bool fd = false;
  std::string log_path;

  void AddTo(CLI::App& command, bool required);
  /// SocketCAN on the interface, wrapped in a candump logger with --can-log. Throws TransportError.
  std::unique_ptr<io_bridge::CanController> Open() const;
};

/// Options of the DDS transport.
struct DdsCliOptions {
  bool enabled = false;
  int domain_id = 0;
  std::string config_path;
  bool ros2_names = false;

  void AddTo(CLI::App& command);
  /// --dds-config's file, else CYCLONEDDS_URI, else the built-in loopback configuration. Throws
  /// ConfigError for a file that cannot be read.
  io_bridge::DdsOptions Resolve() const;
};

/// hehpa-emu has no DDS (dds_options.h): a --dds command continues in its twin hehpa-emu-dds, next
/// to it, with the same arguments. Throws SetupError when the twin cannot be started.
[[noreturn]] void ContinueInDdsTwin(char** argv);

/// CLI11's parse; returns an exit code when the program should end now (help, usage error).
bool ParseCommandLine(CLI::App& app, int argc, char** argv, const char* program, int& exit_code);

}  // namespace hehpa::apps::cli
