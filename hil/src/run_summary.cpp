// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/run_summary.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/plant_model.h"
#include "hehpa/hil/output_files.h"

namespace hehpa::hil {
namespace {

using json = nlohmann::ordered_json;

json OptionalNumber(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

}  // namespace

const LoopFigures* RunFigures::Loop(std::string_view name) const {
  for (const LoopFigures& l : tracking) {
    if (name == l.name) return &l;
  }
  return nullptr;
}

std::string RunStatus(const SessionResult& result) {
  return result.solver_failed          ? "solver_failure"
         : result.overrun_halted       ? "overrun"
         : result.interrupted_by != 0  ? "interrupted"
         : !result.stop_reason.empty() ? "stopped"
                                       : "ok";
}

RunFigures ComputeRunFigures(const MetricsRecorder& metrics) {
  const MetricsPlan& plan = metrics.plan();
  const double t_last = metrics.rows() == 0 ? 0.0 : metrics.last_t();
  const double t_stop = t_last + plan.step_s;  // windows are half-open: [from, until)
  RunFigures figures;
  // Settling is looked at before the disturbance: after it, recovery is reported instead.
  const bool disturbed = plan.disturbance && plan.disturbance->onset_s < t_stop;
  figures.settle_until_s = disturbed ? plan.settle_until_s : t_stop;

  const auto loop = [&](const char* name, const char* unit, MetricsRecorder::Loop which) {
    const LoopAccumulator& accumulated = metrics.loop(which);
    LoopFigures l;
    l.name = name;
    l.unit = unit;
    const ErrorStats st = accumulated.error.Stats();
    if (st.count > 0) {
      l.error = st;
      if (accumulated.fixed) {
        l.settling_band = 0.05 * plan.p_ST;
        l.settling_time_s = accumulated.fixed->Result();
      } else if (accumulated.records && accumulated.reference_scale > 0) {
        l.settling_band = 0.05 * accumulated.reference_scale;
        l.settling_time_s = accumulated.records->TimeToStayWithin(*l.settling_band);
      }
    }
    figures.tracking.push_back(l);
  };
  loop("acceleration", "m/s^2", MetricsRecorder::kAcceleration);
  loop("velocity", "m/s", MetricsRecorder::kVelocity);
  loop("position", "m", MetricsRecorder::kPosition);
  loop("brake_pressure", "Pa", MetricsRecorder::kBrakePressure);
  loop("servo_spool", "m", MetricsRecorder::kServoSpool);
  loop("supply_pressure", "Pa", MetricsRecorder::kSupplyPressure);
  loop("pc_spool", "m", MetricsRecorder::kPcSpool);

  if (disturbed) {
    DisturbanceFigures d;
    d.onset_s = plan.disturbance->onset_s;
    d.release_s = plan.disturbance->release_s;
    d.band_m_s2 = plan.disturbance->band_m_s2;
    d.recovery_s = metrics.recovery()->Result();
    if (d.release_s < t_stop) d.release_recovery_s = metrics.release_recovery()->Result();
    figures.disturbance = d;
  }
  return figures;
}

json SummarizeRun(const RunDescription& run, const MetricsRecorder& metrics, const SessionResult& result) {
  return SummarizeRun(run, ComputeRunFigures(metrics), result);
}

json SummarizeRun(const RunDescription& run, const RunFigures& figures, const SessionResult& result) {
  json out;
  out["tool"] = ToolJson();
  out["status"] = RunStatus(result);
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
                {"step_us", static_cast<double>(run.step_ns) / 1e3},
                {"io_us", static_cast<double>(run.io_ns > 0 ? run.io_ns : run.step_ns) / 1e3},
                {"valve_electronics", run.valve_electronics},
                {"rows", result.rows},
                {"parameter_file", run.parameter_file.empty() ? json(nullptr) : json(run.parameter_file)},
                {"overrides", run.overrides}};
  json tracking;
  for (const LoopFigures& l : figures.tracking) {
    json j;
    j["unit"] = l.unit;
    if (!l.error) {
      j["rms"] = nullptr;
    } else {
      j["rms"] = l.error->rms;
      j["max_abs"] = l.error->max_abs;
      if (l.settling_band) {
        j["settling_band"] = *l.settling_band;
        j["settling_time_s"] = OptionalNumber(l.settling_time_s);
      }
    }
    tracking[l.name] = j;
  }
  out["tracking"] = tracking;
  out["settling_window_s"] = {0.0, figures.settle_until_s};
  if (figures.disturbance) {
    const DisturbanceFigures& d = *figures.disturbance;
    out["disturbance"] = {{"onset_s", d.onset_s},
                          {"release_s", d.release_s},
                          {"band_m_s2", d.band_m_s2},
                          {"recovery_s", OptionalNumber(d.recovery_s)},
                          {"release_recovery_s", OptionalNumber(d.release_recovery_s)}};
  } else {
    out["disturbance"] = nullptr;
  }

