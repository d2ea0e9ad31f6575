// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one home of the pulse shapes that drive the plant: the raised-cosine step (reference pulses,
// the parameter set's composite disturbance Phi_D) and the trapezoid pulse with linear or
// raised-cosine edges (the disturbance faults of a scenario, the composite disturbance). Pure
// functions of time.

#include <cmath>
#include <numbers>

namespace hehpa::emulator {

/// A raised-cosine step of duration T and its first two integrals from tau = 0:
///   s(tau) = 0 before 0, 0.5 (1 - cos(pi tau / T)) on [0, T], 1 after.
struct RaisedCosineStepValue {
  double s = 0, s1 = 0, s2 = 0;
};
RaisedCosineStepValue RaisedCosineStepIntegrals(double tau, double T);
/// s(tau) alone: the same expression as RaisedCosineStepIntegrals(tau, T).s (bit for bit), without the
/// integrals' sine and cosine: the disturbance is evaluated at every integrator stage.
inline double RaisedCosineStep(double tau, double T) {
  if (tau <= 0) return 0;
  if (tau < T) return 0.5 * (1 - std::cos(std::numbers::pi * tau / T));
  return 1.0;
}

/// A pulse of height `amplitude` [N or any unit] from t0 to t1 (t1 may be infinite: a step).
struct TrapezoidPulse {
  enum class Edges {
    kLinear,        ///< ramps of `rise` inside [t0, t1] (0: a rectangle)
    kRaisedCosine,  ///< raised-cosine edges of `rise`, the fall starting at t1 (so it ends at t1 + rise)
    kHalfSine,      ///< one half sine over [t0, t1]
  };
  double t0 = 0, t1 = 0;
  double amplitude = 0;
  double rise = 0;
  Edges edges = Edges::kLinear;

  double At(double t) const;
  /// Jumps where it starts or ends (a rectangle, a step): the solver must restart there.
  bool Discontinuous() const { return edges == Edges::kLinear && rise <= 0; }
};

}  // namespace hehpa::emulator
