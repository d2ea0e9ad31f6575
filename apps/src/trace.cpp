#include "hehpa/apps/trace.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"

namespace hehpa {
namespace {

using json = nlohmann::ordered_json;

constexpr TraceColumn kColumns[] = {
    {"t", "s", [](const TraceRow& r) { return r.t; }},
    {"x_P", "m", [](const TraceRow& r) { return r.x[kPistonPosition]; }},
    {"v_P", "m/s", [](const TraceRow& r) { return r.x[kPistonVelocity]; }},
    {"x_SV", "m", [](const TraceRow& r) { return r.x[kServoSpoolPosition]; }},
    {"dx_SV", "m/s", [](const TraceRow& r) { return r.x[kServoSpoolVelocity]; }},
    {"p_B", "Pa", [](const TraceRow& r) { return r.x[kBrakeChamberPressure]; }},
    {"p_S", "Pa", [](const TraceRow& r) { return r.x[kSupplyPressure]; }},
    {"x_PC", "m", [](const TraceRow& r) { return r.x[kPressureControlSpoolPosition]; }},
    {"dx_PC", "m/s", [](const TraceRow& r) { return r.x[kPressureControlSpoolVelocity]; }},
    {"a_P", "m/s^2", [](const TraceRow& r) { return r.outputs.a_P; }},
    {"u_s", "V", [](const TraceRow& r) { return r.valves.u_s; }},
    {"u_PC", "V", [](const TraceRow& r) { return r.valves.u_PC; }},
    {"Phi_D", "N", [](const TraceRow& r) { return r.Phi_D; }},
    {"a_T", "m/s^2", [](const TraceRow& r) { return r.reference.a_T; }},
    {"v_T", "m/s", [](const TraceRow& r) { return r.reference.v_T; }},
    {"x_T", "m", [](const TraceRow& r) { return r.reference.x_T; }},
    {"p_BT", "Pa", [](const TraceRow& r) { return r.targets.p_BT; }, true},
    {"dp_BT", "Pa/s", [](const TraceRow& r) { return r.targets.dp_BT; }, true},
    {"chi_SVT", "m", [](const TraceRow& r) { return r.targets.chi_SVT; }, true},
    {"chi_SVT_cmd", "m", [](const TraceRow& r) { return r.targets.chi_SVT_cmd; }, true},
    {"chi_PCT", "m", [](const TraceRow& r) { return r.targets.chi_PCT; }, true},
    {"chi_PCT_cmd", "m", [](const TraceRow& r) { return r.targets.chi_PCT_cmd; }, true},
    {"p_P", "Pa", [](const TraceRow& r) { return r.outputs.p_P; }},
    {"q_A", "m^3/s", [](const TraceRow& r) { return r.outputs.q_A; }},
    {"q_B", "m^3/s", [](const TraceRow& r) { return r.outputs.q_B; }},
    {"q_PC", "m^3/s", [](const TraceRow& r) { return r.outputs.q_PC; }},
    // What the sensors reported (the controller's view; equal to the truth when the sensors are ideal
    // and no sensor fault acts).
    {"a_P_meas", "m/s^2", [](const TraceRow& r) { return r.measurement.a_P; }},
    {"v_P_meas", "m/s", [](const TraceRow& r) { return r.measurement.v_P; }},
    {"x_P_meas", "m", [](const TraceRow& r) { return r.measurement.x_P; }},
    {"p_B_meas", "Pa", [](const TraceRow& r) { return r.measurement.p_B; }},
    {"p_S_meas", "Pa", [](const TraceRow& r) { return r.measurement.p_S; }},
    {"x_SV_meas", "m", [](const TraceRow& r) { return r.measurement.x_SV; }},
    {"x_PC_meas", "m", [](const TraceRow& r) { return r.measurement.x_PC; }},
    // Bit i: the scenario's fault i acts over this step (--scenario; 0 without).
    {"faults", "-", [](const TraceRow& r) { return static_cast<double>(r.faults); }},
};

constexpr std::size_t kFlushBytes = 1 << 16;

// RMS and max |e| of a series, skipping NaN (loops a run does not have).
struct ErrorStats {
  double rms = 0, max_abs = 0;
  std::size_t count = 0;
};
ErrorStats Stats(const std::vector<double>& e) {
  ErrorStats s;
  double sum = 0;
  for (double v : e) {
    if (std::isnan(v)) continue;
    sum += v * v;
    s.max_abs = std::max(s.max_abs, std::abs(v));
    ++s.count;
  }
  if (s.count > 0) s.rms = std::sqrt(sum / static_cast<double>(s.count));
  return s;
}

// The time from `from` until |e| stays within `band`, looking at samples in [from, until). 0 if it
// never leaves the band; nullopt if it is still outside at the last sample looked at.
std::optional<double> TimeToStayWithin(const std::vector<double>& t, const std::vector<double>& e, double band,
                                       double from, double until) {
  std::optional<std::size_t> last_outside;
  std::size_t last_inside_window = t.size();
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < from) continue;
    if (t[k] >= until) break;
    last_inside_window = k;
    if (!(std::abs(e[k]) <= band)) last_outside = k;
  }
  if (last_inside_window == t.size()) return std::nullopt;
  if (!last_outside) return 0.0;
  if (*last_outside == last_inside_window) return std::nullopt;
  return t[*last_outside + 1] - from;
}

