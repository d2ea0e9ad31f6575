// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/parameters.h"

#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::emulator {
namespace embedded {
std::string_view ReferenceParametersJson();  // generated from params/hehpa_reference.json
}  // namespace embedded

namespace {

// The file's names of each enumerator, in the enumeration's order.
template <class E>
std::span<const std::string_view> Names();
template <>
std::span<const std::string_view> Names<EtaMode>() {
  static constexpr std::array<std::string_view, 2> kNames = {"constant", "blasius"};
  return kNames;
}
template <>
std::span<const std::string_view> Names<FlowForceMode>() {
  static constexpr std::array<std::string_view, 3> kNames = {"compliance", "literal", "off"};
  return kNames;
}
template <>
std::span<const std::string_view> Names<IntegrationMethod>() {
  static constexpr std::array<std::string_view, 2> kNames = {"ros34pw2", "cvode"};
  return kNames;
}
template <>
std::span<const std::string_view> Names<LinearSolverKind>() {
  static constexpr std::array<std::string_view, 2> kNames = {"eigen_dense", "sundials_dense"};
  return kNames;
}

template <class E>
std::string_view EnumName(E value) {
  const auto names = Names<E>();
  const auto i = static_cast<std::size_t>(value);
  return i < names.size() ? names[i] : "?";
}

// "<channel>_period_steps" ... for each sensor channel, built once.
const std::array<std::array<std::string, 6>, kSensorChannelCount>& SensorKeys() {
  static const auto keys = [] {
    std::array<std::array<std::string, 6>, kSensorChannelCount> k;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const std::string n = kSensorChannels[i].name;
      k[i] = {n + "_period_steps", n + "_noise", n + "_quantum", n + "_min", n + "_max", n + "_latency_steps"};
    }
    return k;
  }();
  return keys;
}

}  // namespace

std::string_view ReferenceParameterFile() { return embedded::ReferenceParametersJson(); }

void VisitFields(PlantParameters& p, FieldVisitor& v) {
  v.Real("m_P", p.m_P);
  v.Real("m_L", p.m_L);
  v.Real("b_P", p.b_P);
  v.Real("K_L", p.K_L);
  v.Real("F_fc0", p.F_fc0);
  v.Real("F_fs0", p.F_fs0);
  v.Real("c_s", p.c_s);
  v.Real("a_P", p.a_P);
  v.Real("a_R", p.a_R);
  v.Real("a_B", p.a_B);
  v.Real("mu_d0", p.mu_d0);
  v.Real("mu_d1", p.mu_d1);
  v.Real("n_v", p.n_v);
  v.Real("m_v", p.m_v);
  v.Real("p_p2", p.p_p2);
  v.Real("p_p1", p.p_p1);
  v.Real("rho_H", p.rho_H);
  v.Real("beta_E", p.beta_E);
  v.Real("V_B", p.V_B);
  v.Real("V_S", p.V_S);
  v.Real("C_d1", p.C_d1);
  v.Real("C_d2", p.C_d2);
  v.Real("C_d3", p.C_d3);
  v.Real("C_d4", p.C_d4);
  v.Real("p_h1", p.p_h1);
  v.Real("Q_F", p.Q_F);
  v.Real("A_F", p.A_F);
  v.Real("p_h3", p.p_h3);
  v.Real("p_T", p.p_T);
  v.Real("p_ST", p.p_ST);
  v.Real("eta_H", p.eta_H);
  v.Choice("eta_mode", MakeChoiceField(p.eta_mode, Names<EtaMode>()));
  v.Real("l_p1", p.l_p1);
  v.Real("d_p", p.d_p);
  v.Real("mu_visc", p.mu_visc);
  v.Real("w_SV", p.w_SV);
  v.Real("omega_SV", p.omega_SV);
  v.Real("xi_SV", p.xi_SV);
  v.Real("K_U", p.K_U);
  v.Real("D_S", p.D_S);
  v.Real("H_S", p.H_S);
  v.Real("lambda_1", p.lambda_1);
  v.Real("lambda_f", p.lambda_f);
  v.Choice("flow_force_mode", MakeChoiceField(p.flow_force_mode, Names<FlowForceMode>()));
  v.Real("theta_v", p.theta_v);
  v.Real("A_S", p.A_S);
  v.Real("chi_SV_max", p.chi_SV_max);
  v.Real("u_s_min", p.u_s_min);
  v.Real("u_s_max", p.u_s_max);
  v.Real("D_PC", p.D_PC);
  v.Real("m_PC", p.m_PC);
  v.Real("c_PC", p.c_PC);
  v.Real("b_PC", p.b_PC);
  v.Real("C_f", p.C_f);
  v.Real("K_PC", p.K_PC);
  v.Real("chi_PC_max", p.chi_PC_max);
  v.Real("u_PC_min", p.u_PC_min);
  v.Real("u_PC_max", p.u_PC_max);
  v.Real("v_eps", p.v_eps);
  v.Boolean("brake_sign", p.brake_sign);
  v.Real("dp_reg", p.dp_reg);
}

