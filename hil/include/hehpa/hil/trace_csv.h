// SPDX-License-Identifier: Apache-2.0
#pragma once
// trace.csv: one row per I/O step, t = 0 included, header cells `name[unit]`, every value in the
// shortest text that reads back as the same double. TraceColumns() is the one definition of the
// file's layout; the sensor readings' columns come from the channel table (emulator/channels.h).

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "hehpa/hil/session.h"
#include "hehpa/hil/trace_file.h"

namespace hehpa::hil {

/// Writes trace.csv as rows arrive; a run that fails midway leaves every row so far on disk.
class CsvTraceWriter final : public TraceFile {
 public:
  /// Writes `<path>.partial` and renames it to `path` on Close(), so a run that is refused or fails to
  /// finish never touches an earlier trace at `path`. Throws ConfigError if the file cannot be
  /// created. Without `controller_internal`, the columns only an in-process controller can fill (its
  /// targets) are left out.
  explicit CsvTraceWriter(const std::string& path, bool controller_internal = true);
  /// The same with the columns given (TraceColumnsFor).
  CsvTraceWriter(const std::string& path, std::vector<const TraceColumn*> columns);
  /// Without Close(): the partial file is removed if it holds no row, else left for a person to read.
  ~CsvTraceWriter() override;
  CsvTraceWriter(const CsvTraceWriter&) = delete;
  CsvTraceWriter& operator=(const CsvTraceWriter&) = delete;
  void Append(const TraceRow& row) override;
  /// Flushes, closes and renames into place; throws SetupError on a write error (disk full).
  void Close();
  void Close(const std::string& /*summary_json*/) override { Close(); }
  const std::string& path() const override { return path_; }

 private:
  void Flush();
  std::vector<const TraceColumn*> columns_;
  std::string path_, partial_path_;
  std::FILE* file_ = nullptr;
  bool has_rows_ = false;
  std::string buffer_;
  bool write_failed_ = false;
};

}  // namespace hehpa::hil