json OptionalNumber(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

}  // namespace

std::span<const TraceColumn> TraceColumns() { return kColumns; }

CsvTraceWriter::CsvTraceWriter(const std::string& path, bool controller_internal) : path_(path) {
  for (const TraceColumn& c : kColumns) {
    if (controller_internal || !c.controller_internal) columns_.push_back(&c);
  }
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw ConfigError("cannot create '" + path + "': " + std::strerror(errno));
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
  if (write_failed_ || close_failed) throw SetupError("writing '" + path_ + "' failed: " + std::strerror(errno));
}

void MetricsRecorder::Reserve(std::size_t rows) {
  Series& s = series_;
  for (auto* v : {&s.t, &s.a_error, &s.a_T, &s.v_error, &s.x_error, &s.p_B_error, &s.p_BT, &s.x_SV_error, &s.chi_SVT,
                  &s.p_S, &s.x_PC_error, &s.chi_PCT}) {
    v->reserve(rows);
  }
}

void MetricsRecorder::Append(const TraceRow& r) {
  Series& s = series_;
  s.t.push_back(r.t);
  s.a_error.push_back(r.outputs.a_P - r.reference.a_T);
  s.a_T.push_back(r.reference.a_T);
  s.v_error.push_back(r.x[kPistonVelocity] - r.reference.v_T);
  s.x_error.push_back(r.x[kPistonPosition] - r.reference.x_T);
  s.p_B_error.push_back(r.x[kBrakeChamberPressure] - r.targets.p_BT);
  s.p_BT.push_back(r.targets.p_BT);
  s.x_SV_error.push_back(r.x[kServoSpoolPosition] - r.targets.chi_SVT);
  s.chi_SVT.push_back(r.targets.chi_SVT);
  s.x_PC_error.push_back(r.x[kPressureControlSpoolPosition] - r.targets.chi_PCT);
  s.chi_PCT.push_back(r.targets.chi_PCT);
  s.p_S.push_back(r.x[kSupplyPressure]);
}

