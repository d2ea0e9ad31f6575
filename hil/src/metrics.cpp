// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace hehpa::hil {
namespace {

using emulator::kBrakeChamberPressure;
using emulator::kPistonPosition;
using emulator::kPistonVelocity;
using emulator::kPressureControlSpoolPosition;
using emulator::kServoSpoolPosition;
using emulator::kSupplyPressure;

// Four significant digits: a verdict is read, not parsed (results keep the full numbers).
std::string Short(double x) {
  if (std::isnan(x)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}

}  // namespace

void MetricsRecorder::Reserve(std::size_t rows) {
  Series& s = series_;
  for (auto* v : {&s.t, &s.a_error, &s.a_T, &s.v_error, &s.x_error, &s.p_B, &s.p_B_error, &s.p_BT, &s.x_SV_error,
                  &s.chi_SVT, &s.p_S, &s.x_PC_error, &s.chi_PCT}) {
    v->reserve(rows);
  }
}

void MetricsRecorder::Append(const TraceRow& r) {
  Series& s = series_;
  s.t.push_back(r.t);
  s.a_error.push_back(r.outputs.a_P - r.reference.a_T);
  s.a_T.push_back(r.reference.a_T);
  s.v_error.push_back(r.x[emulator::kPistonVelocity] - r.reference.v_T);
  s.x_error.push_back(r.x[emulator::kPistonPosition] - r.reference.x_T);
  s.p_B.push_back(r.x[emulator::kBrakeChamberPressure]);
  s.p_B_error.push_back(r.x[emulator::kBrakeChamberPressure] - r.targets.p_BT);
  s.p_BT.push_back(r.targets.p_BT);
  s.x_SV_error.push_back(r.x[emulator::kServoSpoolPosition] - r.targets.chi_SVT);
  s.chi_SVT.push_back(r.targets.chi_SVT);
  s.x_PC_error.push_back(r.x[emulator::kPressureControlSpoolPosition] - r.targets.chi_PCT);
  s.chi_PCT.push_back(r.targets.chi_PCT);
  s.p_S.push_back(r.x[emulator::kSupplyPressure]);
}

ErrorStats ComputeErrorStats(const std::vector<double>& e) {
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

AcceptanceFigures ComputeAcceptanceFigures(const MetricsRecorder& metrics, const SessionResult& result,
                                           double settle_after_s) {
  const MetricsRecorder::Series& s = metrics.series();
  AcceptanceFigures f;
  double sum_sq = 0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    f.p_B_max = std::max(f.p_B_max, s.p_B[k]);
    f.p_S_min = std::min(f.p_S_min, s.p_S[k]);
    f.p_S_max = std::max(f.p_S_max, s.p_S[k]);
    if (s.t[k] + 1e-12 < settle_after_s) continue;
    const double e = s.a_error[k];
    f.a_error_max = std::max(f.a_error_max, std::abs(e));
    sum_sq += e * e;
    ++count;
  }
  f.a_error_rms = count ? std::sqrt(sum_sq / static_cast<double>(count)) : 0;
  f.solver_failed = result.solver_failed;
  for (const SessionEvent& e : result.events) f.safe_state_entries += e.what.find("safe state") != std::string::npos;
  f.rows = result.rows;
  return f;
}

nlohmann::ordered_json AcceptanceFiguresToJson(const AcceptanceFigures& f) {
  return {{"a_error_max", f.a_error_max},
          {"a_error_rms", f.a_error_rms},
          {"p_B_max", f.p_B_max},
          {"p_S_min", f.p_S_min},
          {"p_S_max", f.p_S_max},
          {"solver_failed", f.solver_failed},
          {"safe_state_entries", f.safe_state_entries},
          {"rows", f.rows}};
}

std::vector<std::string> FailedCriteria(const fault_injection::AcceptanceCriteria& a, const AcceptanceFigures& f,
                                        const SessionResult& result) {
  std::vector<std::string> failed;
  const auto check = [&](bool ok, const std::string& what) {
    if (!ok) failed.push_back(what);
  };
  if (a.no_solver_failure && result.solver_failed) {
    failed.push_back("solver failure: " + result.failure.FlagName() + " at t = " + Short(result.failure.t) + " s");
  }
  // A late plant is a wrong plant: the figures of a run halted at a missed deadline do not count.
  if (result.overrun_halted) failed.emplace_back("a real-time deadline was missed (the run halted there)");
  if (a.a_error_max)
    check(f.a_error_max <= *a.a_error_max,
          "a_error_max " + Short(f.a_error_max) + " > " + Short(*a.a_error_max) + " m/s^2");
  if (a.a_error_rms_max)
    check(f.a_error_rms <= *a.a_error_rms_max,
          "a_error_rms " + Short(f.a_error_rms) + " > " + Short(*a.a_error_rms_max) + " m/s^2");
  if (a.p_B_max) check(f.p_B_max <= *a.p_B_max, "p_B_max " + Short(f.p_B_max) + " > " + Short(*a.p_B_max) + " Pa");
  if (a.p_S_min) check(f.p_S_min >= *a.p_S_min, "p_S_min " + Short(f.p_S_min) + " < " + Short(*a.p_S_min) + " Pa");
  if (a.p_S_max) check(f.p_S_max <= *a.p_S_max, "p_S_max " + Short(f.p_S_max) + " > " + Short(*a.p_S_max) + " Pa");
  return failed;
}

}  // namespace hehpa::hil
