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

void CheckUtf8Text(std::string_view text, const std::string& origin) {
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size();) {
    const auto byte = static_cast<unsigned char>(text[i]);
    if (byte < 0x80) {
      if (byte < 0x20 && byte != '\t' && byte != '\n' && byte != '\r') {
        throw ConfigError(origin + " (line " + std::to_string(line) + "): control character " + std::to_string(byte) +
                          " in the text (a binary file?)");
      }
      if (byte == 0x7f) throw ConfigError(origin + " (line " + std::to_string(line) + "): control character 127");
      line += byte == '\n' ? 1 : 0;
      ++i;
      continue;
    }
    // The length of the sequence from its lead byte, and the range of its first continuation byte
    // (which rules out overlong forms, surrogates and code points above U+10FFFF).
    std::size_t length = 0;
    unsigned char lo = 0x80, hi = 0xbf;
    if (byte >= 0xc2 && byte <= 0xdf) {
      length = 2;
    } else if (byte >= 0xe0 && byte <= 0xef) {
      length = 3;
      if (byte == 0xe0) lo = 0xa0;
      if (byte == 0xed) hi = 0x9f;
    } else if (byte >= 0xf0 && byte <= 0xf4) {
      length = 4;
      if (byte == 0xf0) lo = 0x90;
      if (byte == 0xf4) hi = 0x8f;
    }
    bool valid = length > 0 && i + length <= text.size();
    for (std::size_t k = 1; valid && k < length; ++k) {
      const auto next = static_cast<unsigned char>(text[i + k]);
      valid = k == 1 ? next >= lo && next <= hi : next >= 0x80 && next <= 0xbf;
    }
    if (!valid) {
      throw ConfigError(origin + " (line " + std::to_string(line) + "): not UTF-8 text (byte " + std::to_string(byte) +
                        " at offset " + std::to_string(i) + ")");
    }
    i += length;
  }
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
  CheckUtf8Text(text, what + " '" + path + "'");
  return text;
}

}  // namespace hehpa::emulator
