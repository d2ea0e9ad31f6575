// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/step_clock.h"

#include <algorithm>
#include <cmath>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::emulator {

std::int64_t StepAt(double t_s, std::int64_t step_ns) {
  if (!std::isfinite(t_s)) return kNeverStep;
  return std::llround(t_s * 1e9 / static_cast<double>(step_ns));
}

std::int64_t WholeSteps(double value_s, std::int64_t step_ns) {
  const double ratio = value_s * 1e9 / static_cast<double>(step_ns);
  const double n = std::round(ratio);
  return std::abs(ratio - n) <= kWholeStepTolerance * std::max(1.0, n) ? static_cast<std::int64_t>(n) : -1;
}

std::int64_t StepCount(double duration_s, std::int64_t step_ns) {
  const std::int64_t n = WholeSteps(duration_s, step_ns);
  if (n < 1) {
    throw ConfigError("duration " + FormatNumber(duration_s) +
                      " s (--duration, scenario.t_end) is not a whole number of " +
                      FormatNumber(static_cast<double>(step_ns) / 1e3) + " us I/O steps (--step-us)");
  }
  return n;
}

std::int64_t StepsPerPeriod(double period_s, std::int64_t step_ns, const std::string& key) {
  const std::int64_t n = WholeSteps(period_s, step_ns);
  if (n < 1) {
    throw ConfigError("'" + key + "' = " + FormatNumber(period_s) + " s is not a whole multiple of the I/O step " +
                      FormatNumber(static_cast<double>(step_ns) / 1e3) + " us (--step-us)");
  }
  return n;
}

}  // namespace hehpa::emulator
