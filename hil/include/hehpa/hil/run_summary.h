// SPDX-License-Identifier: Apache-2.0
#pragma once
// summary.json's figures of one run, from the one metrics evaluator (metrics.h).

#include <cstdint>
#include <string>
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
  std::string parameter_file;          ///< empty: the reference set
  std::vector<std::string> overrides;  ///< --set arguments
};

/// summary.json: run description, tracking errors and settling times, disturbance recovery, solver
/// statistics and wall time (status "ok" or "solver_failure" with the failure's flag, time and step;
/// "overrun" when a real-time run halted at a missed deadline, "stopped" when the driver ended it),
/// real-time statistics and the run's events.
nlohmann::ordered_json SummarizeRun(const RunDescription& run, const ParameterSet& parameters,
                                    const MetricsRecorder& metrics, const SessionResult& result);

}  // namespace hehpa::hil
