// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one metrics evaluator: a run's series, recorded row by row, and every figure computed from them:
// tracking errors, settling and recovery times for summary.json (run_summary.h), and the figures a
// campaign's acceptance criteria judge, with the verdict.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/hil/session.h"

namespace hehpa::hil {

/// What the figures need of each row, kept in memory.
class MetricsRecorder final : public TraceSink {
 public:
  /// Room for `rows`, so a long real-time run never reallocates (and copies) inside its loop.
  void Reserve(std::size_t rows);
  void Append(const TraceRow& row) override;

  struct Series {
    std::vector<double> t, a_error, a_T, v_error, x_error, p_B, p_B_error, p_BT, x_SV_error, chi_SVT, p_S, x_PC_error,
        chi_PCT;
  };
  const Series& series() const { return series_; }

 private:
  Series series_;
};

/// RMS and max |e| of a series, skipping NaN (loops a run does not have).
struct ErrorStats {
  double rms = 0, max_abs = 0;
  std::size_t count = 0;
};
ErrorStats ComputeErrorStats(const std::vector<double>& e);

/// The time from `from` until |e| stays within `band`, looking at samples in [from, until). 0 if it
/// never leaves the band; nullopt if it is still outside at the last sample looked at.
std::optional<double> TimeToStayWithin(const std::vector<double>& t, const std::vector<double>& e, double band,
                                       double from, double until);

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

AcceptanceFigures ComputeAcceptanceFigures(const MetricsRecorder& metrics, const SessionResult& result,
                                           double settle_after_s);

/// The figures as results.jsonl and summary.json carry them (key: the field's name).
nlohmann::ordered_json AcceptanceFiguresToJson(const AcceptanceFigures& figures);

/// The criteria `figures` fail, each as a sentence with the figure and the limit; empty: it passes. A
/// run halted at a missed real-time deadline always fails.
std::vector<std::string> FailedCriteria(const fault_injection::AcceptanceCriteria& criteria,
                                        const AcceptanceFigures& figures, const SessionResult& result);

}  // namespace hehpa::hil