  const emulator::SolverStatistics& st = result.solver;
  const bool fixed_step = st.method == emulator::IntegrationMethod::kRos34pw2;
  const emulator::AccuracyStatistics& accuracy = st.accuracy;
  out["solver"] = {
      {"method", emulator::ToString(st.method)},
      {"substeps", fixed_step ? json(st.substeps) : json(nullptr)},
      {"accuracy_limit", fixed_step ? json(st.accuracy_limit) : json(nullptr)},
      {"accuracy_warnings", fixed_step ? json(accuracy.warnings) : json(nullptr)},
      {"worst_error_estimate", fixed_step ? json(accuracy.worst_estimate) : json(nullptr)},
      {"worst_error_estimate_t_s", fixed_step ? json(accuracy.worst_estimate_t) : json(nullptr)},
      {"worst_error_estimate_state",
       fixed_step ? json(emulator::kStateNames[static_cast<std::size_t>(accuracy.worst_state)]) : json(nullptr)},
      {"corner_steps",
       {{"spool_zero_crossings", accuracy.spool_zero_crossings},
        {"spool_stroke_limits", accuracy.spool_stroke_limits},
        {"piston_reversals", accuracy.piston_reversals}}},
      {"steps", st.steps},
      {"rhs_evaluations", st.rhs_evaluations},
      {"jacobian_evaluations", st.jacobian_evaluations},
      {"linear_solver_setups", st.linear_solver_setups},
      {"nonlinear_iterations", st.nonlinear_iterations},
      {"error_test_failures", st.error_test_failures},
      {"nonlinear_convergence_failures", st.nonlinear_convergence_failures},
      {"reinitializations", st.reinitializations}};
  out["wall_time_s"] = result.wall_time_s;
  if (result.realtime) {
    const auto percentiles = [](const emulator::Percentiles& p) {
      return json{{"p50", p.p50}, {"p99", p.p99}, {"p999", p.p999}, {"max", p.max}};
    };
    const emulator::RealtimePacer::Statistics& r = *result.realtime;
    out["realtime"] = {{"steps", r.steps},
                       {"overruns", r.overruns},
                       {"wake_latency_us", percentiles(r.wake_latency_us)},
                       {"execution_us", percentiles(r.execution_us)}};
    if (result.realtime_environment) {
      out["realtime"]["memory_locked"] = result.realtime_environment->memory_locked;
      out["realtime"]["sched_fifo_priority"] = result.realtime_environment->fifo_priority;
      if (result.realtime_environment->cpu >= 0) out["realtime"]["cpu"] = result.realtime_environment->cpu;
      out["realtime"]["notice"] = result.realtime_environment->notice;
    }
  }
  json events = json::array();
  for (const SessionEvent& e : result.events) events.push_back({{"t_s", e.t}, {"step", e.step}, {"what", e.what}});
  out["events"] = events;
  return out;
}

}  // namespace hehpa::hil
