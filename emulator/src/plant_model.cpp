// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/plant_model.h"

#include <numbers>
#include <algorithm>
#include <cmath>

namespace hehpa::emulator {
namespace {

// A function value and its derivative with respect to its one argument.
struct Slope {
  double value;
  double derivative;
};

double SignOf(double x) { return static_cast<double>((x > 0) - (x < 0)); }

// tanh(v / v_eps) from one exp: glibc's tanh goes through expm1 and costs ~7x an exp, on a path
// every right-hand side takes. Near 0, 1 - e loses relative accuracy but keeps an absolute error
// below 1e-16, all that a sign function needs. From 2 |v| / v_eps = 40 on, (1 - e) / (1 + e) rounds
// to exactly 1: no exp is needed there (the piston moves faster than 20 v_eps most of a run).
Slope TanhSign(double v, double v_eps) {
  const double twice_ratio = 2.0 * std::abs(v) / v_eps;
  if (twice_ratio >= 40.0) return {std::copysign(1.0, v), 0.0};
  const double e = std::exp(-twice_ratio);
  const double s = std::copysign((1.0 - e) / (1.0 + e), v);
  return {s, (1.0 - s * s) / v_eps};
}

// ssqrt(dp) = dp (dp^2 + r^2)^(-1/4); d/d dp = (dp^2/2 + r^2) (dp^2 + r^2)^(-5/4).
Slope SignedSqrtSlope(double dp, double reg) {
  const double s = dp * dp + reg * reg;
  const double quarter_power = std::sqrt(std::sqrt(s));
  return {dp / quarter_power, (0.5 * dp * dp + reg * reg) / (s * quarter_power)};
}

// clamp(x, 0, max) with its derivative (1 strictly inside, 0 at and beyond the ends).
Slope Opening(double x, double max) {
  if (x <= 0) return {0.0, 0.0};
  if (x >= max) return {max, 0.0};
  return {x, 1.0};
}

double FlowForceCompliance(const PlantParameters& p) {
  switch (p.flow_force_mode) {
    case FlowForceMode::kCompliance: return p.lambda_f;
    case FlowForceMode::kLiteral: return 1.0;
    case FlowForceMode::kOff: return 0.0;
  }
  return 0.0;
}

}  // namespace

// Everything the right-hand side is built from, with the partial derivatives the Jacobian needs.
struct PlantModel::Terms {
  Slope sgn_v;        // sgn(v_P)
  Slope brake_gain;   // G(v_P)
  double brake_sign;  // sgn(v_P), or 1 without brake_sign
  double brake_sign_slope;
  Slope friction;  // F_fc0 + F_fs0 exp(-|v| / c_s)
  Slope inflow;    // q_in(p_S)
  Slope p_P;       // p_P(p_S)
  Slope opening_A, opening_B, opening_PC;
  Slope root_A;               // ssqrt(p_P - p_B)
  Slope root_B;               // ssqrt(p_B - p_T)
  Slope root_PC;              // ssqrt(p_S - p_h3)
  double flow_force_dp;       // dp of eq. 7
  double flow_force_dp_sign;  // derivative of |.| at its argument
};

PlantModel::PlantModel(const PlantParameters& parameters)
    : p_(parameters),
      moving_mass_(p_.m_P + p_.m_L),
      pneumatic_force_(p_.a_P * p_.p_p2 - (p_.a_P - p_.a_R) * p_.p_p1),
      fill_orifice_(p_.C_d3 * p_.w_SV * std::sqrt(2.0 / p_.rho_H)),
      vent_orifice_(p_.C_d4 * p_.w_SV * std::sqrt(2.0 / p_.rho_H)),
      relief_orifice_(p_.C_d2 * std::numbers::pi * p_.D_PC * std::sqrt(1.0 / p_.rho_H)),
      inflow_orifice_(p_.C_d1 * p_.A_F * std::sqrt(2.0 / p_.rho_H)),
      // F_f = 2 lambda_1 dp C_d3^2 A_o cos(theta_v), A_o = 2 D_S x_SV asin(H_S / D_S).
      flow_force_gain_(2.0 * p_.lambda_1 * p_.C_d3 * p_.C_d3 * 2.0 * p_.D_S * std::asin(p_.H_S / p_.D_S) *
                       std::cos(p_.theta_v * std::numbers::pi / 180.0)),
      flow_force_compliance_(FlowForceCompliance(p_)),
      // Blasius turbulent pipe loss 1.79 mu^.25 rho^.75 q^1.75 l / (pi^1.75 d^4.75) (the printed 4.57 is a typo).
      blasius_loss_(1.79 * std::pow(p_.mu_visc, 0.25) * std::pow(p_.rho_H, 0.75) * p_.l_p1 /
                    (std::pow(std::numbers::pi, 1.75) * std::pow(p_.d_p, 4.75))),
      pc_pressure_gain_(0.25 * std::numbers::pi * p_.C_f * p_.D_PC * p_.D_PC / p_.m_PC) {}

inline PlantModel::Terms PlantModel::EvaluateTerms(const PlantState& x) const {
  const PlantParameters& p = p_;
  Terms t;
  const double v = x[kPistonVelocity];
  const double x_SV = x[kServoSpoolPosition];
  const double p_B = x[kBrakeChamberPressure];
  const double p_S = x[kSupplyPressure];

  t.sgn_v = TanhSign(v, p.v_eps);
  const double speed_factor = p.mu_d0 * p.n_v * std::exp(-p.m_v * v) * p.a_B;
  t.brake_gain = {p.mu_d0 * p.a_B + speed_factor, -p.m_v * speed_factor};
  t.brake_sign = p.brake_sign ? t.sgn_v.value : 1.0;
  t.brake_sign_slope = p.brake_sign ? t.sgn_v.derivative : 0.0;
  const double stribeck = p.F_fs0 * std::exp(-std::abs(v) / p.c_s);
  t.friction = {p.F_fc0 + stribeck, -stribeck * SignOf(v) / p.c_s};

  const Slope inflow_root = SignedSqrtSlope(p.p_h1 - p_S, p.dp_reg);
  t.inflow = {inflow_orifice_ * inflow_root.value, -inflow_orifice_ * inflow_root.derivative};
  if (p.eta_mode == EtaMode::kConstant) {
    t.p_P = {p.eta_H * p_S, p.eta_H};
  } else {
    const double magnitude = std::abs(t.inflow.value);
    const double loss = blasius_loss_ * SignOf(t.inflow.value) * std::pow(magnitude, 1.75);
    const double dloss_dq = 1.75 * blasius_loss_ * std::pow(magnitude, 0.75);
    t.p_P = {p_S - loss, 1.0 - dloss_dq * t.inflow.derivative};
  }
  t.opening_A = Opening(x_SV, p.chi_SV_max);
  t.opening_B = Opening(-x_SV, p.chi_SV_max);
  t.opening_PC = Opening(-x[kPressureControlSpoolPosition], p.chi_PC_max);
  t.root_A = SignedSqrtSlope(t.p_P.value - p_B, p.dp_reg);
  t.root_B = SignedSqrtSlope(p_B - p.p_T, p.dp_reg);
  t.root_PC = SignedSqrtSlope(p_S - p.p_h3, p.dp_reg);

  const double dp_argument = x_SV >= 0 ? t.p_P.value - p_B : p_B - p.p_T;
  t.flow_force_dp = std::abs(dp_argument);
  t.flow_force_dp_sign = SignOf(dp_argument);
  return t;
}

PlantState PlantModel::DerivativesFromTerms(const Terms& t, const PlantState& x, const PlantInputs& u) const {
  const PlantParameters& p = p_;
  const double v = x[kPistonVelocity];
  const double x_SV = x[kServoSpoolPosition];
  const double p_B = x[kBrakeChamberPressure];
  const double q_A = fill_orifice_ * t.opening_A.value * t.root_A.value;
  const double q_B = vent_orifice_ * t.opening_B.value * t.root_B.value;
  const double q_PC = relief_orifice_ * t.opening_PC.value * t.root_PC.value;
  const double F_f = flow_force_gain_ * x_SV * t.flow_force_dp;

  PlantState dxdt;
  dxdt[kPistonPosition] = v;
  dxdt[kPistonVelocity] = (pneumatic_force_ - t.brake_gain.value * p_B * t.brake_sign - p.b_P * v -
                           p.K_L * x[kPistonPosition] - t.sgn_v.value * t.friction.value - u.Phi_D) /
                          moving_mass_;
  dxdt[kServoSpoolPosition] = x[kServoSpoolVelocity];
  dxdt[kServoSpoolVelocity] = p.omega_SV * p.omega_SV * (p.K_U * u.valves.u_s - x_SV - flow_force_compliance_ * F_f) -
                              2.0 * p.xi_SV * p.omega_SV * x[kServoSpoolVelocity];
  dxdt[kBrakeChamberPressure] = p.beta_E / p.V_B * (q_A - q_B);
  dxdt[kSupplyPressure] = p.beta_E / p.V_S * (t.inflow.value - q_A - q_PC);
  dxdt[kPressureControlSpoolPosition] = x[kPressureControlSpoolVelocity];
  dxdt[kPressureControlSpoolVelocity] =
      (-p.b_PC * x[kPressureControlSpoolVelocity] - p.c_PC * x[kPressureControlSpoolPosition]) / p.m_PC +
      pc_pressure_gain_ * (x[kSupplyPressure] - p.p_h3) - p.K_PC * u.valves.u_PC;
  return dxdt;
}

PlantState PlantModel::Derivatives(double /*t*/, const PlantState& x, const PlantInputs& u) const {
  return DerivativesFromTerms(EvaluateTerms(x), x, u);
}

PlantJacobian PlantModel::Jacobian(double /*t*/, const PlantState& x, const PlantInputs& /*u*/) const {
  const PlantParameters& p = p_;
  const Terms t = EvaluateTerms(x);
  const double x_SV = x[kServoSpoolPosition];
  const double p_B = x[kBrakeChamberPressure];
  const double M = moving_mass_;
  PlantJacobian J = PlantJacobian::Zero();

  J(kPistonPosition, kPistonVelocity) = 1.0;

  const double brake_force_dv =
      t.brake_gain.derivative * p_B * t.brake_sign + t.brake_gain.value * p_B * t.brake_sign_slope;
  const double friction_dv = t.sgn_v.derivative * t.friction.value + t.sgn_v.value * t.friction.derivative;
  J(kPistonVelocity, kPistonPosition) = -p.K_L / M;
  J(kPistonVelocity, kPistonVelocity) = -(brake_force_dv + p.b_P + friction_dv) / M;
  J(kPistonVelocity, kBrakeChamberPressure) = -t.brake_gain.value * t.brake_sign / M;

  J(kServoSpoolPosition, kServoSpoolVelocity) = 1.0;

  // F_f = k x_SV |arg|, arg = p_P(p_S) - p_B for x_SV >= 0, p_B - p_T otherwise.
  const double w2 = p.omega_SV * p.omega_SV;
  const double k = flow_force_gain_;
  const double dF_dx = k * t.flow_force_dp;
  const double dF_dpB = k * x_SV * t.flow_force_dp_sign * (x_SV >= 0 ? -1.0 : 1.0);
  const double dF_dpS = x_SV >= 0 ? k * x_SV * t.flow_force_dp_sign * t.p_P.derivative : 0.0;
  J(kServoSpoolVelocity, kServoSpoolPosition) = -w2 * (1.0 + flow_force_compliance_ * dF_dx);
  J(kServoSpoolVelocity, kServoSpoolVelocity) = -2.0 * p.xi_SV * p.omega_SV;
  J(kServoSpoolVelocity, kBrakeChamberPressure) = -w2 * flow_force_compliance_ * dF_dpB;
  J(kServoSpoolVelocity, kSupplyPressure) = -w2 * flow_force_compliance_ * dF_dpS;

  // Partials of the valve flows.
  const double dqA_dx = fill_orifice_ * t.opening_A.derivative * t.root_A.value;
  const double dqA_dpB = -fill_orifice_ * t.opening_A.value * t.root_A.derivative;
  const double dqA_dpS = fill_orifice_ * t.opening_A.value * t.root_A.derivative * t.p_P.derivative;
  const double dqB_dx = -vent_orifice_ * t.opening_B.derivative * t.root_B.value;
  const double dqB_dpB = vent_orifice_ * t.opening_B.value * t.root_B.derivative;
  const double dqPC_dxPC = -relief_orifice_ * t.opening_PC.derivative * t.root_PC.value;
  const double dqPC_dpS = relief_orifice_ * t.opening_PC.value * t.root_PC.derivative;

  const double brake_capacity = p.beta_E / p.V_B;
  J(kBrakeChamberPressure, kServoSpoolPosition) = brake_capacity * (dqA_dx - dqB_dx);
  J(kBrakeChamberPressure, kBrakeChamberPressure) = brake_capacity * (dqA_dpB - dqB_dpB);
  J(kBrakeChamberPressure, kSupplyPressure) = brake_capacity * dqA_dpS;

  const double supply_capacity = p.beta_E / p.V_S;
  J(kSupplyPressure, kServoSpoolPosition) = -supply_capacity * dqA_dx;
  J(kSupplyPressure, kBrakeChamberPressure) = -supply_capacity * dqA_dpB;
  J(kSupplyPressure, kSupplyPressure) = supply_capacity * (t.inflow.derivative - dqA_dpS - dqPC_dpS);
  J(kSupplyPressure, kPressureControlSpoolPosition) = -supply_capacity * dqPC_dxPC;

  J(kPressureControlSpoolPosition, kPressureControlSpoolVelocity) = 1.0;
  J(kPressureControlSpoolVelocity, kPressureControlSpoolPosition) = -p.c_PC / p.m_PC;
  J(kPressureControlSpoolVelocity, kPressureControlSpoolVelocity) = -p.b_PC / p.m_PC;
  J(kPressureControlSpoolVelocity, kSupplyPressure) = pc_pressure_gain_;
  return J;
}

PlantOutputs PlantModel::Outputs(double /*t*/, const PlantState& x, const PlantInputs& u) const {
  const Terms t = EvaluateTerms(x);
  PlantOutputs out;
  out.a_P = DerivativesFromTerms(t, x, u)[kPistonVelocity];
  out.p_P = t.p_P.value;
  out.q_A = fill_orifice_ * t.opening_A.value * t.root_A.value;
  out.q_B = vent_orifice_ * t.opening_B.value * t.root_B.value;
  out.q_in = t.inflow.value;
  out.q_PC = relief_orifice_ * t.opening_PC.value * t.root_PC.value;
  out.F_f = flow_force_gain_ * x[kServoSpoolPosition] * t.flow_force_dp;
  out.brake_force = t.brake_gain.value * x[kBrakeChamberPressure] * t.brake_sign;
  out.pneumatic_force = pneumatic_force_;
  out.friction_force = t.sgn_v.value * t.friction.value;
  return out;
}

double PlantModel::BrakeFrictionGain(double v_P) const {
  return p_.mu_d0 * (p_.n_v * std::exp(-p_.m_v * v_P) + 1.0) * p_.a_B;
}

double PlantModel::PistonFrictionMagnitude(double v_P) const {
  return p_.F_fc0 + p_.F_fs0 * std::exp(-std::abs(v_P) / p_.c_s);
}

namespace {
// A state with only the hydraulic components the valve helpers read.
PlantState HydraulicState(double x_SV, double p_B, double p_S) {
  PlantState x = PlantState::Zero();
  x[kServoSpoolPosition] = x_SV;
  x[kBrakeChamberPressure] = p_B;
  x[kSupplyPressure] = p_S;
  return x;
}
}  // namespace

double PlantModel::FlowControllerInflow(double p_S) const {
  return EvaluateTerms(HydraulicState(0, 0, p_S)).inflow.value;
}

double PlantModel::ValveInletPressure(double p_S) const { return EvaluateTerms(HydraulicState(0, 0, p_S)).p_P.value; }

double PlantModel::SpoolFlowForce(double x_SV, double p_B, double p_S) const {
  return flow_force_gain_ * x_SV * EvaluateTerms(HydraulicState(x_SV, p_B, p_S)).flow_force_dp;
}

double PlantModel::SpoolFlowForceDisplacement(double x_SV, double p_B, double p_S) const {
  return flow_force_compliance_ * SpoolFlowForce(x_SV, p_B, p_S);
}

double PlantModel::ServoValveFillFlow(double x_SV, double p_B, double p_S) const {
  const Terms t = EvaluateTerms(HydraulicState(x_SV, p_B, p_S));
  return fill_orifice_ * t.opening_A.value * t.root_A.value;
}

double PlantModel::ReliefFlowPerOpening(double p_S) const {
  return relief_orifice_ * SignedSqrtSlope(p_S - p_.p_h3, p_.dp_reg).value;
}

PlantMeasurement IdealMeasurement(const PlantState& x, const PlantOutputs& outputs) {
  PlantMeasurement y;
  y.a_P = outputs.a_P;
  y.v_P = x[kPistonVelocity];
  y.x_P = x[kPistonPosition];
  y.p_B = x[kBrakeChamberPressure];
  y.p_S = x[kSupplyPressure];
  y.x_SV = x[kServoSpoolPosition];
  y.dx_SV = x[kServoSpoolVelocity];
  y.x_PC = x[kPressureControlSpoolPosition];
  y.dx_PC = x[kPressureControlSpoolVelocity];
  return y;
}

PlantState InitialState(const PlantParameters& p, const InitialConditions& s) {
  PlantState x = PlantState::Zero();
  x[kPistonPosition] = s.x0;
  x[kPistonVelocity] = s.v0;
  x[kBrakeChamberPressure] = s.pB0;
  x[kSupplyPressure] = s.pS0;
  // q_in(pS0) = C_d2 pi D_PC (-x_PC) sqrt(1/rho_H) ssqrt(pS0 - p_h3), solved for x_PC.
  const PlantModel model(p);
  const double relief_per_opening = model.ReliefFlowPerOpening(s.pS0);
  const double inflow = model.FlowControllerInflow(s.pS0);
  if (relief_per_opening > 0 && inflow > 0) {
    x[kPressureControlSpoolPosition] = -std::min(inflow / relief_per_opening, p.chi_PC_max);
  }
  return x;
}

}  // namespace hehpa::emulator
