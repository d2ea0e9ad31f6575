// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/waveforms.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hehpa::emulator {

RaisedCosineStepValue RaisedCosineStepIntegrals(double tau, double T) {
  if (tau <= 0) return {0, 0, 0};
  const double k = T / std::numbers::pi;
  if (tau < T) {
    const double phase = std::numbers::pi * tau / T;
    return {0.5 * (1 - std::cos(phase)), 0.5 * (tau - k * std::sin(phase)),
            0.5 * (0.5 * tau * tau + k * k * (std::cos(phase) - 1))};
  }
  const double after = tau - T;
  const double s2_at_T = 0.25 * T * T - k * k;
  return {1.0, 0.5 * T + after, s2_at_T + 0.5 * T * after + 0.5 * after * after};
}

double TrapezoidPulse::At(double t) const {
  switch (edges) {
    case Edges::kRaisedCosine: return amplitude * (RaisedCosineStep(t - t0, rise) - RaisedCosineStep(t - t1, rise));
    case Edges::kHalfSine:
      t = std::clamp(t, t0, t1);
      return amplitude * std::sin(std::numbers::pi * (t - t0) / (t1 - t0));
    case Edges::kLinear: break;
  }
  t = std::clamp(t, t0, t1);
  if (rise <= 0) return amplitude;
  return amplitude * std::clamp(std::min(t - t0, t1 - t) / rise, 0.0, 1.0);
}

}  // namespace hehpa::emulator
