// SPDX-License-Identifier: Apache-2.0
#pragma once
// Small output files (summary.json, reports, results of a replay): written whole under a temporary
// name, checked through close, then renamed over the target, so a reader never sees a torn file.

#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace hehpa::hil {

/// Throws emulator::SetupError naming the file and the error (a full disk, a missing directory).
void WriteTextFile(const std::filesystem::path& path, const std::string& text);
/// value.dump(1) and a newline.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::ordered_json& value);
/// Throws emulator::ConfigError for a file that cannot be read or is not JSON.
nlohmann::ordered_json ReadJsonFile(const std::filesystem::path& path);

}  // namespace hehpa::hil
