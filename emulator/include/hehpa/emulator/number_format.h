// SPDX-License-Identifier: Apache-2.0
#pragma once
// Shortest text that reads back as the same double (std::to_chars): used in error messages, traces
// and reports, so a value quoted anywhere is the value computed. And its reading back, for parameter,
// scenario and campaign files.

#include <charconv>
#include <optional>
#include <string>
#include <string_view>

namespace hehpa::emulator {

inline std::string FormatNumber(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

/// The whole of `text` (surrounding spaces and a leading '+' allowed) as a double, or nothing.
/// "inf", "-inf" and "nan" read as themselves: callers that need finite values check.
inline std::optional<double> ParseNumber(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

}  // namespace hehpa::emulator
