// SPDX-License-Identifier: Apache-2.0
// Physical facts of the plant model (docs/model.md section 1), and its analytic Jacobian.
#include <numbers>
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Eigenvalues>

#include "hehpa/emulator/plant_model.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/hil/parameter_set.h"
#include "test_support.h"

namespace hehpa {
namespace {

PlantParameters Plant() { return ReferencePlantParameters(); }

// A typical operating point of the sine run: moving at 0.3 m/s, brake at 45 bar, supply at 100 bar.
PlantState OperatingPoint() {
  PlantState x = PlantState::Zero();
  x[kPistonPosition] = 0.01;
  x[kPistonVelocity] = 0.3;
  x[kServoSpoolPosition] = 2e-5;
  x[kServoSpoolVelocity] = 0.01;
  x[kBrakeChamberPressure] = 45e5;
  x[kSupplyPressure] = 100e5;
  x[kPressureControlSpoolPosition] = -1.8e-4;
  x[kPressureControlSpoolVelocity] = -0.002;
  return x;
}

TEST(PlantModelTest, ClosedSpoolPassesNoFlow) {
  const PlantModel model(Plant());
  PlantState x = OperatingPoint();
  x[kServoSpoolPosition] = 0;
  const PlantOutputs out = model.Outputs(0, x, {});
  EXPECT_EQ(out.q_A, 0.0);
  EXPECT_EQ(out.q_B, 0.0);
  EXPECT_EQ(model.Derivatives(0, x, {})[kBrakeChamberPressure], 0.0);
  x[kPressureControlSpoolPosition] = 1e-4;  // x_PC >= 0: relief valve shut
  EXPECT_EQ(model.Outputs(0, x, {}).q_PC, 0.0);
}

TEST(PlantModelTest, BrakePressureRisesWhenSpoolOpensToSupplyAndFallsWhenOpenToTank) {
  const PlantModel model(Plant());
  PlantState x = OperatingPoint();
  for (const double opening : {1e-6, 5e-5, 3e-4}) {
    x[kServoSpoolPosition] = opening;
    EXPECT_GT(model.Derivatives(0, x, {})[kBrakeChamberPressure], 0) << opening;
    x[kServoSpoolPosition] = -opening;
    EXPECT_LT(model.Derivatives(0, x, {})[kBrakeChamberPressure], 0) << opening;
  }
  // Beyond the metering stroke the opening, hence the flow, saturates.
  x[kServoSpoolPosition] = 2 * Plant().chi_SV_max;
  const double saturated = model.Derivatives(0, x, {})[kBrakeChamberPressure];
  x[kServoSpoolPosition] = Plant().chi_SV_max;
  EXPECT_DOUBLE_EQ(model.Derivatives(0, x, {})[kBrakeChamberPressure], saturated);
}

TEST(PlantModelTest, FillFlowFollowsTheOrificeEquation) {
  // q_A = C_d3 w_SV x_SV sqrt(2 (p_P - p_B) / rho_H), away from the regularisation width (ssqrt
  // differs from sqrt by a factor (1 + dp_reg^2 / dp^2)^(1/4), 1 + 1e-8 here).
  const PlantParameters p = Plant();
  const PlantModel model(p);
  PlantState x = OperatingPoint();
  const double p_P = p.eta_H * x[kSupplyPressure];
  const double expected =
      p.C_d3 * p.w_SV * x[kServoSpoolPosition] * std::sqrt(2 * (p_P - x[kBrakeChamberPressure]) / p.rho_H);
  EXPECT_NEAR(model.Outputs(0, x, {}).q_A, expected, 1e-7 * expected);
}

TEST(PlantModelTest, BrakePressureForAnAccelerationIsTheForceBalanceOfEquation1) {
  // Eq. 1 at rest in acceleration a: p_B = (F_pn - b v - K x - F_fric(v) - Phi_D - M a) / G(v),
  // written out here from the parameters, independent of the model's code.
  const PlantParameters p = Plant();
  const double v = 0.3, x_P = 0.01, a = 6.0, Phi_D = 800;
  const double F_pn = p.a_P * p.p_p2 - (p.a_P - p.a_R) * p.p_p1;
  const double friction = p.F_fc0 + p.F_fs0 * std::exp(-v / p.c_s);
  const double G = p.mu_d0 * (p.n_v * std::exp(-p.m_v * v) + 1) * p.a_B;
  const double M = p.m_P + p.m_L;
  const double p_B = (F_pn - p.b_P * v - p.K_L * x_P - friction - Phi_D - M * a) / G;
  EXPECT_NEAR(p_B, 45e5, 1.5e5);  // Assumption 02: about 45 bar at 6 m/s^2

  PlantState x = OperatingPoint();
  x[kPistonPosition] = x_P;
  x[kPistonVelocity] = v;
  x[kBrakeChamberPressure] = p_B;
  PlantInputs u;
  u.Phi_D = Phi_D;
  // sgn(v) is tanh(v / v_eps): at 0.3 m/s it is 1 to within 1e-200.
  EXPECT_NEAR(PlantModel(p).Derivatives(0, x, u)[kPistonVelocity], a, 1e-9);
}

TEST(PlantModelTest, BrakeFrictionOpposesTheMotionInBothDirections) {
  const PlantModel model(Plant());
  PlantState x = OperatingPoint();
  const auto force = [&](double v, double p_B) {
    x[kPistonVelocity] = v;
    x[kBrakeChamberPressure] = p_B;
    return model.Outputs(0, x, {}).brake_force;
  };
  EXPECT_GT(force(0.3, 45e5), 0);   // decelerates a piston moving forward
  EXPECT_LT(force(-0.3, 45e5), 0);  // and one moving back (brake_sign)
  EXPECT_GT(force(0.3, 60e5), force(0.3, 45e5));
  // More brake pressure, less acceleration.
  x[kPistonVelocity] = 0.3;
  x[kBrakeChamberPressure] = 40e5;
  const double a_low_brake = model.Derivatives(0, x, {})[kPistonVelocity];
  x[kBrakeChamberPressure] = 50e5;
  EXPECT_LT(model.Derivatives(0, x, {})[kPistonVelocity], a_low_brake);
}

TEST(PlantModelTest, InitialPressureControlOpeningHoldsTheSupplyPressure) {
  // q_in(pS0) = q_PC(x_PC0) with the servo valve closed, so dp_S/dt = 0 at t = 0.
  const ParameterSet set = ReferenceParameters();
  const PlantModel model(set.plant);
  const PlantState x = InitialState(set.plant, InitialConditionsOf(set.scenario));
  EXPECT_LT(x[kPressureControlSpoolPosition], 0);  // open towards tank
  const PlantOutputs out = model.Outputs(0, x, {});
  EXPECT_NEAR(out.q_PC, out.q_in, 1e-12 * out.q_in);
  EXPECT_NEAR(out.q_in, set.plant.Q_F, 1e-3 * set.plant.Q_F);  // A_F was sized for Q_F at p_ST
  EXPECT_NEAR(model.Derivatives(0, x, {})[kSupplyPressure], 0.0, 1e-3);
}

TEST(PlantModelTest, SupplyEquilibriumHoldsOpenLoop) {
  // With the servo valve closed and the PC valve held at the voltage that balances spring, pressure
  // force and solenoid at x_PC0 (eq. 4 at rest), p_S stays at p_ST.
  const ParameterSet set = ReferenceParameters();
  const PlantParameters& p = set.plant;
  const PlantState x0 = InitialState(p, InitialConditionsOf(set.scenario));
  const double x_PC0 = x0[kPressureControlSpoolPosition];
  const double u_PC =
      (-p.c_PC * x_PC0 + 0.25 * std::numbers::pi * p.C_f * p.D_PC * p.D_PC * (set.scenario.pS0 - p.p_h3)) /
      (p.m_PC * p.K_PC);
  PlantRuntime runtime(p, set.solver, 100'000, x0);
  runtime.SetValveInputs({0.0, u_PC});
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(runtime.Step().ok());
  EXPECT_NEAR(runtime.state()[kSupplyPressure], set.plant.p_ST, 100.0);  // within 1 mbar after 0.1 s
  EXPECT_NEAR(runtime.state()[kPressureControlSpoolPosition], x_PC0, 1e-9);
}

TEST(PlantModelTest, ServoSpoolSettlesAtGainTimesVoltage) {
  const ParameterSet set = ReferenceParameters();
  PlantRuntime runtime(set.plant, set.solver, 100'000, InitialState(set.plant, InitialConditionsOf(set.scenario)));
  runtime.SetValveInputs({5.0, 5.0});
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(runtime.Step().ok());  // 20 ms >> 1 / (xi omega) = 1.2 ms
  // K_U u: the flow force lambda_f F_f vanishes once the open valve has filled the brake to p_P.
  EXPECT_NEAR(runtime.state()[kServoSpoolPosition], set.plant.K_U * 5.0, 0.001 * set.plant.K_U * 5.0);
  EXPECT_NEAR(runtime.state()[kBrakeChamberPressure], set.plant.eta_H * runtime.state()[kSupplyPressure], 0.5e5);
}

// Eigenvalues of the Jacobian, computed on D^-1 J D with D the states' typical magnitudes: the raw
// matrix spans 1e-9..1e13 and an unbalanced eigen-solve of it returns spurious modes.
Eigen::VectorXcd Eigenvalues(const PlantJacobian& J) {
  const PlantState d = (PlantState() << 1e-2, 1e-1, 1e-5, 1e-2, 1e6, 1e6, 1e-4, 1e-1).finished();
  const PlantJacobian balanced = d.cwiseInverse().asDiagonal() * J * d.asDiagonal();
  return Eigen::EigenSolver<Eigen::MatrixXd>(balanced).eigenvalues();
}
double LargestModulus(const PlantJacobian& J) { return Eigenvalues(J).cwiseAbs().maxCoeff(); }
double MostNegativeRealPart(const PlantJacobian& J) { return Eigenvalues(J).real().minCoeff(); }

TEST(PlantModelTest, StiffnessMatchesTheSpecInTheCornersFaultsReach) {
  const PlantModel model(Plant());
  // Typical operating point: the servo spool pair, |lambda| = omega_SV = 1160 1/s ("about 1.2e3").
  const double nominal = LargestModulus(model.Jacobian(0, OperatingPoint(), {}));
  EXPECT_NEAR(nominal, Plant().omega_SV, 0.05 * Plant().omega_SV);
  for (const auto& l : Eigenvalues(model.Jacobian(0, OperatingPoint(), {}))) EXPECT_LT(l.real(), 0);  // stable
  // p_B close to p_P (0.1 bar below, valve open): about -5e4 1/s.
  PlantState near_supply = OperatingPoint();
  near_supply[kServoSpoolPosition] = 3e-4;
  near_supply[kBrakeChamberPressure] = Plant().eta_H * near_supply[kSupplyPressure] - 0.1e5;
  EXPECT_LT(MostNegativeRealPart(model.Jacobian(0, near_supply, {})), -3e4);
  // Piston stuck under the brake (|v| << v_eps): about -7e4 1/s.
  PlantState stuck = OperatingPoint();
  stuck[kPistonVelocity] = 1e-6;
  stuck[kBrakeChamberPressure] = 60e5;
  const double stuck_rate = MostNegativeRealPart(model.Jacobian(0, stuck, {}));
  EXPECT_LT(stuck_rate, -5e4);
  EXPECT_GT(stuck_rate, -1e5);
}

struct JacobianCase {
  const char* name;
  PlantState x;
  PlantParameters p;
};

std::vector<JacobianCase> JacobianCases() {
  std::vector<JacobianCase> cases;
  const PlantParameters nominal = Plant();
  cases.push_back({"operating point", OperatingPoint(), nominal});
  PlantState venting = OperatingPoint();
  venting[kServoSpoolPosition] = -4e-5;
  venting[kServoSpoolVelocity] = -0.02;
  cases.push_back({"venting to tank", venting, nominal});
  PlantState near_supply = OperatingPoint();
  near_supply[kServoSpoolPosition] = 3e-4;
  near_supply[kBrakeChamberPressure] = nominal.eta_H * near_supply[kSupplyPressure] - 0.3e5;
  cases.push_back({"p_B close to p_P", near_supply, nominal});
  PlantState stuck = OperatingPoint();
  stuck[kPistonVelocity] = 2e-4;  // inside the tanh width v_eps = 1 mm/s
  stuck[kBrakeChamberPressure] = 60e5;
  cases.push_back({"piston stuck under the brake", stuck, nominal});
  PlantState reversing = OperatingPoint();
  reversing[kPistonVelocity] = -0.05;
  cases.push_back({"piston moving back", reversing, nominal});
  PlantParameters blasius = nominal;
  blasius.eta_mode = EtaMode::kBlasius;
  cases.push_back({"Blasius pipe loss", OperatingPoint(), blasius});
  PlantParameters literal = nominal;
  literal.flow_force_mode = FlowForceMode::kLiteral;
  cases.push_back({"literal flow force", OperatingPoint(), literal});
  PlantParameters no_brake_sign = nominal;
  no_brake_sign.brake_sign = false;
  cases.push_back({"brake without sgn(v)", stuck, no_brake_sign});
  return cases;
}

TEST(PlantModelTest, AnalyticJacobianMatchesCentralDifferences) {
  for (const JacobianCase& c : JacobianCases()) {
    const PlantModel model(c.p);
    const PlantInputs u{{1.5, 4.0}, 300.0};
    const PlantJacobian analytic = model.Jacobian(0, c.x, u);
    // Steps small against each state's scale, and against the non-smooth points (the clamps at 0 and
    // the metering stroke, the tanh width): the cases stay away from those.
    const PlantState scale = (PlantState() << 1e-2, 1e-2, 1e-5, 1e-3, 1e5, 1e5, 1e-5, 1e-3).finished();
    for (int j = 0; j < kStateSize; ++j) {
      const double h = 1e-6 * std::max(std::abs(c.x[j]), scale[j]);
      PlantState plus = c.x, minus = c.x;
      plus[j] += h;
      minus[j] -= h;
      const PlantState numeric = (model.Derivatives(0, plus, u) - model.Derivatives(0, minus, u)) / (2 * h);
      for (int i = 0; i < kStateSize; ++i) {
        // Tolerance relative to the largest entry of the row (the rows mix very different units).
        const double row_scale = std::max(analytic.row(i).cwiseAbs().maxCoeff(), 1e-12);
        EXPECT_NEAR(analytic(i, j), numeric[i], 1e-6 * row_scale) << c.name << ": d(dx" << i << ")/dx" << j;
      }
    }
  }
}

TEST(PlantModelTest, JacobianIsIndependentOfTheHeldInputs) {
  // The inputs enter the right-hand side additively (u_s, u_PC, Phi_D), so the state Jacobian is the
  // same for any inputs: the solver may keep it across an input change.
  const PlantModel model(Plant());
  EXPECT_EQ(model.Jacobian(0, OperatingPoint(), {}), model.Jacobian(0, OperatingPoint(), {{9, 1}, 2500}));
}

}  // namespace
}  // namespace hehpa