json SummarizeRun(const RunDescription& run, const ParameterSet& parameters, const MetricsRecorder& metrics,
                  const SessionResult& result) {
  const auto& s = metrics.series();
  const auto& scenario = parameters.scenario;
  const double M = PlantModel(parameters.plant).MovingMass();
  const double t_last = s.t.empty() ? 0.0 : s.t.back();
  const double t_stop = t_last + run.step_s;  // windows are half-open: [from, until)

  json out;
  out["status"] = result.solver_failed    ? "solver_failure"
                  : result.overrun_halted ? "overrun"
                  : !result.stop_reason.empty() ? "stopped"
                                                : "ok";
  if (!result.stop_reason.empty()) out["stop_reason"] = result.stop_reason;
  if (result.solver_failed) {
    out["failure"] = {{"flag", result.failure.FlagName()},
                      {"t_s", result.failure.t},
                      {"step_size_s", result.failure.last_step_size},
                      {"message", result.failure.message}};
  }
  out["run"] = {{"profile", run.profile},
                {"controller", run.controller},
                {"disturbance", run.disturbance},
                {"duration_s", run.duration_s},
                {"step_us", std::round(run.step_s * 1e9) / 1e3},
                {"rows", result.rows},
                {"parameter_file", run.parameter_file.empty() ? json(nullptr) : json(run.parameter_file)},
                {"overrides", run.overrides}};

  // Settling is looked at before the disturbance: after it, recovery is reported instead.
  const bool disturbed = run.disturbance && scenario.dist_amp != 0 && scenario.dist_t0 < t_stop;
  const double settle_until = disturbed ? scenario.dist_t0 : t_stop;
  std::vector<double> supply_error(s.p_S);
  for (double& p : supply_error) p -= parameters.plant.p_ST;

  json tracking;
  const auto loop = [&](const char* name, const char* unit, const std::vector<double>& error,
                        const std::vector<double>* reference, double fixed_scale) {
    const ErrorStats st = Stats(error);
    json j;
    j["unit"] = unit;
    if (st.count == 0) {
      j["rms"] = nullptr;
      tracking[name] = j;
      return;
    }
    j["rms"] = st.rms;
    j["max_abs"] = st.max_abs;
    double scale = fixed_scale;
    if (reference != nullptr) {
      for (std::size_t k = 0; k < s.t.size() && s.t[k] < settle_until; ++k) {
        scale = std::max(scale, std::abs((*reference)[k]));
      }
    }
    if (scale > 0) {
      const double band = 0.05 * scale;
      j["settling_band"] = band;
      j["settling_time_s"] = OptionalNumber(TimeToStayWithin(s.t, error, band, 0.0, settle_until));
    }
    tracking[name] = j;
  };
  loop("acceleration", "m/s^2", s.a_error, &s.a_T, 0.0);
  loop("velocity", "m/s", s.v_error, nullptr, 0.0);
  loop("position", "m", s.x_error, nullptr, 0.0);
  loop("brake_pressure", "Pa", s.p_B_error, &s.p_BT, 0.0);
  loop("servo_spool", "m", s.x_SV_error, &s.chi_SVT, 0.0);
  loop("supply_pressure", "Pa", supply_error, nullptr, parameters.plant.p_ST);
  loop("pc_spool", "m", s.x_PC_error, &s.chi_PCT, 0.0);
  out["tracking"] = tracking;
  out["settling_window_s"] = {0.0, settle_until};

  if (disturbed) {
    const TrapezoidDisturbance disturbance(scenario);
    const double band = 0.1 * std::abs(scenario.dist_amp) / M;
    out["disturbance"] = {
        {"onset_s", disturbance.onset()},
        {"release_s", disturbance.fall_start()},
        {"band_m_s2", band},
        {"recovery_s", OptionalNumber(TimeToStayWithin(s.t, s.a_error, band, disturbance.onset(),
                                                       std::min(disturbance.fall_start(), t_stop)))},
        {"release_recovery_s",
         OptionalNumber(disturbance.fall_start() < t_stop
                            ? TimeToStayWithin(s.t, s.a_error, band, disturbance.fall_start(), t_stop)
                            : std::nullopt)}};
  } else {
    out["disturbance"] = nullptr;
  }

  const SolverStatistics& st = result.solver;
  out["solver"] = {{"steps", st.steps},
                   {"rhs_evaluations", st.rhs_evaluations},
                   {"jacobian_evaluations", st.jacobian_evaluations},
                   {"linear_solver_setups", st.linear_solver_setups},
                   {"nonlinear_iterations", st.nonlinear_iterations},
                   {"error_test_failures", st.error_test_failures},
                   {"nonlinear_convergence_failures", st.nonlinear_convergence_failures},
                   {"reinitializations", st.reinitializations}};
  out["wall_time_s"] = result.wall_time_s;
  if (result.realtime) {
    const auto percentiles = [](const Percentiles& p) {
      return json{{"p50", p.p50}, {"p99", p.p99}, {"p999", p.p999}, {"max", p.max}};
    };
    const RealtimePacer::Statistics& r = *result.realtime;
    out["realtime"] = {{"steps", r.steps},
                       {"overruns", r.overruns},
                       {"wake_latency_us", percentiles(r.wake_latency_us)},
                       {"execution_us", percentiles(r.execution_us)}};
    if (result.realtime_environment) {
      out["realtime"]["memory_locked"] = result.realtime_environment->memory_locked;
      out["realtime"]["sched_fifo_priority"] = result.realtime_environment->fifo_priority;
      out["realtime"]["notice"] = result.realtime_environment->notice;
    }
  }
  json events = json::array();
  for (const SessionEvent& e : result.events) events.push_back({{"t_s", e.t}, {"step", e.step}, {"what", e.what}});
  out["events"] = events;
  return out;
}

}  // namespace hehpa
