// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one way input files are opened: parameter files, scenarios, campaign specs and CSV tables. A
// FIFO or a device is refused (it might never end), and so is a file over its kind's size limit, so
// that a wrong path fails at once with a message instead of reading for minutes into gigabytes.

#include <cstdint>
#include <fstream>
#include <string>
#include <string_view>

namespace hehpa::emulator {

/// Parameter files, scenarios and campaign specs: the largest shipped is 30 KB.
inline constexpr std::uintmax_t kMaxSettingsFileBytes = std::uintmax_t{1} << 20;  // 1 MiB
/// CSV tables (profiles, recorded valve inputs, a trace.csv replayed): read a row at a time.
inline constexpr std::uintmax_t kMaxTableFileBytes = std::uintmax_t{1} << 30;  // 1 GiB

/// Opens `path` for reading; `what` names it in errors ("parameter file"). Throws ConfigError for a
/// file that is missing, unreadable, not a regular file or larger than `max_bytes`.
std::ifstream OpenInputFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes);

/// Throws ConfigError naming `origin` and the line when `text` is not UTF-8 text: a NUL byte, another
/// control character than tab, newline and carriage return, or a malformed UTF-8 sequence (YAML and
/// JSON allow none; yaml-cpp takes them, and a name carrying one cannot be written to JSON later).
void CheckUtf8Text(std::string_view text, const std::string& origin);

/// The whole of an input file, checked as OpenInputFile does, and as text by CheckUtf8Text. Throws
/// ConfigError.
std::string ReadInputFile(const std::string& path, const std::string& what,
                          std::uintmax_t max_bytes = kMaxSettingsFileBytes);

}  // namespace hehpa::emulator
