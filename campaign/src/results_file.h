// SPDX-License-Identifier: Apache-2.0
#pragma once
// The results file of a campaign: each line goes out in one write() on an O_APPEND descriptor, so
// lines never interleave; a kill can at worst leave a torn last line, which readers drop and
// --resume cuts off.

#include <string>

#include <nlohmann/json.hpp>

namespace hehpa::campaign {

/// Every verdict a results line may carry (README: Campaigns).
inline constexpr const char* kVerdicts[] = {
    "pass", "fail", "invalid", "crashed", "killed", "timeout", "controller_crashed", "controller_timeout"};

class ResultsFile {
 public:
  /// Throws ConfigError if the file cannot be opened.
  explicit ResultsFile(const std::string& path);
  ~ResultsFile();
  ResultsFile(const ResultsFile&) = delete;
  ResultsFile& operator=(const ResultsFile&) = delete;
  /// One whole line; throws SetupError on a failed or short write.
  void Append(const nlohmann::ordered_json& line);

 private:
  std::string path_;
  int fd_ = -1;
};

/// Writes all of `text` to `fd`, through EINTR and short writes; throws SetupError naming `what`.
void WriteAll(int fd, const std::string& text, const std::string& what);

}  // namespace hehpa::campaign
