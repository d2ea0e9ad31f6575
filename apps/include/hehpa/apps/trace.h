#pragma once
// trace.csv: one row per I/O step, t = 0 included, header cells `name[unit]`, every value in the
// shortest text that reads back as the same double. The column table below is the one definition
// of the file's layout.

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/apps/session.h"

namespace hehpa {

struct TraceColumn {
  const char* name;
  const char* unit;
  double (*value)(const TraceRow&);
  bool controller_internal = false;  ///< a target inside the controller: unknown to a plant on the bus
};

/// The columns of trace.csv, in order.
std::span<const TraceColumn> TraceColumns();

/// Writes trace.csv as rows arrive; a run that fails midway leaves every row so far on disk.
class CsvTraceWriter final : public TraceSink {
 public:
  /// Throws ConfigError if the file cannot be created. Without `controller_internal`, the columns
  /// only an in-process controller can fill (its targets) are left out.
  explicit CsvTraceWriter(const std::string& path, bool controller_internal = true);
  ~CsvTraceWriter() override;
  CsvTraceWriter(const CsvTraceWriter&) = delete;
  CsvTraceWriter& operator=(const CsvTraceWriter&) = delete;
  void Append(const TraceRow& row) override;
  /// Flushes and closes; throws SetupError on a write error (disk full).
  void Close();

 private:
  void Flush();
  std::vector<const TraceColumn*> columns_;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buffer_;
  bool write_failed_ = false;
};

/// What summary.json reports needs of each row, kept in memory.
class MetricsRecorder final : public TraceSink {
 public:
  /// Room for `rows`, so a long real-time run never reallocates (and copies) inside its loop.
  void Reserve(std::size_t rows);
  void Append(const TraceRow& row) override;

  struct Series {
    std::vector<double> t, a_error, a_T, v_error, x_error, p_B_error, p_BT, x_SV_error, chi_SVT, p_S,
        x_PC_error, chi_PCT;
  };
  const Series& series() const { return series_; }

 private:
  Series series_;
};

/// Everything summary.json needs besides the recorded series.
struct RunDescription {
  std::string profile;
  std::string controller;  ///< "ftsmc", "smc" or "none"
  bool disturbance = true;
  double duration_s = 0;
  double step_s = 0;
  std::string parameter_file;          ///< empty: the reference set
  std::vector<std::string> overrides;  ///< --set arguments
};

/// summary.json: run description, tracking errors and settling times, disturbance recovery, solver
/// statistics and wall time (status "ok" or "solver_failure" with the failure's flag, time and step;
/// "overrun" when a real-time run halted at a missed deadline, "stopped" when the driver ended it),
/// real-time statistics and the run's events.
nlohmann::ordered_json SummarizeRun(const RunDescription& run, const ParameterSet& parameters,
                                    const MetricsRecorder& metrics, const SessionResult& result);

}  // namespace hehpa
