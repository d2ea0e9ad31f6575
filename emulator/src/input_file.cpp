// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/input_file.h"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "hehpa/emulator/errors.h"

namespace hehpa::emulator {

std::ifstream OpenInputFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  const std::string name = what + " '" + path + "'";
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (error) throw ConfigError(name + ": cannot open: " + error.message());
  if (!std::filesystem::is_regular_file(status)) throw ConfigError(name + ": not a regular file");
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) throw ConfigError(name + ": cannot open: " + error.message());
  if (size > max_bytes) {
    throw ConfigError(name + ": " + std::to_string(size) + " bytes; a " + what + " may hold at most " +
                      std::to_string(max_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(name + ": cannot open: " + std::strerror(errno));
  return in;
}

std::string ReadInputFile(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  std::ifstream in = OpenInputFile(path, what, max_bytes);
  std::string text;
  char buffer[1 << 16];
  // Bounded while reading too: the file may grow after its size was looked at.
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    text.append(buffer, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      throw ConfigError(what + " '" + path + "': grew past " + std::to_string(max_bytes) + " bytes while read");
    }
  }
  if (in.bad()) throw ConfigError(what + " '" + path + "': cannot read: " + std::strerror(errno));
  return text;
}

}  // namespace hehpa::emulator
