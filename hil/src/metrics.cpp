// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/metrics.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/plant_model.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/profiles/profiles.h"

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

ErrorStats ErrorAccumulator::Stats() const {
  ErrorStats s;
  s.max_abs = max_abs_;
  s.count = count_;
  if (count_ > 0) s.rms = std::sqrt(sum_sq_ / static_cast<double>(count_));
  return s;
}

void SettlingInWindow::Add(double t, double e) {
  if (t < from_ || t >= until_) return;
  if (last_outside_) t_after_outside_ = t;
  any_ = true;
  last_outside_ = !(std::abs(e) <= band_);
  ever_outside_ = ever_outside_ || last_outside_;
}

std::optional<double> SettlingInWindow::Result() const {
  if (!any_ || last_outside_) return std::nullopt;
  if (!ever_outside_) return 0.0;
  return t_after_outside_ - from_;
}

SettlingRecords::SettlingRecords(double until, std::size_t capacity)
    : until_(until),
      capacity_(std::bit_ceil(std::clamp<std::size_t>(capacity, 1, kMaxCapacity))),
      mask_(capacity_ - 1),
      ring_(new Record[capacity_]) {}

void SettlingRecords::Add(double t, double e) {
  if (t >= until_) return;
  any_ = true;
  if (size_ > 0) At(size_ - 1).t_after = t;
  const double magnitude = std::isnan(e) ? std::numeric_limits<double>::infinity() : std::abs(e);
  // Records no larger than this sample can never again be the latest outside a band: drop them.
  while (size_ > 0 && At(size_ - 1).magnitude <= magnitude) --size_;
  if (size_ == capacity_) {
    newest_dropped_ = At(0);
    bottom_ = (bottom_ + 1) & mask_;
    --size_;
  }
  At(size_) = {magnitude, std::numeric_limits<double>::quiet_NaN()};
  ++size_;
}

std::optional<double> SettlingRecords::TimeToStayWithin(double band) const {
  if (!any_) return std::nullopt;
  // Magnitudes fall from the oldest record to the newest: the latest above the band is found by
  // bisection.
  std::size_t lo = 0, hi = size_;  // records [0, lo) are above the band, [hi, size) within it
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (At(mid).magnitude > band) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  if (lo == 0) {
    // Past the capacity: the newest dropped record is the answer if it is above the band, else a
    // bound (an older one may have been).
    return newest_dropped_ ? newest_dropped_->t_after : 0.0;
  }
  const Record& latest_outside = At(lo - 1);
  if (std::isnan(latest_outside.t_after)) return std::nullopt;  // the last sample
  return latest_outside.t_after;
}

MetricsPlan PlanMetrics(const ParameterSet& parameters, std::int64_t step_ns, bool disturbance, double settle_after_s) {
  MetricsPlan plan;
  plan.step_s = emulator::StepSeconds(step_ns);
  plan.p_ST = parameters.plant.p_ST;
  plan.settle_after_s = settle_after_s;
  plan.rows = emulator::StepAt(parameters.scenario.t_end, step_ns) + 1;  // a size only: need not be whole
  const profiles::ScenarioParameters& scenario = parameters.scenario;
  if (disturbance && scenario.dist_amp != 0) {
    const profiles::TrapezoidDisturbance pulse(scenario);
    const double M = emulator::PlantModel(parameters.plant).MovingMass();
    plan.disturbance =
        MetricsPlan::Disturbance{pulse.onset(), pulse.fall_start(), 0.1 * std::abs(scenario.dist_amp) / M};
    plan.settle_until_s = scenario.dist_t0;
  }
  return plan;
}

MetricsRecorder::MetricsRecorder(const MetricsPlan& plan) : plan_(plan) {
  for (Loop l : {kAcceleration, kBrakePressure, kServoSpool, kPcSpool}) {
    loops_[l].records.emplace(plan.settle_until_s, static_cast<std::size_t>(std::max<std::int64_t>(plan.rows, 1)));
  }
  if (plan.p_ST > 0) loops_[kSupplyPressure].fixed.emplace(0.0, plan.settle_until_s, 0.05 * plan.p_ST);
  if (plan.disturbance) {
    recovery_.emplace(plan.disturbance->onset_s, plan.disturbance->release_s, plan.disturbance->band_m_s2);
    release_recovery_.emplace(plan.disturbance->release_s, std::numeric_limits<double>::infinity(),
                              plan.disturbance->band_m_s2);
  }
}

void MetricsRecorder::Append(const TraceRow& r) {
  const double t = r.t;
  const double p_B = r.x[kBrakeChamberPressure], p_S = r.x[kSupplyPressure];
  const double a_error = r.outputs.a_P - r.reference.a_T;
  const auto track = [&](Loop l, double error, const double* reference) {
    LoopAccumulator& loop = loops_[l];
    loop.error.Add(error);
    if (reference != nullptr && t < plan_.settle_until_s)
      loop.reference_scale = std::max(loop.reference_scale, std::abs(*reference));
    if (loop.records) loop.records->Add(t, error);
    if (loop.fixed) loop.fixed->Add(t, error);
  };
  track(kAcceleration, a_error, &r.reference.a_T);
  track(kVelocity, r.x[kPistonVelocity] - r.reference.v_T, nullptr);
  track(kPosition, r.x[kPistonPosition] - r.reference.x_T, nullptr);
  track(kBrakePressure, p_B - r.targets.p_BT, &r.targets.p_BT);
  track(kServoSpool, r.x[kServoSpoolPosition] - r.targets.chi_SVT, &r.targets.chi_SVT);
  track(kSupplyPressure, p_S - plan_.p_ST, nullptr);
  track(kPcSpool, r.x[kPressureControlSpoolPosition] - r.targets.chi_PCT, &r.targets.chi_PCT);
  if (recovery_) recovery_->Add(t, a_error);
  if (release_recovery_) release_recovery_->Add(t, a_error);

  Extremes& x = extremes_;
  x.p_B_max = std::max(x.p_B_max, p_B);
  x.p_S_min = std::min(x.p_S_min, p_S);
  x.p_S_max = std::max(x.p_S_max, p_S);
  if (t + 1e-12 >= plan_.settle_after_s) {
    x.a_error_max = std::max(x.a_error_max, std::abs(a_error));
    x.a_error_sum_sq += a_error * a_error;
    ++x.a_error_count;
  }
  ++rows_;
  last_t_ = t;
}

AcceptanceFigures ComputeAcceptanceFigures(const MetricsRecorder& metrics, const SessionResult& result) {
  const MetricsRecorder::Extremes& x = metrics.extremes();
  AcceptanceFigures f;
  f.p_B_max = x.p_B_max;
  f.p_S_min = x.p_S_min;
  f.p_S_max = x.p_S_max;
  f.a_error_max = x.a_error_max;
  f.a_error_rms = x.a_error_count ? std::sqrt(x.a_error_sum_sq / static_cast<double>(x.a_error_count)) : 0;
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
