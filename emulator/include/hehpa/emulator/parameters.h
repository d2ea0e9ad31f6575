// SPDX-License-Identifier: Apache-2.0
#pragma once
// The emulator's sections of the parameter file: the plant (docs/model.md section 1), the solver
// settings and the sensors. Field names are the parameter keys, which are the paper's symbols as
// docs/model.md reads them, so a parameter dump compares key by key with the paper. The controller's
// section is controller_ref's, the run's set-up (section "scenario") is profiles', and the whole set
// is hil's (hil/parameter_set.h).
//
// Values, units, valid ranges, sources and notes live in one data file, params/hehpa_reference.json,
// compiled in: it is both the built-in default set and the schema every other parameter file and
// every --set override is validated against (parameter_schema.h). SI units throughout; pressures are
// gauge (tank = 0).

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "hehpa/emulator/channels.h"
#include "hehpa/emulator/parameter_schema.h"

namespace hehpa::emulator {

/// How the pressure at the servo valve's P port follows the supply pressure.
enum class EtaMode {
  kConstant,  ///< p_P = eta_H p_S
  kBlasius,   ///< p_P = p_S - Blasius pipe loss of the inflow q_in (diameter exponent 4.75)
};

/// How the steady flow force F_f of eq. 7 enters the spool equation 6.
enum class FlowForceMode {
  kCompliance,  ///< lambda_f F_f (lambda_f read as a spool compliance in m/N)
  kLiteral,     ///< F_f added to metres as printed (SI); for studying the paper's text only
  kOff,         ///< no flow force
};

/// The integrator of the plant over one I/O step.
enum class IntegrationMethod {
  kRos34pw2,  ///< fixed-step Rosenbrock-W (Rang & Angermann's ROS34PW2): the same work every step
  kCvode,     ///< SUNDIALS CVODE, variable-step BDF with error control: the offline reference
};

/// How CVODE solves its Newton systems.
enum class LinearSolverKind {
  kEigenDense,     ///< fixed-size Eigen LU through CVodeSetLinSysFn
  kSundialsDense,  ///< SUNDIALS' SUNLinSol_Dense with CVodeSetJacFn
};

struct PlantParameters {
  // Piston, load and friction (eq. 1-2).
  double m_P = 0;    ///< piston mass [kg]
  double m_L = 0;    ///< external load mass [kg]
  double b_P = 0;    ///< viscous piston/damper friction [N s/m]
  double K_L = 0;    ///< equivalent load stiffness [N/m]
  double F_fc0 = 0;  ///< Coulomb friction [N]
  double F_fs0 = 0;  ///< static (Stribeck excess) friction [N]
  double c_s = 0;    ///< Stribeck velocity [m/s]
  double a_P = 0;    ///< effective piston area, cap side [m^2]
  double a_R = 0;    ///< rod cross-section [m^2]
  double a_B = 0;    ///< brake pad effective area [m^2]
  double mu_d0 = 0;  ///< steady brake friction coefficient [-]
  double mu_d1 = 0;  ///< printed, used in no equation [-]
  double n_v = 0;    ///< friction-speed multiplication factor [-]
  double m_v = 0;    ///< friction-speed exponent coefficient [s/m]
  double p_p2 = 0;   ///< cap-side air pressure, constant [Pa]
  double p_p1 = 0;   ///< rod-side air pressure, constant [Pa]
  // Hydraulics (eq. 3, 5, 8-10).
  double rho_H = 0;   ///< oil density [kg/m^3]
  double beta_E = 0;  ///< effective bulk modulus [Pa]
  double V_B = 0;     ///< brake chamber volume [m^3]
  double V_S = 0;     ///< supply line oil volume [m^3]
  double C_d1 = 0;    ///< flow controller discharge coefficient [-]
  double C_d2 = 0;    ///< pressure-control valve discharge coefficient [-]
  double C_d3 = 0;    ///< servo valve P->B discharge coefficient [-]
  double C_d4 = 0;    ///< servo valve B->T discharge coefficient [-]
  double p_h1 = 0;    ///< accumulator pressure upstream of the flow controller [Pa]
  double Q_F = 0;     ///< flow that sized A_F (documentation of the derivation) [m^3/s]
  double A_F = 0;     ///< flow controller orifice area [m^2]
  double p_h3 = 0;    ///< pressure-control valve outlet pressure [Pa]
  double p_T = 0;     ///< tank pressure [Pa]
  double p_ST = 0;    ///< desired supply pressure [Pa]
  double eta_H = 0;   ///< hydraulic efficiency: p_P = eta_H p_S [-]
  EtaMode eta_mode = EtaMode::kConstant;
  double l_p1 = 0;     ///< pipe length S -> servo valve [m]
  double d_p = 0;      ///< pipe inner diameter [m]
  double mu_visc = 0;  ///< oil dynamic viscosity [Pa s]
  // Servo valve (eq. 6-9).
  double w_SV = 0;      ///< orifice perimeter pi D_SV [m]
  double omega_SV = 0;  ///< natural frequency [rad/s]
  double xi_SV = 0;     ///< damping ratio [-]
  double K_U = 0;       ///< spool gain [m/V]
  double D_S = 0;       ///< spool diameter [m]
  double H_S = 0;       ///< outlet port height [m]
  double lambda_1 = 0;  ///< flow-force adjustment coefficient [-]
  double lambda_f = 0;  ///< spool compliance [m/N]
  FlowForceMode flow_force_mode = FlowForceMode::kCompliance;
  double theta_v = 0;     ///< jet angle [deg]
  double A_S = 0;         ///< printed, used in no equation [m]
  double chi_SV_max = 0;  ///< metering stroke: flows saturate beyond it [m]
  double u_s_min = 0;     ///< servo valve command range [V]
  double u_s_max = 0;     ///< [V]
  // Pressure-control valve (eq. 4).
  double D_PC = 0;        ///< spool diameter [m]
  double m_PC = 0;        ///< spool + armature mass [kg]
  double c_PC = 0;        ///< return spring stiffness [N/m]
  double b_PC = 0;        ///< damping [N s/m]
  double C_f = 0;         ///< fluid-force coefficient [-]
  double K_PC = 0;        ///< input gain [m/(s^2 V)]
  double chi_PC_max = 0;  ///< metering stroke [m]
  double u_PC_min = 0;    ///< command range [V]
  double u_PC_max = 0;    ///< [V]
  // Regularisation of the non-smooth terms, so the solver sees a smooth right-hand side.
  double v_eps = 0;        ///< sgn(v) = tanh(v / v_eps) [m/s]
  bool brake_sign = true;  ///< multiply the brake friction by sgn(v_P)
  double dp_reg = 0;       ///< signed square root width at zero pressure drop [Pa]
};

/// Integrator settings (product settings, not the paper's). The tolerances are CVODE's error control
/// and the scale of the fixed-step method's accuracy monitor.
struct SolverParameters {
  IntegrationMethod method = IntegrationMethod::kRos34pw2;
  int substeps = 3;             ///< ROS34PW2 substeps per plant step
  double accuracy_limit = 1.0;  ///< error estimate (in tolerances) above which a step is a warning
  double reltol = 0;
  double abstol_x_P = 0, abstol_v_P = 0, abstol_x_SV = 0, abstol_dx_SV = 0;
  double abstol_p_B = 0, abstol_p_S = 0, abstol_x_PC = 0, abstol_dx_PC = 0;
  int max_internal_steps = 0;  ///< CVodeSetMaxNumSteps, per I/O step
  int max_order = 0;           ///< CVodeSetMaxOrd
  LinearSolverKind linear_solver = LinearSolverKind::kEigenDense;
  bool restart_on_input_change = true;  ///< CVodeReInit where a held input changes
};

/// One sensor channel: what stands between the true value and the reading. Ideal by default.
struct SensorChannelParameters {
  int period_steps = 1;  ///< I/O steps between samples (held in between)
  double noise = 0;      ///< standard deviation of Gaussian noise [unit of the signal]
  double quantum = 0;    ///< quantization step, 0: none
  double min = -1e15;    ///< measuring range, saturates
  double max = 1e15;
  int latency_steps = 0;  ///< steps between sampling and reporting
};

/// The sensor channels' settings, in the order of kSensorChannels.
struct SensorParameters {
  int seed = 1;
  std::array<SensorChannelParameters, kSensorChannelCount> channels;
};

/// The plant's initial state, from the run's set-up (profiles' `scenario` section).
struct InitialConditions {
  double x0 = 0;   ///< piston position [m]
  double v0 = 0;   ///< piston velocity [m/s]
  double pB0 = 0;  ///< brake pressure [Pa]
  double pS0 = 0;  ///< supply pressure [Pa]
};

// The sections the emulator declares: each struct's fields with their keys, in file order.
void VisitFields(PlantParameters& p, FieldVisitor& v);
void VisitFields(SolverParameters& p, FieldVisitor& v);
void VisitFields(SensorParameters& p, FieldVisitor& v);

/// The schemas of the sections "plant", "solver" and "sensors" (from the reference file).
const SectionSchema& PlantSection();
const SectionSchema& SolverSection();
const SectionSchema& SensorSection();

/// The reference values of each section (params/hehpa_reference.json, compiled in).
PlantParameters ReferencePlantParameters();
SolverParameters ReferenceSolverParameters();
SensorParameters ReferenceSensorParameters();

/// The real-valued plant parameter `key` ("mu_d0" or "plant.mu_d0"), for faults that change it at
/// run time. Throws ConfigError, naming `origin`, if the plant has no real-valued key of that name.
double& RealPlantParameter(PlantParameters& plant, std::string_view key, const std::string& origin);

/// Assigns `value` to the real-valued plant parameter `key`, with the checks of a parameter file
/// (finite, within the schema's range). Throws ConfigError naming `origin`, the key and the value.
void SetRealPlantParameter(PlantParameters& plant, std::string_view key, double value, const std::string& origin);

/// The constraints between keys of the plant and the sensors (ranges of single keys are checked on
/// assignment). Throws ConfigError naming both keys and values.
void ValidatePlantParameters(const PlantParameters& plant);
void ValidateSensorParameters(const SensorParameters& sensors);

std::string_view ToString(EtaMode mode);
std::string_view ToString(FlowForceMode mode);
std::string_view ToString(LinearSolverKind kind);
std::string_view ToString(IntegrationMethod method);

}  // namespace hehpa::emulator
