// SPDX-License-Identifier: Apache-2.0
#pragma once
// HEHPA plant model: pneumatic cylinder with external mass, hydraulic brake, proportional servo valve
// and pressure-control valve. The equations are those of docs/model.md section 1 (the one
// consistent reading of the paper's eq. 1-10); SI units, gauge pressures (tank = 0).
//
// State x (the paper's chi_1..chi_8):
//   x_P   piston position [m]            v_P   piston velocity [m/s]
//   x_SV  servo spool position [m]       dx_SV servo spool velocity [m/s]   (x_SV > 0: P->B, < 0: B->T)
//   p_B   brake chamber pressure [Pa]    p_S   supply pressure at the servo valve inlet line [Pa]
//   x_PC  PC spool position [m]          dx_PC PC spool velocity [m/s]      (x_PC < 0 opens S->tank)
// Inputs: u_s [V], u_PC [V] (held over an I/O step), Phi_D [N] (a function of time).
//
// Helpers: sgn(v) = tanh(v / v_eps); ssqrt(dp) = dp / (dp^2 + dp_reg^2)^(1/4);
//   p_P = eta_H p_S (eta_mode constant) or p_S - 1.79 mu^.25 rho^.75 q_in^1.75 l_p1 / (pi^1.75 d_p^4.75);
//   G(v) = mu_d0 (n_v exp(-m_v v) + 1) a_B;  F_pn = a_P p_p2 - (a_P - a_R) p_p1;  M = m_P + m_L.
//
//   dx_P/dt  = v_P
//   M dv_P/dt = F_pn - G(v_P) p_B sgn(v_P) - b_P v_P - K_L x_P
//               - sgn(v_P) (F_fc0 + F_fs0 exp(-|v_P| / c_s)) - Phi_D                         (1, 2)
//   dx_SV/dt = dx_SV
//   d dx_SV/dt = omega_SV^2 (K_U u_s - x_SV - lambda_f F_f) - 2 xi_SV omega_SV dx_SV         (6)
//       F_f = 2 lambda_1 dp C_d3^2 A_o cos(theta_v), A_o = 2 D_S x_SV asin(H_S / D_S),          (7)
//       dp = |p_P - p_B| (x_SV >= 0), |p_B - p_T| (x_SV < 0)
//   dp_B/dt  = beta_E / V_B (q_A - q_B)                                                      (5, 8, 9)
//       q_A = C_d3 w_SV clamp(x_SV, 0, chi_SV_max) sqrt(2/rho_H) ssqrt(p_P - p_B)
//       q_B = C_d4 w_SV clamp(-x_SV, 0, chi_SV_max) sqrt(2/rho_H) ssqrt(p_B - p_T)
//   dp_S/dt  = beta_E / V_S (q_in - q_A - q_PC)                                              (3)
//       q_in = C_d1 A_F sqrt(2/rho_H) ssqrt(p_h1 - p_S)
//       q_PC = C_d2 pi D_PC clamp(-x_PC, 0, chi_PC_max) sqrt(1/rho_H) ssqrt(p_S - p_h3)
//   dx_PC/dt = dx_PC
//   m_PC d dx_PC/dt = -b_PC dx_PC - c_PC x_PC + (pi/4) C_f D_PC^2 (p_S - p_h3) - m_PC K_PC u_PC  (4)
//
// Everything here is a pure function of (t, state, inputs, parameters): no I/O, no globals, no state.
// The model is autonomous given its inputs; t is kept in the signatures so time-varying parameters
// and forces fit the same shape.

#include <array>
#include <string_view>

#include <Eigen/Core>

#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/signals.h"

namespace hehpa::emulator {

inline constexpr int kStateSize = 8;
using PlantState = Eigen::Matrix<double, kStateSize, 1>;
using PlantJacobian = Eigen::Matrix<double, kStateSize, kStateSize>;  // column-major, as SUNDIALS

/// Indices into PlantState.
enum StateIndex : int {
  kPistonPosition = 0,                ///< x_P [m]
  kPistonVelocity = 1,                ///< v_P [m/s]
  kServoSpoolPosition = 2,            ///< x_SV [m]
  kServoSpoolVelocity = 3,            ///< dx_SV [m/s]
  kBrakeChamberPressure = 4,          ///< p_B [Pa]
  kSupplyPressure = 5,                ///< p_S [Pa]
  kPressureControlSpoolPosition = 6,  ///< x_PC [m]
  kPressureControlSpoolVelocity = 7,  ///< dx_PC [m/s]
};

/// The spec's name and unit of each state, as trace columns use them.
inline constexpr std::array<std::string_view, kStateSize> kStateNames = {"x_P", "v_P", "x_SV", "dx_SV",
                                                                         "p_B", "p_S", "x_PC", "dx_PC"};
inline constexpr std::array<std::string_view, kStateSize> kStateUnits = {"m",  "m/s", "m", "m/s",
                                                                         "Pa", "Pa",  "m", "m/s"};

/// Everything the right-hand side needs besides state and parameters.
struct PlantInputs {
  ValveInputs valves;
  double Phi_D = 0;  ///< composite disturbance force [N]; positive decelerates
};

/// Derived quantities at one (state, inputs): what sensors and traces report besides the state.
struct PlantOutputs {
  double a_P = 0;              ///< piston acceleration dv_P/dt [m/s^2]
  double p_P = 0;              ///< pressure at the servo valve P port [Pa]
  double q_A = 0;              ///< servo valve flow P -> B [m^3/s]
  double q_B = 0;              ///< servo valve flow B -> T [m^3/s]
  double q_in = 0;             ///< flow controller inflow [m^3/s]
  double q_PC = 0;             ///< pressure-control valve flow S -> tank [m^3/s]
  double F_f = 0;              ///< steady flow force on the servo spool [N]
  double brake_force = 0;      ///< G(v_P) p_B sgn(v_P) [N]
  double pneumatic_force = 0;  ///< F_pn [N]
  double friction_force = 0;   ///< sgn(v_P) (F_fc0 + F_fs0 exp(-|v_P|/c_s)) [N]
};

/// The plant model of one parameter set: the parameters and the constants derived from them,
/// computed once. Immutable: every member is a pure function of its arguments.
class PlantModel {
 public:
  explicit PlantModel(const PlantParameters& parameters);
  const PlantParameters& parameters() const { return p_; }

