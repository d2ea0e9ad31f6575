// SPDX-License-Identifier: Apache-2.0
#pragma once
// The programs' one logger. Messages go to standard error as "PROGRAM: message" (warnings
// "PROGRAM: warning: message", debug "PROGRAM: debug: message"), filtered by level: -q shows
// warnings and errors only, -v adds debug. With timestamps on (real-time runs; a campaign whose
// standard error is not a terminal: a Slurm or CI log) each line starts with the UTC time,
// "2026-12-18T12:00:00.123Z ". Spdlog (Debian's libspdlog-dev) writes them; this facade keeps its
// headers out of every other translation unit.

#include <string>
#include <string_view>

namespace hehpa::hil {

enum class LogLevel { kError, kWarning, kInfo, kDebug };

/// The program named in front of each line, and the level shown (kInfo unless -q or -v).
void ConfigureLog(const std::string& program, LogLevel level);
/// Timestamps in front of each line from now on.
void SetLogTimestamps(bool on);
/// Whether a message of `level` is shown (build a costly message only then).
bool LogEnabled(LogLevel level);
/// The program's name as ConfigureLog set it ("hehpa-emu" before).
const std::string& LogProgram();

void Log(LogLevel level, std::string_view message);
inline void LogError(std::string_view message) { Log(LogLevel::kError, message); }
inline void LogWarning(std::string_view message) { Log(LogLevel::kWarning, message); }
inline void LogInfo(std::string_view message) { Log(LogLevel::kInfo, message); }
inline void LogDebug(std::string_view message) { Log(LogLevel::kDebug, message); }

}  // namespace hehpa::hil
