#pragma once
// The parameter set of a run: plant (docs/model.md section 1), reference controller (section 2), scenario
// (section 3) and solver settings. Field names are the parameter keys, which are the paper's
// symbols as docs/model.md reads them, so a parameter dump compares key by key with the paper.
//
// The values, units, valid ranges, sources and notes live in one data file,
// profiles/params/hehpa_reference.json, compiled into the binary: it is both the built-in default
// set and the schema every other parameter file and every --set override is validated against.
// SI units throughout; pressures are gauge (tank = 0).

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/emulator/channels.h"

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

struct ControllerParameters {
  double T_s = 0;               ///< control period [s]
  bool ismc_zero_init = true;   ///< start each ISMC integral so that zeta(0) = 0
  bool raw_ref_B = true;        ///< brake ISMC tracks the raw p_BT; only dp_BT/dt is filtered
  // Phase 3: piston FTSMC -> p_BT.
  int alpha_P = 0, gamma_P = 0;  ///< terminal exponent alpha/gamma [-]
  double beta1_P = 0;            ///< surface slope [1/s]
  double eref_P = 0;             ///< error where the terminal term equals the linear one [m]
  double mu1_P = 0;              ///< linear reaching gain [1/s]
  double eps_P = 0;              ///< power-rate exponent [-]
  double zref_P = 0;             ///< sets mu2_P = mu1_P zref_P^(1 - eps_P) [m/s]
  double mu3_P = 0;              ///< switching gain [m/s^2]
  double bl_P = 0;               ///< switching boundary layer [m/s]
  double emin_P = 0;             ///< floor on |e| in |e|^(r-1) [m]
  double pBT_min = 0;            ///< lower clamp of p_BT [Pa]
  double pBT_margin = 0;         ///< p_BT <= p_P - pBT_margin [Pa]
  // Phase 2: brake ISMC -> chi_SVT.
  double wf_B = 0;     ///< command filter on p_BT [rad/s]
  double beta_iB = 0;  ///< integral coefficient [1/s]
  double mu1_B = 0;    ///< |zeta|^1/2 gain [Pa^0.5/s]
  double mu2_B = 0;    ///< switching gain [Pa/s]
  double bl_B = 0;     ///< boundary layer [Pa]
  // Phase 1: servo spool FTSMC -> u_s.
  double wf_SV = 0;     ///< command filter on chi_SVT [rad/s]
  double chiT_max = 0;  ///< clamp of chi_SVT [m]
  int alpha_SV = 0, gamma_SV = 0;
  double beta1_SV = 0, eref_SV = 0, mu1_SV = 0, eps_SV = 0, zref_SV = 0, mu3_SV = 0, bl_SV = 0,
         emin_SV = 0;
  // Supply loop: ISMC on p_S -> chi_PCT, FTSMC on the PC spool -> u_PC.
  double beta_iS = 0, mu1_S = 0, mu2_S = 0, bl_S = 0;
  double wf_PC = 0;
  int alpha_PC = 0, gamma_PC = 0;
  double beta1_PC = 0, eref_PC = 0, mu1_PC = 0, eps_PC = 0, zref_PC = 0, mu3_PC = 0, bl_PC = 0,
         emin_PC = 0;
};

struct ScenarioParameters {
  double t_end = 0;  ///< run duration [s]
  double x0 = 0;     ///< initial piston position [m]
  double v0 = 0;     ///< initial piston velocity [m/s]
  double pB0 = 0;    ///< initial brake pressure [Pa]
  double pS0 = 0;    ///< initial supply pressure [Pa]
  // Sinusoid a_T = sin_A0 + sin_A1 sin(2 pi sin_f t).
  double sin_A0 = 0, sin_A1 = 0, sin_f = 0;
  // Pulse between pulse_base and pulse_peak with raised-cosine edges.
  double pulse_base = 0, pulse_peak = 0, pulse_t_on = 0, pulse_t_off = 0, pulse_t_rise = 0;
  // Composite disturbance Phi_D: raised-cosine trapezoid.
  double dist_amp = 0, dist_t0 = 0, dist_t_rise = 0, dist_hold = 0;
};

/// CVODE settings (product settings, not the paper's).
struct SolverParameters {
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
  int period_steps = 1;    ///< I/O steps between samples (held in between)
  double noise = 0;        ///< standard deviation of Gaussian noise [unit of the signal]
  double quantum = 0;      ///< quantization step, 0: none
  double min = -1e15;      ///< measuring range, saturates
  double max = 1e15;
  int latency_steps = 0;   ///< steps between sampling and reporting
};

/// The sensor channels' settings, in the order of kSensorChannels.
struct SensorParameters {
  int seed = 1;
  std::array<SensorChannelParameters, kSensorChannelCount> channels;
};

struct ParameterSet {
  PlantParameters plant;
  ControllerParameters controller;
  ScenarioParameters scenario;
  SolverParameters solver;
  SensorParameters sensors;
};

/// What the schema says of one parameter key.
struct ParameterInfo {
  enum class Kind { kReal, kInteger, kBoolean, kChoice };
  std::string section;
  std::string key;
  Kind kind = Kind::kReal;
  std::string unit;
  std::string range;                 ///< as written, e.g. "(0, 1e4]"; empty for booleans/choices
  std::vector<std::string> choices;  ///< for kChoice
  std::string source;
  std::string note;
};

/// The built-in reference set (profiles/params/hehpa_reference.json, compiled in).
ParameterSet ReferenceParameters();

/// Every key of the schema, in file order.
const std::vector<ParameterInfo>& ParameterSchema();

/// Applies a parameter file over `set`. The file has the layout of the reference file: sections
/// (plant, controller, scenario, solver, sensors) of keys, each either a bare value or an object with
/// "value" and optionally "unit" (must match the schema), "range" (must match), "source", "note".
/// Keys a file leaves out keep their value. Throws ConfigError naming the file, key and value.
void ApplyParameterFile(ParameterSet& set, const std::string& path);

/// Applies one "key=value" override (key alone or "section.key"). Throws ConfigError.
void ApplyParameterOverride(ParameterSet& set, std::string_view assignment);

/// The real-valued parameter `key` ("mu_d0" or "plant.mu_d0") of `set`, for faults that change it at
/// run time. Throws ConfigError, naming `origin`, if no real-valued parameter has that key.
double& RealParameter(ParameterSet& set, std::string_view key, const std::string& origin);

/// Assigns `value` to the real-valued parameter `key`, with the checks of a parameter file (finite,
/// within the schema's range). Throws ConfigError naming `origin`, the key and the value.
void SetRealParameter(ParameterSet& set, std::string_view key, double value, const std::string& origin);

/// Checks the constraints between keys (ranges of single keys are checked on assignment).
/// Throws ConfigError naming both keys and values.
void ValidateParameterSet(const ParameterSet& set);

/// The parameters of a run: the reference set, then the file (if any), the "key=value" overrides in
/// order and the duration (scenario.t_end, if given); validated. Throws ConfigError.
ParameterSet LoadParameterSet(const std::string& parameter_file, const std::vector<std::string>& overrides,
                              std::optional<double> t_end_s = std::nullopt);

/// {section: {key: value}} in SI, in schema order.
nlohmann::ordered_json ParameterSetToJson(const ParameterSet& set);

std::string_view ToString(EtaMode mode);
std::string_view ToString(FlowForceMode mode);
std::string_view ToString(LinearSolverKind kind);

}  // namespace hehpa::emulator