void VisitFields(SolverParameters& p, FieldVisitor& v) {
  v.Choice("method", MakeChoiceField(p.method, Names<IntegrationMethod>()));
  v.Integer("substeps", p.substeps);
  v.Real("accuracy_limit", p.accuracy_limit);
  v.Real("reltol", p.reltol);
  v.Real("abstol_x_P", p.abstol_x_P);
  v.Real("abstol_v_P", p.abstol_v_P);
  v.Real("abstol_x_SV", p.abstol_x_SV);
  v.Real("abstol_dx_SV", p.abstol_dx_SV);
  v.Real("abstol_p_B", p.abstol_p_B);
  v.Real("abstol_p_S", p.abstol_p_S);
  v.Real("abstol_x_PC", p.abstol_x_PC);
  v.Real("abstol_dx_PC", p.abstol_dx_PC);
  v.Integer("max_internal_steps", p.max_internal_steps);
  v.Integer("max_order", p.max_order);
  v.Choice("linear_solver", MakeChoiceField(p.linear_solver, Names<LinearSolverKind>()));
  v.Boolean("restart_on_input_change", p.restart_on_input_change);
}

void VisitFields(SensorParameters& p, FieldVisitor& v) {
  v.Integer("seed", p.seed);
  const auto& keys = SensorKeys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    auto& channel = p.channels[i];
    v.Integer(keys[i][0].c_str(), channel.period_steps);
    v.Real(keys[i][1].c_str(), channel.noise);
    v.Real(keys[i][2].c_str(), channel.quantum);
    v.Real(keys[i][3].c_str(), channel.min);
    v.Real(keys[i][4].c_str(), channel.max);
    v.Integer(keys[i][5].c_str(), channel.latency_steps);
  }
}

const SectionSchema& PlantSection() {
  static const SectionSchema schema = BuildSectionSchema<PlantParameters>("plant");
  return schema;
}

const SectionSchema& SolverSection() {
  static const SectionSchema schema = BuildSectionSchema<SolverParameters>("solver");
  return schema;
}

const SectionSchema& SensorSection() {
  static const SectionSchema schema = BuildSectionSchema<SensorParameters>("sensors");
  return schema;
}

PlantParameters ReferencePlantParameters() { return ReferenceValues<PlantParameters>(PlantSection()); }

SolverParameters ReferenceSolverParameters() { return ReferenceValues<SolverParameters>(SolverSection()); }

SensorParameters ReferenceSensorParameters() { return ReferenceValues<SensorParameters>(SensorSection()); }

namespace {
const ParameterInfo& RealPlantEntry(std::string_view key, const std::string& origin) {
  std::string_view bare = key;
  if (const auto dot = key.find('.'); dot != std::string_view::npos) bare = key.substr(dot + 1);
  const ParameterInfo* info = PlantSection().Find(bare);
  if (info == nullptr || (bare != key && key.substr(0, key.find('.')) != "plant")) {
    throw ConfigError(origin + ": unknown parameter '" + std::string(key) + "'");
  }
  if (info->kind != ParameterInfo::Kind::kReal) {
    throw ConfigError(origin + ": parameter 'plant." + info->key + "' is not a real number and cannot be faulted");
  }
  return *info;
}
}  // namespace

double& RealPlantParameter(PlantParameters& plant, std::string_view key, const std::string& origin) {
  const ParameterInfo& info = RealPlantEntry(key, origin);
  return *PlantSection().RealField(Fields(plant), info.key);  // a real key of the section
}

void SetRealPlantParameter(PlantParameters& plant, std::string_view key, double value, const std::string& origin) {
  const ParameterInfo& info = RealPlantEntry(key, origin);
  PlantSection().Assign(Fields(plant), info, nlohmann::json(value), origin);
}

void ValidatePlantParameters(const PlantParameters& p) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw ConfigError("parameters: " + message);
  };
  const auto n = [](double x) { return FormatNumber(x); };
  require(p.a_R < p.a_P, "'plant.a_R' = " + n(p.a_R) + " must be below 'plant.a_P' = " + n(p.a_P));
  require(p.H_S <= p.D_S,
          "'plant.H_S' = " + n(p.H_S) + " must not exceed 'plant.D_S' = " + n(p.D_S) + " (asin(H_S / D_S) in eq. 7)");
  require(p.u_s_min < p.u_s_max,
          "'plant.u_s_min' = " + n(p.u_s_min) + " must be below 'plant.u_s_max' = " + n(p.u_s_max));
  require(p.u_PC_min < p.u_PC_max,
          "'plant.u_PC_min' = " + n(p.u_PC_min) + " must be below 'plant.u_PC_max' = " + n(p.u_PC_max));
  require(p.p_T < p.p_h1, "'plant.p_T' = " + n(p.p_T) + " must be below 'plant.p_h1' = " + n(p.p_h1));
}

void ValidateSensorParameters(const SensorParameters& sensors) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw ConfigError("parameters: " + message);
  };
  const auto n = [](double x) { return FormatNumber(x); };
  for (std::size_t i = 0; i < kSensorChannelCount; ++i) {
    const auto& channel = sensors.channels[i];
    const std::string name = kSensorChannels[i].name;
    require(channel.min < channel.max, "'sensors." + name + "_min' = " + n(channel.min) + " must be below 'sensors." +
                                           name + "_max' = " + n(channel.max));
  }
}

std::string_view ToString(EtaMode mode) { return EnumName(mode); }
std::string_view ToString(FlowForceMode mode) { return EnumName(mode); }
std::string_view ToString(LinearSolverKind kind) { return EnumName(kind); }
std::string_view ToString(IntegrationMethod method) { return EnumName(method); }

}  // namespace hehpa::emulator
