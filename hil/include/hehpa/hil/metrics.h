// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one metrics evaluator: every figure of a run, accumulated row by row as the rows arrive, so that
// its memory is bounded whatever the run's length (a 1 h run at 10 kHz keeps no series): tracking
// errors, settling and recovery times for summary.json (run_summary.h), and the figures a campaign's
// acceptance criteria judge, with the verdict. The figures are those of the whole series, bit for bit.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/hil/session.h"

namespace hehpa::hil {

/// RMS and max |e| of a series, skipping NaN (loops a run does not have).
struct ErrorStats {
  double rms = 0, max_abs = 0;
  std::size_t count = 0;
};

/// ErrorStats, one sample at a time (the sum in the samples' order).
class ErrorAccumulator {
 public:
  void Add(double e) {
    if (std::isnan(e)) return;
    sum_sq_ += e * e;
    max_abs_ = std::max(max_abs_, std::abs(e));
    ++count_;
  }
  ErrorStats Stats() const;

 private:
  double sum_sq_ = 0, max_abs_ = 0;
  std::size_t count_ = 0;
};

/// The time from `from` until |e| stays within a band known in advance, over the samples in
/// [from, until): 0 if it never leaves the band; nullopt if it is still outside at the last sample
/// looked at, or if no sample falls in the window. NaN counts as outside.
class SettlingInWindow {
 public:
  SettlingInWindow(double from, double until, double band) : from_(from), until_(until), band_(band) {}
  void Add(double t, double e);
  std::optional<double> Result() const;

 private:
  double from_, until_, band_;
  bool any_ = false, ever_outside_ = false, last_outside_ = false;
  double t_after_outside_ = 0;  // the sample after the latest one outside
};

/// The same from 0 for a band known only at the end (5 % of the reference's largest value in the
/// window). It keeps the samples whose |e| is above every later one, newest on top: the latest sample
/// outside any band is among them. They are one period of a periodic error, or the last stretch of a
/// decaying one; past `capacity` the oldest (largest) are dropped, and a band that only they exceeded
/// is answered from the newest one dropped, which can only lengthen the time reported.
class SettlingRecords {
 public:
  static constexpr std::size_t kMaxCapacity = std::size_t{1} << 16;
  /// Room for `capacity` records (rounded up to a power of two, at most kMaxCapacity).
  SettlingRecords(double until, std::size_t capacity);
  void Add(double t, double e);
  std::optional<double> TimeToStayWithin(double band) const;
  std::size_t size() const { return size_; }

 private:
  struct Record {
    double magnitude;  // |e|, NaN as +inf
    double t_after;    // the next sample's time; NaN while it is the newest
  };
  const Record& At(std::size_t i) const { return ring_[(bottom_ + i) & mask_]; }  // i = 0: the oldest
  Record& At(std::size_t i) { return ring_[(bottom_ + i) & mask_]; }
  double until_;
  std::size_t capacity_, mask_;
  std::unique_ptr<Record[]> ring_;  // not zeroed: a short run touches a few pages of it
  std::size_t bottom_ = 0, size_ = 0;
  bool any_ = false;
  std::optional<Record> newest_dropped_;
};

/// What the figures need to know before the first row.
struct MetricsPlan {
  double step_s = 1e-4;  ///< the plant step: the run ends one step after its last row
  /// Settling is looked at in [0, this): the disturbance's onset when there is one (else every row).
  double settle_until_s = std::numeric_limits<double>::infinity();
  double p_ST = 0;  ///< the supply loop's setpoint [Pa]: its error is p_S - p_ST, its band 5 % of it
  struct Disturbance {
    double onset_s = 0, release_s = 0, band_m_s2 = 0;
  };
  std::optional<Disturbance> disturbance;  ///< the composite disturbance, for the recovery times
  double settle_after_s = 0.02;            ///< the acceptance criteria's error figures look from here
  std::int64_t rows = 1001;                ///< rows expected (sizes the settling records)
};

/// The plan of a run of `parameters` with the built-in disturbance if `disturbance` (and its
/// amplitude is not 0), judged from `settle_after_s`.
MetricsPlan PlanMetrics(const ParameterSet& parameters, std::int64_t step_ns, bool disturbance,
                        double settle_after_s = fault_injection::AcceptanceCriteria{}.settle_after_s);

/// One tracking loop's accumulated figures.
struct LoopAccumulator {
  ErrorAccumulator error;
  double reference_scale = 0;              ///< max |reference| in the settling window (loops with one)
  std::optional<SettlingRecords> records;  ///< settling for a band set by the reference
  std::optional<SettlingInWindow> fixed;   ///< settling for a band known in advance
};

/// Takes the rows of a run and accumulates every figure.
class MetricsRecorder final : public TraceSink {
 public:
  explicit MetricsRecorder(const MetricsPlan& plan);
  void Append(const TraceRow& row) override;

  enum Loop { kAcceleration, kVelocity, kPosition, kBrakePressure, kServoSpool, kSupplyPressure, kPcSpool, kLoops };
  const MetricsPlan& plan() const { return plan_; }
  const LoopAccumulator& loop(Loop l) const { return loops_[l]; }
  std::int64_t rows() const { return rows_; }
  double last_t() const { return last_t_; }
  /// Recovery after the disturbance's onset (to its release) and after its release.
  const std::optional<SettlingInWindow>& recovery() const { return recovery_; }
  const std::optional<SettlingInWindow>& release_recovery() const { return release_recovery_; }

  struct Extremes {
    double p_B_max = -1e300, p_S_min = 1e300, p_S_max = -1e300;
    double a_error_max = 0, a_error_sum_sq = 0;  ///< from settle_after on
    std::size_t a_error_count = 0;
  };
  const Extremes& extremes() const { return extremes_; }

 private:
  MetricsPlan plan_;
  LoopAccumulator loops_[kLoops];
  std::optional<SettlingInWindow> recovery_, release_recovery_;
  Extremes extremes_;
  std::int64_t rows_ = 0;
  double last_t_ = 0;
};

/// The figures the acceptance criteria judge (SI units).
struct AcceptanceFigures {
  double a_error_max = 0;   ///< max |a_P - a_T| from settle_after on [m/s^2]
  double a_error_rms = 0;   ///< RMS of a_P - a_T from settle_after on [m/s^2]
  double p_B_max = -1e300;  ///< over the whole run [Pa]
  double p_S_min = 1e300, p_S_max = -1e300;
  bool solver_failed = false;
  std::size_t safe_state_entries = 0;  ///< the plant entered its safe state (a bus node's watchdog)
  std::int64_t rows = 0;
};

/// The figures from the recorder's settle_after (its plan's) on.
AcceptanceFigures ComputeAcceptanceFigures(const MetricsRecorder& metrics, const SessionResult& result);

/// The figures as results.jsonl and summary.json carry them (key: the field's name).
nlohmann::ordered_json AcceptanceFiguresToJson(const AcceptanceFigures& figures);

/// The criteria `figures` fail, each as a sentence with the figure and the limit; empty: it passes. A
/// run halted at a missed real-time deadline always fails.
std::vector<std::string> FailedCriteria(const fault_injection::AcceptanceCriteria& criteria,
                                        const AcceptanceFigures& figures, const SessionResult& result);

}  // namespace hehpa::hil
