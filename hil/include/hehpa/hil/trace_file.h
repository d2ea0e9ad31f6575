// SPDX-License-Identifier: Apache-2.0
#pragma once
// A run's trace as a file, in one of the formats `--trace-format` names: csv (trace.csv, always
// built in), hdf5 (trace.h5, registered by the programs linked with HDF5: hehpa-emu-dds, which
// hehpa-emu hands such runs to). Every format holds the columns of TraceColumns() with the same
// values, row for row; `--trace-every N` keeps every N-th I/O step and every step where a fault
// starts or ends (DecimatingTraceSink).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <span>

#include "hehpa/hil/session.h"

namespace hehpa::hil {

struct TraceColumn {
  std::string name;
  const char* unit;
  std::string description;  ///< what the column holds (HDF5: the dataset's `description`; MAT: `descriptions`)
  double (*value)(const TraceRow&);
  bool controller_internal = false;  ///< a target inside the controller: unknown to a plant on the bus
};

/// The columns of every trace, in order (their one definition: hil/src/trace_csv.cpp).
std::span<const TraceColumn> TraceColumns();
/// What a channel's reading is: the description of its `<name>_meas` column and of the live view's
/// /sensors field.
std::string ReadingDescription(const emulator::SensorChannel& channel);

/// A trace being written: rows as they come, then Close().
class TraceFile : public TraceSink {
 public:
  /// Writes what is left, records `summary_json` where the format keeps metadata (HDF5: an attribute;
  /// CSV: nowhere, summary.json has it), and renames the file into place. Throws SetupError.
  virtual void Close(const std::string& summary_json) = 0;
  /// The file's path once closed ("DIR/trace.csv").
  virtual const std::string& path() const = 0;
};

/// What a format's writer is given besides the directory.
struct TraceFileSetup {
  std::vector<const TraceColumn*> columns;  ///< in order
  std::string metadata_json;                ///< {"tool", "parameters", "run"}: stored where the format can
  double flush_interval_s = 1;              ///< a kill leaves every row flushed this long ago
};

using TraceFileFactory = std::function<std::unique_ptr<TraceFile>(const std::string& dir, const TraceFileSetup&)>;

/// The trace's file name in the run's folder for `format`: trace.csv, trace.h5, trace.mat.
std::string TraceFileName(const std::string& format);

/// Makes `format` available (the HDF5 writer's library calls it from its Register function).
void RegisterTraceFormat(const std::string& format, TraceFileFactory factory);
/// Whether `format` can be written by this program ("csv" always).
bool TraceFormatAvailable(const std::string& format);
/// The trace file of `format` in `dir` (trace.csv, trace.h5). Throws ConfigError for a format this
/// program cannot write, or a file that cannot be created.
std::unique_ptr<TraceFile> OpenTraceFile(const std::string& format, const std::string& dir,
                                         const TraceFileSetup& setup);
/// The columns a trace holds (the controller's internal targets only where `controller_internal`).
std::vector<const TraceColumn*> TraceColumnsFor(bool controller_internal);

/// Passes every `every`-th row (t = 0 included) to `next`, and each row whose active faults differ
/// from the row before: a decimated trace still shows when each fault began and ended.
class DecimatingTraceSink final : public TraceSink {
 public:
  DecimatingTraceSink(TraceSink& next, std::int64_t every) : next_(next), every_(every) {}
  void Append(const TraceRow& row) override {
    const bool edge = index_ > 0 && row.faults != last_faults_;
    if (index_ % every_ == 0 || edge) next_.Append(row);
    last_faults_ = row.faults;
    ++index_;
  }

 private:
  TraceSink& next_;
  std::int64_t every_;
  std::int64_t index_ = 0;
  std::uint64_t last_faults_ = 0;
};

}  // namespace hehpa::hil
