// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/output_files.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"

namespace hehpa::hil {

void WriteTextFile(const std::filesystem::path& path, const std::string& text) {
  const std::string temporary = path.string() + ".tmp." + std::to_string(getpid());
  const auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    throw emulator::SetupError("writing '" + path.string() + "' failed: " + what + ": " + reason);
  };
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) fail("create");
  const bool written = std::fwrite(text.data(), 1, text.size(), file) == text.size() && std::fflush(file) == 0;
  const int saved = errno;
  if (std::fclose(file) != 0 || !written) {
    if (!written) errno = saved;
    fail("write");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) fail("rename");
}

void WriteJsonFile(const std::filesystem::path& path, const nlohmann::ordered_json& value) {
  WriteTextFile(path, value.dump(1) + "\n");
}

nlohmann::ordered_json ReadJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw emulator::ConfigError("'" + path.string() + "': cannot be read: " + std::strerror(errno));
  try {
    return nlohmann::ordered_json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw emulator::ConfigError("'" + path.string() + "': not valid JSON: " + e.what());
  }
}

}  // namespace hehpa::hil
