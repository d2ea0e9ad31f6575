// SPDX-License-Identifier: Apache-2.0
#pragma once
// Pieces the command lines of hehpa-emu and hehpa-ctrl share.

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

/// A finite number above 0, for durations, timeouts and rates (CLI::PositiveNumber lets "nan" through,
/// which would turn a timeout off).
inline const CLI::Validator kPositiveFinite(
    [](std::string& text) -> std::string {
      const std::optional<double> value = emulator::ParseNumber(text);
      if (!value || !std::isfinite(*value) || *value <= 0) return "must be a finite number above 0, not '" + text + "'";
      return {};
    },
    "POSITIVE");

/// A whole number, 0 or more, for indices and CPU numbers (CLI::NonNegativeNumber's message printed
/// its upper bound, DBL_MAX, as 309 digits).
inline const CLI::Validator kNonNegativeWhole(
    [](std::string& text) -> std::string {
      long long value = 0;
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
      if (text.empty() || ec != std::errc() || end != text.data() + text.size() || value < 0) {
        return "must be a whole number, 0 or more, not '" + text + "'";
      }
      return {};
    },
    "N>=0");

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
