// SPDX-License-Identifier: Apache-2.0
#include "rosenbrock_w.h"

#include <cmath>
#include <utility>

#include <Eigen/LU>

namespace hehpa::emulator::detail {
namespace {

using Matrix4 = Eigen::Matrix4d;
using Row4 = Eigen::RowVector4d;

// The published tableau (Rang & Angermann 2005, table "ROS34PW2"): x_next = x + sum b_i k_i with
//   (I - h gamma J) k_i = h f(t + alpha_i h, x + sum_j A_ij k_j) + h J sum_j Gamma_ij k_j.
constexpr double kGamma = 4.3586652150845900e-01;
Matrix4 PublishedA() {
  Matrix4 a = Matrix4::Zero();
  a(1, 0) = 8.7173304301691801e-01;
  a(2, 0) = 8.4457060015369423e-01;
  a(2, 1) = -1.1299064236484185e-01;
  a(3, 2) = 1.0;
  return a;
}
Matrix4 PublishedGamma() {
  Matrix4 g = Matrix4::Identity() * kGamma;
  g(1, 0) = -8.7173304301691801e-01;
  g(2, 0) = -9.0338057013044082e-01;
  g(2, 1) = 5.4180672388095326e-02;
  g(3, 0) = 2.4212380706095346e-01;
  g(3, 1) = -1.2232505839045147e+00;
  g(3, 2) = 5.4526025533510214e-01;
  return g;
}
const Row4 kB{2.4212380706095346e-01, -1.2232505839045147e+00, 1.5452602553351020e+00, 4.3586652150845900e-01};
const Row4 kBEmbedded{3.7810903145819369e-01, -9.6042292212423178e-02, 5.0000000000000000e-01, 2.1793326075422950e-01};

// A sign change of `after` against `before` (0 counts as positive: the orifice opens past it).
bool SignChanged(double before, double after) { return (before < 0) != (after < 0); }
// |x| crossed `limit` in either direction.
bool LimitCrossed(double before, double after, double limit) {
  return (before < -limit || before > limit) != (after < -limit || after > limit);
}

}  // namespace

namespace {
template <int n>
bool GaussJordanInPlace(Eigen::Matrix<double, n, n, Eigen::RowMajor>& a) {
  int pivot_row[n];
  for (int k = 0; k < n; ++k) {
    int pivot = k;
    double largest = std::abs(a(k, k));
    for (int i = k + 1; i < n; ++i) {
      if (std::abs(a(i, k)) > largest) {
        largest = std::abs(a(i, k));
        pivot = i;
      }
    }
    if (!(largest > 0)) return false;  // singular, or nan
    if (pivot != k) a.row(k).swap(a.row(pivot));
    pivot_row[k] = pivot;
    const double inverse = 1.0 / a(k, k);
    a(k, k) = 1.0;
    a.row(k) *= inverse;
    for (int i = 0; i < n; ++i) {
      if (i == k) continue;
      const double factor = a(i, k);
      a(i, k) = 0.0;
      a.row(i) -= factor * a.row(k);
    }
  }
  // Row swaps of the matrix are column swaps of its inverse, undone in reverse order.
  for (int k = n - 1; k >= 0; --k) {
    if (pivot_row[k] != k) a.col(k).swap(a.col(pivot_row[k]));
  }
  return true;
}
}  // namespace

bool InvertInPlace(SquareMatrix& a) { return GaussJordanInPlace<kStateSize>(a); }

namespace {
using HydraulicMatrix = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

// The hydraulic block D of W in the state's order x_SV, dx_SV, p_B, p_S, x_PC, dx_PC (0..5 here). Its
// rows 0 and 4 are kinematic (x' = dx: only D00, D01 and D44, D45), and the model's other zeros:
// dx_SV' reads neither PC spool state, p_B' neither dx_SV nor the PC spool, p_S' neither velocity,
// dx_PC' neither servo spool state nor p_B. Exactly zero in every W the model gives.
bool HasHydraulicStructure(const HydraulicMatrix& d) {
  static_assert(kServoSpoolPosition == 2 && kServoSpoolVelocity == 3 && kBrakeChamberPressure == 4 &&
                    kSupplyPressure == 5 && kPressureControlSpoolPosition == 6 && kPressureControlSpoolVelocity == 7,
                "the hydraulic states follow the piston's in this order");
  constexpr int kZeros[][2] = {{0, 2}, {0, 3}, {0, 4}, {0, 5}, {1, 4}, {1, 5}, {2, 1}, {2, 4}, {2, 5},
                               {3, 1}, {3, 5}, {4, 0}, {4, 1}, {4, 2}, {4, 3}, {5, 0}, {5, 1}, {5, 2}};
  for (const auto& [i, j] : kZeros) {
    if (d(i, j) != 0.0) return false;
  }
  return d(0, 0) != 0.0 && d(4, 4) != 0.0;
}

// D^-1 through its kinematic rows: x0 = (b0 - D01 x1) / D00 and x4 = (b4 - D45 x5) / D44 put into the
// other four rows leave a 4x4 system M y = T b in y = (x1, x2, x3, x5), inverted by Gauss-Jordan;
// then D^-1 = [rows of x0, x4 from y; M^-1 T]. About a third of the 6x6 elimination's work.
bool InvertHydraulicBlock(HydraulicMatrix& d) {
  constexpr int kReduced[4] = {1, 2, 3, 5};  // the rows and unknowns of M
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m;
  Eigen::Vector4d from_b0, from_b4;  // T's columns 0 and 4: -D_i0 / D00, -D_i4 / D44
  for (int r = 0; r < 4; ++r) {
    const int i = kReduced[r];
    for (int s = 0; s < 4; ++s) m(r, s) = d(i, kReduced[s]);
    m(r, 0) -= d(i, 0) * d(0, 1) / d(0, 0);
    m(r, 3) -= d(i, 4) * d(4, 5) / d(4, 4);
    from_b0[r] = -d(i, 0) / d(0, 0);
    from_b4[r] = -d(i, 4) / d(4, 4);
  }
  if (!GaussJordanInPlace<4>(m)) return false;
  const Eigen::Vector4d column0 = m * from_b0, column4 = m * from_b4;
  HydraulicMatrix inverse;
  for (int r = 0; r < 4; ++r) {
    const int i = kReduced[r];
    inverse(i, 0) = column0[r];
    inverse(i, 4) = column4[r];
    for (int s = 0; s < 4; ++s) inverse(i, kReduced[s]) = m(r, s);
  }
  inverse.row(0) = -d(0, 1) / d(0, 0) * inverse.row(1);
  inverse(0, 0) += 1.0 / d(0, 0);
  inverse.row(4) = -d(4, 5) / d(4, 4) * inverse.row(5);
  inverse(4, 4) += 1.0 / d(4, 4);
  d = inverse;
  return true;
}
}  // namespace

bool InvertW(SquareMatrix& w) {
  constexpr int np = 2, nh = kStateSize - np;  // (x_P, v_P), then the six hydraulic states
  static_assert(kPistonPosition == 0 && kPistonVelocity == 1, "the piston block leads the state");
  if (!w.block<nh, np>(np, 0).isZero(0.0)) return InvertInPlace(w);
  // W = [A B; 0 D]: W^-1 = [A^-1, -A^-1 B D^-1; 0, D^-1], a 6x6 and a 2x2 inversion.
  HydraulicMatrix d = w.block<nh, nh>(np, np);
  if (!(HasHydraulicStructure(d) ? InvertHydraulicBlock(d) : GaussJordanInPlace<nh>(d))) return false;
  const Eigen::Matrix2d a = w.block<np, np>(0, 0);
  const double determinant = a.determinant();
  if (!(determinant != 0) || !std::isfinite(determinant)) return false;
  const Eigen::Matrix2d a_inverse = a.inverse();
  const Eigen::Matrix<double, np, nh> b = w.block<np, nh>(0, np);
  w.block<np, np>(0, 0) = a_inverse;
  w.block<np, nh>(0, np).noalias() = -(a_inverse * b) * d;
  w.block<nh, np>(np, 0).setZero();
  w.block<nh, nh>(np, np) = d;
  return true;
}

Ros34pw2::Ros34pw2() : gamma_(kGamma) {
  const Matrix4 a = PublishedA();
  const Matrix4 gamma_inverse = PublishedGamma().inverse();
  const Matrix4 a_transformed = a * gamma_inverse;
  const Matrix4 c_transformed = Matrix4::Identity() / kGamma - gamma_inverse;
  const Row4 m = kB * gamma_inverse;
  const Row4 error = (kB - kBEmbedded) * gamma_inverse;
  for (int i = 0; i < kStages; ++i) {
    alpha_[i] = a.row(i).sum();
    m_[i] = m[i];
    error_weight_[i] = error[i];
    for (int j = 0; j < kStages; ++j) {
      a_[i][j] = j < i ? a_transformed(i, j) : 0.0;
      c_[i][j] = j < i ? c_transformed(i, j) : 0.0;
    }
  }
}

FixedStepResult Ros34pw2::Advance(const PlantModel& model, const ExternalForce* force, const ValveInputs& valves,
                                  double t, double step, int substeps, const PlantState& weights, PlantState& x) const {
  const auto inputs_at = [&](double time) { return PlantInputs{valves, force ? force->ForceAt(time) : 0.0}; };
  const double h = step / substeps;
  const PlantJacobian jacobian = model.Jacobian(t, x, inputs_at(t));
  // W^-1 explicitly: with 4 or more solves per factorization its products are cheaper than LU solves.
  SquareMatrix w_inverse = SquareMatrix::Identity() * (1.0 / (h * gamma_)) - jacobian;
  const bool invertible = InvertW(w_inverse);
  // Column-major for the products: u = sum_j column_j rhs_j, packed multiply-adds, no horizontal sums.
  const PlantJacobian w_inverse_columns = w_inverse;
  const auto solve = [&w_inverse_columns](const PlantState& rhs) {
    PlantState u = w_inverse_columns.col(0) * rhs[0];
    for (int j = 1; j < kStateSize; ++j) u += w_inverse_columns.col(j) * rhs[j];
    return u;
  };

  FixedStepResult result;
  const PlantParameters& p = model.parameters();
  double c_over_h[kStages][kStages];
  for (int i = 0; i < kStages; ++i) {
    for (int j = 0; j < kStages; ++j) c_over_h[i][j] = c_[i][j] / h;
  }
  PlantState state = x;
  PlantState u[kStages];
  for (int s = 0; s < substeps; ++s) {
    const double t_substep = t + s * h;
    for (int i = 0; i < kStages; ++i) {  // a constant trip count: unrolled
      PlantState stage_state = state;
      for (int j = 0; j < i; ++j) stage_state += a_[i][j] * u[j];
      const double t_stage = t_substep + alpha_[i] * h;
      PlantState rhs = model.Derivatives(t_stage, stage_state, inputs_at(t_stage));
      for (int j = 0; j < i; ++j) rhs += c_over_h[i][j] * u[j];
      u[i] = solve(rhs);
    }
    PlantState next = state;
    PlantState error = PlantState::Zero();
    for (int i = 0; i < kStages; ++i) {
      next += m_[i] * u[i];
      error += error_weight_[i] * u[i];
    }
    int worst = 0;
    const double estimate = error.cwiseAbs().cwiseProduct(weights).maxCoeff(&worst);
    if (estimate > result.error_estimate) {
      result.error_estimate = estimate;
      result.worst_state = worst;
    }
    result.corners |= CornersCrossed(p, state, next);
    state = next;
  }
  result.finite = invertible && state.allFinite();
  if (result.finite) x = state;
  return result;
}

unsigned CornersCrossed(const PlantParameters& p, const PlantState& before, const PlantState& after) {
  unsigned corners = 0;
  if (SignChanged(before[kServoSpoolPosition], after[kServoSpoolPosition]) ||
      SignChanged(before[kPressureControlSpoolPosition], after[kPressureControlSpoolPosition])) {
    corners |= kSpoolZeroCrossing;
  }
  if (LimitCrossed(before[kServoSpoolPosition], after[kServoSpoolPosition], p.chi_SV_max) ||
      LimitCrossed(before[kPressureControlSpoolPosition], after[kPressureControlSpoolPosition], p.chi_PC_max)) {
    corners |= kSpoolStrokeLimit;
  }
  if (SignChanged(before[kPistonVelocity], after[kPistonVelocity])) corners |= kPistonReversal;
  return corners;
}

}  // namespace hehpa::emulator::detail
