// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one step clock: time advances in I/O steps t_k = k * step, a whole number of nanoseconds, so
// t_k is computed from k and never accumulated. Every node (the plant, a controller on the bus, the
// fault injector, the bus-fault gate) converts between steps and seconds with these functions, so
// they agree bit for bit; durations and sample periods must be whole multiples of the step, to one
// tolerance (kWholeStepTolerance).

#include <cstdint>
#include <limits>
#include <string>

namespace hehpa::emulator {

/// A step that is never reached: a window without an end, or one still waiting for its trigger.
inline constexpr std::int64_t kNeverStep = std::numeric_limits<std::int64_t>::max();

/// Relative tolerance of "a whole number of steps" (against rounding of decimal seconds).
inline constexpr double kWholeStepTolerance = 1e-9;

/// The step's length in seconds.
inline double StepSeconds(std::int64_t step_ns) { return static_cast<double>(step_ns) / 1e9; }

/// t_k [s]: k * step correctly rounded to seconds.
inline double TimeOfStep(std::int64_t k, std::int64_t step_ns) { return static_cast<double>(k * step_ns) / 1e9; }

/// The step nearest to t_s (kNeverStep for an infinite time).
std::int64_t StepAt(double t_s, std::int64_t step_ns);

/// n such that n steps last `value_s` (to kWholeStepTolerance), or -1 if it is no whole number.
std::int64_t WholeSteps(double value_s, std::int64_t step_ns);

/// The steps of a run of `duration_s`; throws ConfigError unless it is a whole number (>= 1) of them.
std::int64_t StepCount(double duration_s, std::int64_t step_ns);

/// The steps of one period `period_s` of the parameter `key` (a controller's sample period);
/// throws ConfigError naming the key unless it is a whole number (>= 1) of steps.
std::int64_t StepsPerPeriod(double period_s, std::int64_t step_ns, const std::string& key);

}  // namespace hehpa::emulator
