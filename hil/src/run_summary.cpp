// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/run_summary.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/plant_model.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa::hil {
namespace {

using json = nlohmann::ordered_json;

json OptionalNumber(const std::optional<double>& value) { return value ? json(*value) : json(nullptr); }

}  // namespace

json SummarizeRun(const RunDescription& run, const ParameterSet& parameters, const MetricsRecorder& metrics,
                  const SessionResult& result) {
  const auto& s = metrics.series();
  const auto& scenario = parameters.scenario;
  const double M = emulator::PlantModel(parameters.plant).MovingMass();
  const double t_last = s.t.empty() ? 0.0 : s.t.back();
  const double t_stop = t_last + emulator::StepSeconds(run.step_ns);  // windows are half-open: [from, until)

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
                {"step_us", static_cast<double>(run.step_ns) / 1e3},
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
    const ErrorStats st = ComputeErrorStats(error);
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
    const profiles::TrapezoidDisturbance disturbance(scenario);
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

  const emulator::SolverStatistics& st = result.solver;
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
      out["realtime"]["notice"] = result.realtime_environment->notice;
    }
  }
  json events = json::array();
  for (const SessionEvent& e : result.events) events.push_back({{"t_s", e.t}, {"step", e.step}, {"what", e.what}});
  out["events"] = events;
  return out;
}

}  // namespace hehpa::hil
