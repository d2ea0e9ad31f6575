// SPDX-License-Identifier: Apache-2.0
#include "results_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <iterator>
#include <cstring>

#include "hehpa/campaign/campaign.h"
#include "hehpa/emulator/errors.h"

namespace hehpa::campaign {

using emulator::ConfigError;
using emulator::SetupError;
using json = nlohmann::ordered_json;  // as report.cpp and runner.cpp (one unity translation unit)

void WriteAll(int fd, const std::string& text, const std::string& what) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw emulator::SetupError(what + ": write: " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

// The results file: each line goes out in one write() on an O_APPEND descriptor, so lines never
// interleave; a kill can at worst leave a torn last line, which readers drop and --resume cuts off.

ResultsFile::ResultsFile(const std::string& path) : path_(path) {
  fd_ = open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw emulator::ConfigError("results file '" + path + "': " + std::strerror(errno));
}

ResultsFile::~ResultsFile() {
  if (fd_ >= 0) close(fd_);
}

void ResultsFile::Append(const json& line) {
  const std::string text = line.dump() + "\n";
  const ssize_t n = write(fd_, text.data(), text.size());
  if (n != static_cast<ssize_t>(text.size())) {
    throw emulator::SetupError("results file '" + path_ + "': " + (n < 0 ? std::strerror(errno) : "short write"));
  }
}

std::vector<json> ReadCampaignResults(const std::string& path, bool repair, std::int64_t run_count) {
  std::vector<json> lines;
  const int fd = open(path.c_str(), repair ? O_RDWR | O_CLOEXEC : O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return lines;
    throw emulator::ConfigError("results file '" + path + "': " + std::strerror(errno));
  }
  std::string text;
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      close(fd);
      throw emulator::ConfigError("results file '" + path + "': " + std::strerror(errno));
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  const std::size_t whole = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
  if (repair && whole < text.size() && ftruncate(fd, static_cast<off_t>(whole)) != 0) {
    close(fd);
    throw emulator::SetupError("results file '" + path + "': cutting the torn last line: " + std::strerror(errno));
  }
  close(fd);
  std::size_t start = 0, number = 0;
  while (start < whole) {
    const std::size_t end = text.find('\n', start);
    ++number;
    try {
      json line = json::parse(text.substr(start, end - start));
      if (!line.is_object() || !line.contains("run") || !line["run"].is_number_integer())
        throw json::other_error::create(0, "no run", nullptr);
      lines.push_back(std::move(line));
    } catch (const json::exception&) {
      throw emulator::ConfigError("results file '" + path + "': line " + std::to_string(number) +
                                  " is not a run's result");
    }
    const json verdict = lines.back().value("verdict", json());
    if (!verdict.is_string() || std::none_of(std::begin(kVerdicts), std::end(kVerdicts),
                                             [&](const char* v) { return verdict.get<std::string>() == v; })) {
      throw emulator::ConfigError("results file '" + path + "': line " + std::to_string(number) + " has verdict " +
                                  verdict.dump() + ", not one a run is given");
    }
    const std::int64_t run = lines.back()["run"].get<std::int64_t>();
    if (run_count >= 0 && (run < 0 || run >= run_count)) {
      throw emulator::ConfigError("results file '" + path + "': line " + std::to_string(number) + " is for run " +
                                  std::to_string(run) + ", and the campaign's runs are 0 to " +
                                  std::to_string(run_count - 1));
    }
    start = end + 1;
  }
  return lines;
}

}  // namespace hehpa::campaign