  /// Time derivatives of the state (eq. 1-9).
  PlantState Derivatives(double t, const PlantState& x, const PlantInputs& u) const;
  /// Analytic Jacobian d(dx/dt)/dx.
  PlantJacobian Jacobian(double t, const PlantState& x, const PlantInputs& u) const;
  /// Derived outputs (acceleration, flows, forces).
  PlantOutputs Outputs(double t, const PlantState& x, const PlantInputs& u) const;

  // The pieces of the model a model-based controller uses.
  /// M = m_P + m_L [kg].
  double MovingMass() const { return moving_mass_; }
  /// F_pn = a_P p_p2 - (a_P - a_R) p_p1 [N].
  double PneumaticForce() const { return pneumatic_force_; }
  /// G(v) = mu_d0 (n_v exp(-m_v v) + 1) a_B [m^2].
  double BrakeFrictionGain(double v_P) const;
  /// F_fc0 + F_fs0 exp(-|v| / c_s), without its sign [N].
  double PistonFrictionMagnitude(double v_P) const;
  /// Flow controller inflow q_in(p_S) [m^3/s].
  double FlowControllerInflow(double p_S) const;
  /// Pressure at the servo valve P port, p_P(p_S) [Pa].
  double ValveInletPressure(double p_S) const;
  /// Steady flow force F_f of eq. 7 [N].
  double SpoolFlowForce(double x_SV, double p_B, double p_S) const;
  /// The displacement F_f causes in eq. 6: lambda_f F_f (F_f itself when literal, 0 when off) [m].
  double SpoolFlowForceDisplacement(double x_SV, double p_B, double p_S) const;
  /// Servo valve flow P -> B, q_A [m^3/s].
  double ServoValveFillFlow(double x_SV, double p_B, double p_S) const;
  /// Pressure-control valve flow per metre of opening, q_PC / clamp(-x_PC, 0, chi_PC_max) [m^2/s].
  double ReliefFlowPerOpening(double p_S) const;

  struct Terms;  // the intermediate quantities of one evaluation (defined in plant_model.cpp)

 private:
  // Inlined into each caller, so the right-hand side skips the slopes only the Jacobian reads.
  [[gnu::always_inline]] inline Terms EvaluateTerms(const PlantState& x) const;
  PlantState DerivativesFromTerms(const Terms& t, const PlantState& x, const PlantInputs& u) const;

  PlantParameters p_;
  // Constants derived from p_.
  double moving_mass_;
  double pneumatic_force_;
  double fill_orifice_;     ///< C_d3 w_SV sqrt(2/rho_H): q_A = this * opening * ssqrt(dp)
  double vent_orifice_;     ///< C_d4 w_SV sqrt(2/rho_H)
  double relief_orifice_;   ///< C_d2 pi D_PC sqrt(1/rho_H)
  double inflow_orifice_;   ///< C_d1 A_F sqrt(2/rho_H)
  double flow_force_gain_;  ///< F_f = this * x_SV * dp
  double flow_force_compliance_;
  double blasius_loss_;      ///< pipe loss = this * q^1.75
  double pc_pressure_gain_;  ///< (pi/4) C_f D_PC^2 / m_PC
};

/// The ideal (noise-free, instantaneous) measurement of the state: what every sensor reads before a
/// sensor model is applied.
PlantMeasurement IdealMeasurement(const PlantState& x, const PlantOutputs& outputs);

/// The initial state of a run (docs/model.md section 1): piston at x0 moving at v0, spools at rest at
/// zero, p_B = pB0, p_S = pS0, and x_PC at the opening that holds p_S with no servo flow (q_in = q_PC).
PlantState InitialState(const PlantParameters& p, const InitialConditions& s);

}  // namespace hehpa::emulator
