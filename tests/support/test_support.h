// SPDX-License-Identifier: Apache-2.0
#pragma once
// Helpers shared by the tests: temporary directories, running hehpa-emu as a process, reading traces.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace hehpa {
namespace emulator {}
namespace io_bridge {}
namespace fault_injection {}
namespace controller_ref {}
namespace profiles {}
namespace hil {}
namespace campaign {}
// The tests name each module's types unqualified: they read as the facts they check.
using namespace emulator;         // NOLINT(google-build-using-namespace)
using namespace io_bridge;        // NOLINT(google-build-using-namespace)
using namespace fault_injection;  // NOLINT(google-build-using-namespace)
using namespace controller_ref;   // NOLINT(google-build-using-namespace)
using namespace profiles;         // NOLINT(google-build-using-namespace)
using namespace hil;              // NOLINT(google-build-using-namespace)
using namespace campaign;         // NOLINT(google-build-using-namespace)
}  // namespace hehpa

namespace hehpa::testing {

/// A fresh directory under the system temp dir, removed with the object.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

struct ProcessResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs the built hehpa-emu with `args` (no shell) and captures its output.
ProcessResult RunHehpaEmu(const std::vector<std::string>& args);

/// A program started in the background (no shell); Wait() returns its exit status and output. Killed
/// if still running when destroyed.
class BackgroundProcess {
 public:
  BackgroundProcess(const std::string& program, const std::vector<std::string>& args);
  ~BackgroundProcess();
  BackgroundProcess(const BackgroundProcess&) = delete;
  BackgroundProcess& operator=(const BackgroundProcess&) = delete;
  ProcessResult Wait();
  int pid() const { return pid_; }

 private:
  TempDir capture_;
  int pid_ = -1;
};

/// The whole file as a string ("" if it cannot be read).
std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& text);

/// A trace.csv as columns keyed by name without the unit ("x_P"), in row order.
struct Trace {
  std::vector<std::string> header;  ///< the cells as written, "x_P[m]"
  std::map<std::string, std::vector<double>> columns;
  std::size_t rows() const { return columns.empty() ? 0 : columns.begin()->second.size(); }
  const std::vector<double>& operator[](const std::string& name) const { return columns.at(name); }
};
Trace ReadTrace(const std::string& path);

/// A file of the source tree, by its path from the root.
std::string SourcePath(const std::string& relative);

/// Every column of the CSV at `actual_path` has, in the CSV at `expected_path`, a column of the same
/// name with the same cells, as text; `rows` data rows each, and at least `min_columns` compared.
::testing::AssertionResult SameCommonColumns(const std::string& expected_path, const std::string& actual_path,
                                             std::size_t rows, std::size_t min_columns);

}  // namespace hehpa::testing
