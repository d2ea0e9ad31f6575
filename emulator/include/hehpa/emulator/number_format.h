#pragma once
// Shortest text that reads back as the same double (std::to_chars): used in error messages, traces
// and reports, so a value quoted anywhere is the value computed.

#include <charconv>
#include <string>

namespace hehpa {

inline std::string FormatNumber(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

}  // namespace hehpa
