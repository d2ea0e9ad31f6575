// SPDX-License-Identifier: Apache-2.0
#pragma once
// ROS34PW2 (Rang & Angermann, BIT 45 (2005) 761-787): a 4-stage Rosenbrock-W method of order 3 with an
// embedded order-2 solution, L-stable and stiffly accurate. A W-method keeps its order with any
// matrix in place of the Jacobian, so J and W^-1 = (I / (h gamma) - J)^-1 are formed once per plant
// step, at its start, and every substep reuses them; for the same reason the time derivative of the
// right-hand side (only Phi_D depends on t) is left out of the stages. The stages are written in
// Hairer & Wanner's transformed variables (Solving ODEs II, IV.7, eq. 7.4'), which need no Jacobian
// products, only one W^-1 product each:
//   U_i = W^-1 [ f(t + alpha_i h, x + sum_j a_ij U_j) + sum_j (c_ij / h) U_j ],   j < i
//   x_next = x + sum_i m_i U_i,   local error estimate = sum_i (m_i - mhat_i) U_i
// No iterations and no branches on the data: every plant step costs 1 Jacobian, 1 W^-1 (by blocks),
// 4 right-hand sides and 4 matrix-vector products per substep.

#include "hehpa/emulator/plant_integrator.h"
#include "hehpa/emulator/plant_model.h"

namespace hehpa::emulator::detail {

/// Row-major, so the inversion's row operations run along memory.
using SquareMatrix = Eigen::Matrix<double, kStateSize, kStateSize, Eigen::RowMajor>;

/// Gauss-Jordan inversion with partial pivoting of a fixed 8x8 matrix, in place: unrolled at this size
/// it avoids the packing and blocked triangular solves of Eigen's general LU inverse (docs/solver.md).
/// False (and `a` undefined) if a pivot is zero or not a number.
bool InvertInPlace(SquareMatrix& a);

/// W^-1 in place. The piston's states drive none of the hydraulic ones (J is block upper triangular:
/// the rows of x_SV..dx_PC read neither x_P nor v_P), so W^-1 takes a 6x6 and a 2x2 inversion; a
/// model where they do (a non-zero lower-left block) gets the whole 8x8 inversion instead. The 6x6
/// block is inverted through its two kinematic rows (x_SV' = dx_SV, x_PC' = dx_PC) as a 4x4 system
/// where the model's other zeros of it hold (they always do; otherwise: the whole 6x6 elimination).
bool InvertW(SquareMatrix& w);

/// What one plant step of the method did.
struct FixedStepResult {
  bool finite = true;         ///< every substep's state is finite (otherwise x was left as it was)
  double error_estimate = 0;  ///< max over substeps and states of |error estimate| * weight
  int worst_state = 0;        ///< the state of that maximum
  unsigned corners = 0;       ///< CornerEvent bits crossed between substeps
};

class Ros34pw2 {
 public:
  static constexpr int kStages = 4;
  Ros34pw2();  // derives the transformed coefficients from the published tableau

  /// Advances x from t over `step` seconds in `substeps` equal substeps, inputs held; Phi_D from
  /// `force` (may be null) at each stage's time. `weights` scale the error estimate per state.
  FixedStepResult Advance(const PlantModel& model, const ExternalForce* force, const ValveInputs& valves, double t,
                          double step, int substeps, const PlantState& weights, PlantState& x) const;

 private:
  double gamma_;                  // the diagonal of Gamma
  double alpha_[kStages];         // stage times, as fractions of the substep
  double a_[kStages][kStages];    // A Gamma^-1
  double c_[kStages][kStages];    // diag(1/gamma) - Gamma^-1 (strictly lower part)
  double m_[kStages];             // b Gamma^-1
  double error_weight_[kStages];  // (b - bhat) Gamma^-1
};

/// The CornerEvent bits that separate `before` and `after`.
unsigned CornersCrossed(const PlantParameters& p, const PlantState& before, const PlantState& after);

}  // namespace hehpa::emulator::detail
