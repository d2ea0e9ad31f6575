// SPDX-License-Identifier: Apache-2.0
#pragma once
// summary.json's figures of one run, from the one metrics evaluator (metrics.h).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/hil/metrics.h"
#include "hehpa/hil/session.h"

namespace hehpa::hil {

/// Everything summary.json needs besides the recorded series.
struct RunDescription {
  std::string profile;
  std::string controller;  ///< "ftsmc", "smc" or "none"
  bool disturbance = true;
  double duration_s = 0;
  std::int64_t step_ns = 0;
  std::int64_t io_ns = 0;              ///< the I/O cycle (sensors sampled, commands applied)
  std::string parameter_file;          ///< empty: the reference set
  std::vector<std::string> overrides;  ///< --set arguments
  bool valve_electronics = false;      ///< the valves closed their own spool loops
};

/// One loop's tracking figures (an empty `error` when the run has no such loop, e.g. no controller).
struct LoopFigures {
  const char* name = "";
  const char* unit = "";
  std::optional<ErrorStats> error;
  std::optional<double> settling_band;    ///< 5 % of the reference's scale, where it has one
  std::optional<double> settling_time_s;  ///< with a band: empty when it never settled in the window
};

struct DisturbanceFigures {
  double onset_s = 0, release_s = 0, band_m_s2 = 0;
  std::optional<double> recovery_s, release_recovery_s;  ///< empty: not back within the band
};

/// What summary.json reports of a run's tracking, from the metrics accumulated over its rows.
struct RunFigures {
  std::vector<LoopFigures>
      tracking;  ///< acceleration, velocity, position, brake_pressure, servo_spool, supply_pressure, pc_spool
  double settle_until_s = 0;  ///< settling is looked at in [0, this)
  std::optional<DisturbanceFigures> disturbance;
  const LoopFigures* Loop(std::string_view name) const;
};

/// The figures of the rows `metrics` took (its plan says what the run was).
RunFigures ComputeRunFigures(const MetricsRecorder& metrics);

/// "ok", "solver_failure", "overrun" (a real-time run halted at a missed deadline) or "stopped" (the
/// valve source ended it).
std::string RunStatus(const SessionResult& result);

/// summary.json: run description, tracking errors and settling times, disturbance recovery, solver
/// statistics and wall time (status "ok" or "solver_failure" with the failure's flag, time and step;
/// "overrun" when a real-time run halted at a missed deadline, "stopped" when the valve source ended it),
/// real-time statistics and the run's events.
nlohmann::ordered_json SummarizeRun(const RunDescription& run, const MetricsRecorder& metrics,
                                    const SessionResult& result);
/// The same from figures computed already.
nlohmann::ordered_json SummarizeRun(const RunDescription& run, const RunFigures& figures, const SessionResult& result);

}  // namespace hehpa::hil
