// SPDX-License-Identifier: Apache-2.0
#include "test_support.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

namespace hehpa::testing {

TempDir::TempDir() {
  std::random_device random;
  path_ = std::filesystem::temp_directory_path() /
          ("hehpa-test-" + std::to_string(random()) + "-" + std::to_string(getpid()));
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

BackgroundProcess::BackgroundProcess(const std::string& program, const std::vector<std::string>& args) {
  const std::string out_path = capture_ / "stdout", err_path = capture_ / "stderr";
  std::vector<std::string> argv_storage = {program};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(argv_storage.size() + 1);
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error != 0) throw std::runtime_error("cannot start " + program);
  pid_ = pid;
}

BackgroundProcess::~BackgroundProcess() {
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
}

ProcessResult BackgroundProcess::Wait() {
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
  ProcessResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.out = ReadFile(capture_ / "stdout");
  result.err = ReadFile(capture_ / "stderr");
  return result;
}

ProcessResult RunHehpaEmu(const std::vector<std::string>& args) {
  return BackgroundProcess(HEHPA_EMU_PATH, args).Wait();
}

Trace ReadTrace(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  Trace trace;
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) {
    trace.header.push_back(cell);
    names.push_back(cell.substr(0, cell.find('[')));
    trace.columns[names.back()];
  }
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::size_t c = 0;
    for (std::string cell; std::getline(row, cell, ','); ++c) {
      // strtod, not stod: stod throws on subnormal values (ERANGE), which a decaying state can reach.
      char* end = nullptr;
      const double value = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) throw std::invalid_argument("trace " + path + ": '" + cell + "' is no number");
      trace.columns[names.at(c)].push_back(value);
    }
  }
  return trace;
}

std::string SourcePath(const std::string& relative) { return std::string(HEHPA_SOURCE_DIR) + "/" + relative; }

::testing::AssertionResult SameCommonColumns(const std::string& expected_path, const std::string& actual_path,
                                             std::size_t rows, std::size_t min_columns) {
  const auto split = [](const std::string& text) {
    std::vector<std::vector<std::string>> cells;
    std::stringstream in(text);
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> row;
      std::stringstream l(line);
      for (std::string c; std::getline(l, c, ',');) row.push_back(c);
      cells.push_back(row);
    }
    return cells;
  };
  const auto expected = split(ReadFile(expected_path)), actual = split(ReadFile(actual_path));
  if (expected.size() != rows + 1 || actual.size() != rows + 1) {
    return ::testing::AssertionFailure() << "rows: expected " << rows << ", " << expected_path << " has "
                                         << static_cast<long>(expected.size()) - 1 << ", " << actual_path << " has "
                                         << static_cast<long>(actual.size()) - 1;
  }
  std::size_t compared = 0;
  for (std::size_t a = 0; a < actual[0].size(); ++a) {
    const auto e = std::find(expected[0].begin(), expected[0].end(), actual[0][a]);
    if (e == expected[0].end())
      return ::testing::AssertionFailure() << "column " << actual[0][a] << " only in " << actual_path;
    const auto c = static_cast<std::size_t>(e - expected[0].begin());
    for (std::size_t r = 1; r < actual.size(); ++r) {
      if (actual[r].at(a) != expected[r].at(c)) {
        return ::testing::AssertionFailure()
               << actual[0][a] << " differs at row " << r << ": " << actual[r][a] << " against " << expected[r][c];
      }
    }
    ++compared;
  }
  if (compared < min_columns) return ::testing::AssertionFailure() << "only " << compared << " columns in common";
  return ::testing::AssertionSuccess();
}

}  // namespace hehpa::testing
