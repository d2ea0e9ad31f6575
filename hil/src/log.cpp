// SPDX-License-Identifier: Apache-2.0
// Spdlog header-only with fmt header-only: Debian ships both as shared libraries only, and hehpa-emu
// links statically (HEHPA_STATIC_CLI). This file is kept out of the unity build so that the defines
// reach nothing else.
#define FMT_HEADER_ONLY
#define SPDLOG_FMT_EXTERNAL
#include "hehpa/hil/log.h"

#include <memory>
#include <mutex>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

namespace hehpa::hil {

namespace {

struct LogState {
  std::string program = "hehpa-emu";
  LogLevel level = LogLevel::kInfo;
  std::shared_ptr<spdlog::logger> logger;
};

LogState& State() {
  static LogState state;
  static std::once_flag made;
  std::call_once(made, [] {
    // Not registered in spdlog's registry (no global name to clash), flushed at every line: a log
    // read while the program runs (tail -f, a Slurm job's output) is never behind.
    state.logger = std::make_shared<spdlog::logger>("hehpa", std::make_shared<spdlog::sinks::stderr_sink_mt>());
    state.logger->set_pattern("%v");
    state.logger->set_level(spdlog::level::trace);
    state.logger->flush_on(spdlog::level::trace);
  });
  return state;
}

const char* Prefix(LogLevel level) {
  switch (level) {
    case LogLevel::kWarning: return "warning: ";
    case LogLevel::kDebug: return "debug: ";
    default: return "";
  }
}

spdlog::level::level_enum SpdlogLevel(LogLevel level) {
  switch (level) {
    case LogLevel::kError: return spdlog::level::err;
    case LogLevel::kWarning: return spdlog::level::warn;
    case LogLevel::kInfo: return spdlog::level::info;
    case LogLevel::kDebug: return spdlog::level::debug;
  }
  return spdlog::level::info;
}

}  // namespace

void ConfigureLog(const std::string& program, LogLevel level) {
  LogState& state = State();
  state.program = program;
  state.level = level;
}

void SetLogTimestamps(bool on) {
  State().logger->set_pattern(on ? "%Y-%m-%dT%H:%M:%S.%eZ %v" : "%v", spdlog::pattern_time_type::utc);
}

bool LogEnabled(LogLevel level) { return static_cast<int>(level) <= static_cast<int>(State().level); }

const std::string& LogProgram() { return State().program; }

void Log(LogLevel level, std::string_view message) {
  if (!LogEnabled(level)) return;
  LogState& state = State();
  state.logger->log(SpdlogLevel(level), "{}: {}{}", state.program, Prefix(level), message);
}

}  // namespace hehpa::hil
