// SPDX-License-Identifier: Apache-2.0
#pragma once
// Small output files (summary.json, reports, results of a replay): written whole under a temporary
// name, checked through close and fsync, then renamed over the target, so a reader never sees a torn
// file. And the lock that keeps two runs or campaigns out of one output directory.

#include <filesystem>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace hehpa::hil {

/// Throws emulator::SetupError naming the file and the error (a full disk, a missing directory). A
/// target that exists and is not a regular file (/dev/stdout, a FIFO) is written in place, unrenamed.
void WriteTextFile(const std::filesystem::path& path, const std::string& text);
/// Renames a file written whole under `partial` (trace.csv.partial) to `path`. Throws
/// emulator::SetupError naming both and the error.
void RenameIntoPlace(const std::string& partial, const std::string& path);
/// The build that writes an output: {"name", "version", "commit", "build_type"} (emulator/build_info.h),
/// in every summary.json, results line, campaign.json and report.json.
nlohmann::ordered_json ToolJson();
/// value.dump(1) and a newline.
void WriteJsonFile(const std::filesystem::path& path, const nlohmann::ordered_json& value);
/// Throws emulator::ConfigError for a file that cannot be read or is not JSON.
nlohmann::ordered_json ReadJsonFile(const std::filesystem::path& path);

/// An exclusive lock on an output directory for the object's life: a POSIX record lock (fcntl) on
/// `<dir>/.hehpa.lock`, which also holds the holder's pid. The kernel drops it when the holder exits,
/// however it exits; processes it forks or runs do not hold it.
class DirectoryLock {
 public:
  /// Creates the directory if need be. Throws emulator::ConfigError (exit 2) naming the directory and
  /// the holder's pid when another process holds it, `what` saying who asks ("sim --out").
  DirectoryLock(const std::filesystem::path& dir, const std::string& what);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace hehpa::hil
