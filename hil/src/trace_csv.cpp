// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/trace_csv.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/hil/output_files.h"

namespace hehpa::hil {
namespace {

using json = nlohmann::ordered_json;

// A column named as a sensor channel (the true state it measures) takes the channel table's
// description: "" here.
const TraceColumn kStateAndInputColumns[] = {
    {"t", "s", "time since the run's start", [](const TraceRow& r) { return r.t; }},
    {"x_P", "m", "", [](const TraceRow& r) { return r.x[emulator::kPistonPosition]; }},
    {"v_P", "m/s", "", [](const TraceRow& r) { return r.x[emulator::kPistonVelocity]; }},
    {"x_SV", "m", "", [](const TraceRow& r) { return r.x[emulator::kServoSpoolPosition]; }},
    {"dx_SV", "m/s", "", [](const TraceRow& r) { return r.x[emulator::kServoSpoolVelocity]; }},
    {"p_B", "Pa", "", [](const TraceRow& r) { return r.x[emulator::kBrakeChamberPressure]; }},
    {"p_S", "Pa", "", [](const TraceRow& r) { return r.x[emulator::kSupplyPressure]; }},
    {"x_PC", "m", "", [](const TraceRow& r) { return r.x[emulator::kPressureControlSpoolPosition]; }},
    {"dx_PC", "m/s", "", [](const TraceRow& r) { return r.x[emulator::kPressureControlSpoolVelocity]; }},
    {"a_P", "m/s^2", "", [](const TraceRow& r) { return r.outputs.a_P; }},
    {"u_s", "V", "servo valve voltage (the controller's command, as the plant applies it)",
     [](const TraceRow& r) { return r.valves.u_s; }},
    {"u_PC", "V", "pressure-control valve voltage (the controller's command, as the plant applies it)",
     [](const TraceRow& r) { return r.valves.u_PC; }},
    {"Phi_D", "N", "disturbance force on the piston (the scenario's pulses)",
     [](const TraceRow& r) { return r.Phi_D; }},
    {"a_T", "m/s^2", "target acceleration", [](const TraceRow& r) { return r.reference.a_T; }},
    {"v_T", "m/s", "target velocity", [](const TraceRow& r) { return r.reference.v_T; }},
    {"x_T", "m", "target position", [](const TraceRow& r) { return r.reference.x_T; }},
    {"p_BT", "Pa", "brake chamber pressure reference the brake loop tracks (reference controller)",
     [](const TraceRow& r) { return r.targets.p_BT; }, true},
    {"dp_BT", "Pa/s", "rate of p_BT, from the command filter (reference controller)",
     [](const TraceRow& r) { return r.targets.dp_BT; }, true},
    {"chi_SVT", "m", "servo spool reference its loop tracks, after the command filter (reference controller)",
     [](const TraceRow& r) { return r.targets.chi_SVT; }, true},
    {"chi_SVT_cmd", "m", "servo spool setpoint, the brake loop's output before the filter (reference controller)",
     [](const TraceRow& r) { return r.targets.chi_SVT_cmd; }, true},
    {"chi_PCT", "m",
     "pressure-control spool reference its loop tracks, after the command filter (reference controller)",
     [](const TraceRow& r) { return r.targets.chi_PCT; }, true},
    {"chi_PCT_cmd", "m",
     "pressure-control spool setpoint, the supply loop's output before the filter (reference controller)",
     [](const TraceRow& r) { return r.targets.chi_PCT_cmd; }, true},
    {"p_P", "Pa", "pressure at the servo valve P port", [](const TraceRow& r) { return r.outputs.p_P; }},
    {"q_A", "m^3/s", "servo valve flow P -> B (fills the brake chamber)",
     [](const TraceRow& r) { return r.outputs.q_A; }},
    {"q_B", "m^3/s", "servo valve flow B -> T (drains the brake chamber)",
     [](const TraceRow& r) { return r.outputs.q_B; }},
    {"q_PC", "m^3/s", "pressure-control valve flow S -> tank", [](const TraceRow& r) { return r.outputs.q_PC; }},
};

// The reading of sensor channel I (the controller's view; equal to the truth when the sensors are
// ideal and no sensor fault acts).
template <std::size_t I>
double Reading(const TraceRow& r) {
  return r.measurement.*emulator::kSensorChannels[I].field;
}
template <std::size_t... I>
constexpr std::array<double (*)(const TraceRow&), sizeof...(I)> Readings(std::index_sequence<I...>) {
  return {&Reading<I>...};
}

// Every channel's reading, but the two spool velocities (the layout of trace.csv since version 0.1).
bool InTrace(const emulator::SensorChannel& channel) {
  return std::string_view(channel.name) != "dx_SV" && std::string_view(channel.name) != "dx_PC";
}

const std::vector<TraceColumn>& Columns() {
  static const std::vector<TraceColumn> columns = [] {
    std::vector<TraceColumn> out(std::begin(kStateAndInputColumns), std::end(kStateAndInputColumns));
    for (TraceColumn& c : out) {
      if (c.description.empty()) {
        c.description =
            emulator::kSensorChannels[static_cast<std::size_t>(emulator::SensorChannelIndex(c.name))].description;
      }
    }
    const auto readings = Readings(std::make_index_sequence<emulator::kSensorChannelCount>());
    for (std::size_t i = 0; i < emulator::kSensorChannelCount; ++i) {
      const emulator::SensorChannel& channel = emulator::kSensorChannels[i];
      if (InTrace(channel))
        out.push_back({std::string(channel.name) + "_meas", channel.unit, ReadingDescription(channel), readings[i]});
    }
    // Bit i: the scenario's fault i acts over this step (--scenario; 0 without).
    out.push_back({"faults", "-", "bit i set: the scenario's fault i acts over this step",
                   [](const TraceRow& r) { return static_cast<double>(r.faults); }});
    return out;
  }();
  return columns;
}

constexpr std::size_t kFlushBytes = 1 << 16;

}  // namespace

std::span<const TraceColumn> TraceColumns() { return Columns(); }

std::string ReadingDescription(const emulator::SensorChannel& channel) {
  return std::string(channel.description) + ", as the controller reads it (sensor model and faults)";
}

std::vector<const TraceColumn*> TraceColumnsFor(bool controller_internal) {
  std::vector<const TraceColumn*> columns;
  for (const TraceColumn& c : Columns()) {
    if (controller_internal || !c.controller_internal) columns.push_back(&c);
  }
  return columns;
}

namespace {

std::map<std::string, TraceFileFactory>& Formats() {
  static std::map<std::string, TraceFileFactory> formats;
  return formats;
}

}  // namespace

std::string TraceFileName(const std::string& format) {
  return format == "hdf5" ? "trace.h5" : format == "mat" ? "trace.mat" : "trace." + format;
}

void RegisterTraceFormat(const std::string& format, TraceFileFactory factory) {
  Formats()[format] = std::move(factory);
}

bool TraceFormatAvailable(const std::string& format) { return format == "csv" || Formats().contains(format); }

std::unique_ptr<TraceFile> OpenTraceFile(const std::string& format, const std::string& dir,
                                         const TraceFileSetup& setup) {
  if (format == "csv") {
    return std::make_unique<CsvTraceWriter>(dir + "/" + TraceFileName("csv"), setup.columns);
  }
  const auto it = Formats().find(format);
  if (it == Formats().end()) {
    throw emulator::ConfigError("--trace-format " + format + ": this program cannot write it (hehpa-emu-dds can)");
  }
  return it->second(dir, setup);
}

CsvTraceWriter::CsvTraceWriter(const std::string& path, bool controller_internal)
    : CsvTraceWriter(path, TraceColumnsFor(controller_internal)) {}

CsvTraceWriter::CsvTraceWriter(const std::string& path, std::vector<const TraceColumn*> columns)
    : columns_(std::move(columns)), path_(path), partial_path_(path + ".partial") {
  file_ = std::fopen(partial_path_.c_str(), "wb");
  if (file_ == nullptr) throw emulator::ConfigError("cannot create '" + partial_path_ + "': " + std::strerror(errno));
  buffer_.reserve(kFlushBytes + 4096);
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) buffer_ += ',';
    buffer_ += columns_[c]->name;
    buffer_ += '[';
    buffer_ += columns_[c]->unit;
    buffer_ += ']';
  }
  buffer_ += '\n';
}

CsvTraceWriter::~CsvTraceWriter() {
  if (file_ != nullptr) {
    Flush();
    std::fclose(file_);
    if (!has_rows_) std::remove(partial_path_.c_str());
  }
}

void CsvTraceWriter::Append(const TraceRow& row) {
  char cell[32];
  for (std::size_t c = 0; c < columns_.size(); ++c) {
    if (c > 0) buffer_ += ',';
    const auto result = std::to_chars(cell, cell + sizeof cell, columns_[c]->value(row));
    buffer_.append(cell, result.ptr);
  }
  buffer_ += '\n';
  has_rows_ = true;
  if (buffer_.size() >= kFlushBytes) Flush();
}

void CsvTraceWriter::Flush() {
  if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    write_failed_ = true;
  }
  buffer_.clear();
}

void CsvTraceWriter::Close() {
  if (file_ == nullptr) return;
  Flush();
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (write_failed_ || close_failed) {
    throw emulator::SetupError("writing '" + partial_path_ + "' failed: " + std::strerror(errno));
  }
  RenameIntoPlace(partial_path_, path_);
}

}  // namespace hehpa::hil
