#include "hehpa/emulator/parameters.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <type_traits>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::emulator {
namespace embedded {
std::string_view ReferenceParametersJson();  // generated from profiles/params/hehpa_reference.json
}  // namespace embedded

namespace {

using json = nlohmann::ordered_json;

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

// The binding between keys and fields: visits every field of a ParameterSet with its section and key.
// It is the only place that lists the keys in code; the schema file holds everything else.
template <class Set, class Visitor>
void VisitParameters(Set& s, Visitor&& v) {
  auto& p = s.plant;
  v("plant", "m_P", p.m_P);
  v("plant", "m_L", p.m_L);
  v("plant", "b_P", p.b_P);
  v("plant", "K_L", p.K_L);
  v("plant", "F_fc0", p.F_fc0);
  v("plant", "F_fs0", p.F_fs0);
  v("plant", "c_s", p.c_s);
  v("plant", "a_P", p.a_P);
  v("plant", "a_R", p.a_R);
  v("plant", "a_B", p.a_B);
  v("plant", "mu_d0", p.mu_d0);
  v("plant", "mu_d1", p.mu_d1);
  v("plant", "n_v", p.n_v);
  v("plant", "m_v", p.m_v);
  v("plant", "p_p2", p.p_p2);
  v("plant", "p_p1", p.p_p1);
  v("plant", "rho_H", p.rho_H);
  v("plant", "beta_E", p.beta_E);
  v("plant", "V_B", p.V_B);
  v("plant", "V_S", p.V_S);
  v("plant", "C_d1", p.C_d1);
  v("plant", "C_d2", p.C_d2);
  v("plant", "C_d3", p.C_d3);
  v("plant", "C_d4", p.C_d4);
  v("plant", "p_h1", p.p_h1);
  v("plant", "Q_F", p.Q_F);
  v("plant", "A_F", p.A_F);
  v("plant", "p_h3", p.p_h3);
  v("plant", "p_T", p.p_T);
  v("plant", "p_ST", p.p_ST);
  v("plant", "eta_H", p.eta_H);
  v("plant", "eta_mode", p.eta_mode);
  v("plant", "l_p1", p.l_p1);
  v("plant", "d_p", p.d_p);
  v("plant", "mu_visc", p.mu_visc);
  v("plant", "w_SV", p.w_SV);
  v("plant", "omega_SV", p.omega_SV);
  v("plant", "xi_SV", p.xi_SV);
  v("plant", "K_U", p.K_U);
  v("plant", "D_S", p.D_S);
  v("plant", "H_S", p.H_S);
  v("plant", "lambda_1", p.lambda_1);
  v("plant", "lambda_f", p.lambda_f);
  v("plant", "flow_force_mode", p.flow_force_mode);
  v("plant", "theta_v", p.theta_v);
  v("plant", "A_S", p.A_S);
  v("plant", "chi_SV_max", p.chi_SV_max);
  v("plant", "u_s_min", p.u_s_min);
  v("plant", "u_s_max", p.u_s_max);
  v("plant", "D_PC", p.D_PC);
  v("plant", "m_PC", p.m_PC);
  v("plant", "c_PC", p.c_PC);
  v("plant", "b_PC", p.b_PC);
  v("plant", "C_f", p.C_f);
  v("plant", "K_PC", p.K_PC);
  v("plant", "chi_PC_max", p.chi_PC_max);
  v("plant", "u_PC_min", p.u_PC_min);
  v("plant", "u_PC_max", p.u_PC_max);
  v("plant", "v_eps", p.v_eps);
  v("plant", "brake_sign", p.brake_sign);
  v("plant", "dp_reg", p.dp_reg);

  auto& c = s.controller;
  v("controller", "T_s", c.T_s);
  v("controller", "ismc_zero_init", c.ismc_zero_init);
  v("controller", "raw_ref_B", c.raw_ref_B);
  v("controller", "alpha_P", c.alpha_P);
  v("controller", "gamma_P", c.gamma_P);
  v("controller", "beta1_P", c.beta1_P);
  v("controller", "eref_P", c.eref_P);
  v("controller", "mu1_P", c.mu1_P);
  v("controller", "eps_P", c.eps_P);
  v("controller", "zref_P", c.zref_P);
  v("controller", "mu3_P", c.mu3_P);
  v("controller", "bl_P", c.bl_P);
  v("controller", "emin_P", c.emin_P);
  v("controller", "pBT_min", c.pBT_min);
  v("controller", "pBT_margin", c.pBT_margin);
  v("controller", "wf_B", c.wf_B);
  v("controller", "beta_iB", c.beta_iB);
  v("controller", "mu1_B", c.mu1_B);
  v("controller", "mu2_B", c.mu2_B);
  v("controller", "bl_B", c.bl_B);
  v("controller", "wf_SV", c.wf_SV);
  v("controller", "chiT_max", c.chiT_max);
  v("controller", "alpha_SV", c.alpha_SV);
  v("controller", "gamma_SV", c.gamma_SV);
  v("controller", "beta1_SV", c.beta1_SV);
  v("controller", "eref_SV", c.eref_SV);
  v("controller", "mu1_SV", c.mu1_SV);
  v("controller", "eps_SV", c.eps_SV);
  v("controller", "zref_SV", c.zref_SV);
  v("controller", "mu3_SV", c.mu3_SV);
  v("controller", "bl_SV", c.bl_SV);
  v("controller", "emin_SV", c.emin_SV);
  v("controller", "beta_iS", c.beta_iS);
  v("controller", "mu1_S", c.mu1_S);
  v("controller", "mu2_S", c.mu2_S);
  v("controller", "bl_S", c.bl_S);
  v("controller", "wf_PC", c.wf_PC);
  v("controller", "alpha_PC", c.alpha_PC);
  v("controller", "gamma_PC", c.gamma_PC);
  v("controller", "beta1_PC", c.beta1_PC);
  v("controller", "eref_PC", c.eref_PC);
  v("controller", "mu1_PC", c.mu1_PC);
  v("controller", "eps_PC", c.eps_PC);
  v("controller", "zref_PC", c.zref_PC);
  v("controller", "mu3_PC", c.mu3_PC);
  v("controller", "bl_PC", c.bl_PC);
  v("controller", "emin_PC", c.emin_PC);

  auto& sc = s.scenario;
  v("scenario", "t_end", sc.t_end);
  v("scenario", "x0", sc.x0);
  v("scenario", "v0", sc.v0);
  v("scenario", "pB0", sc.pB0);
  v("scenario", "pS0", sc.pS0);
  v("scenario", "sin_A0", sc.sin_A0);
  v("scenario", "sin_A1", sc.sin_A1);
  v("scenario", "sin_f", sc.sin_f);
  v("scenario", "pulse_base", sc.pulse_base);
  v("scenario", "pulse_peak", sc.pulse_peak);
  v("scenario", "pulse_t_on", sc.pulse_t_on);
  v("scenario", "pulse_t_off", sc.pulse_t_off);
  v("scenario", "pulse_t_rise", sc.pulse_t_rise);
  v("scenario", "dist_amp", sc.dist_amp);
  v("scenario", "dist_t0", sc.dist_t0);
  v("scenario", "dist_t_rise", sc.dist_t_rise);
  v("scenario", "dist_hold", sc.dist_hold);

  auto& so = s.solver;
  v("solver", "reltol", so.reltol);
  v("solver", "abstol_x_P", so.abstol_x_P);
  v("solver", "abstol_v_P", so.abstol_v_P);
  v("solver", "abstol_x_SV", so.abstol_x_SV);
  v("solver", "abstol_dx_SV", so.abstol_dx_SV);
  v("solver", "abstol_p_B", so.abstol_p_B);
  v("solver", "abstol_p_S", so.abstol_p_S);
  v("solver", "abstol_x_PC", so.abstol_x_PC);
  v("solver", "abstol_dx_PC", so.abstol_dx_PC);
  v("solver", "max_internal_steps", so.max_internal_steps);
  v("solver", "max_order", so.max_order);
  v("solver", "linear_solver", so.linear_solver);
  v("solver", "restart_on_input_change", so.restart_on_input_change);

  auto& se = s.sensors;
  v("sensors", "seed", se.seed);
  const auto& keys = SensorKeys();
  for (std::size_t i = 0; i < keys.size(); ++i) {
    auto& channel = se.channels[i];
    v("sensors", keys[i][0].c_str(), channel.period_steps);
    v("sensors", keys[i][1].c_str(), channel.noise);
    v("sensors", keys[i][2].c_str(), channel.quantum);
    v("sensors", keys[i][3].c_str(), channel.min);
    v("sensors", keys[i][4].c_str(), channel.max);
    v("sensors", keys[i][5].c_str(), channel.latency_steps);
  }
}

template <class T>
constexpr ParameterInfo::Kind KindOf() {
  if constexpr (std::is_same_v<T, double>) return ParameterInfo::Kind::kReal;
  if constexpr (std::is_same_v<T, int>) return ParameterInfo::Kind::kInteger;
  if constexpr (std::is_same_v<T, bool>) return ParameterInfo::Kind::kBoolean;
  return ParameterInfo::Kind::kChoice;
}

struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_inclusive = true;
  bool hi_inclusive = true;
  bool Contains(double x) const {
    return (lo_inclusive ? x >= lo : x > lo) && (hi_inclusive ? x <= hi : x < hi);
  }
};

Interval ParseInterval(const std::string& text, const std::string& where) {
  const auto fail = [&]() -> Interval {
    throw std::logic_error("parameter schema: " + where + ": bad range '" + text + "'");
  };
  if (text.size() < 5) return fail();
  const char open = text.front(), close = text.back();
  const auto comma = text.find(',');
  if ((open != '[' && open != '(') || (close != ']' && close != ')') || comma == std::string::npos) {
    return fail();
  }
  const auto lo = ParseNumber(std::string_view(text).substr(1, comma - 1));
  const auto hi = ParseNumber(std::string_view(text).substr(comma + 1, text.size() - comma - 2));
  if (!lo || !hi || *lo > *hi) return fail();
  return Interval{*lo, *hi, open == '[', close == ']'};
}

template <class E>
struct EnumNames;
template <>
struct EnumNames<EtaMode> {
  static constexpr std::pair<EtaMode, std::string_view> kNames[] = {
      {EtaMode::kConstant, "constant"}, {EtaMode::kBlasius, "blasius"}};
};
template <>
struct EnumNames<FlowForceMode> {
  static constexpr std::pair<FlowForceMode, std::string_view> kNames[] = {
      {FlowForceMode::kCompliance, "compliance"},
      {FlowForceMode::kLiteral, "literal"},
      {FlowForceMode::kOff, "off"}};
};

template <>
struct EnumNames<LinearSolverKind> {
  static constexpr std::pair<LinearSolverKind, std::string_view> kNames[] = {
      {LinearSolverKind::kEigenDense, "eigen_dense"}, {LinearSolverKind::kSundialsDense, "sundials_dense"}};
};

struct SchemaEntry {
  ParameterInfo info;
  Interval interval;
  nlohmann::json default_value;
};

class Schema {
 public:
  Schema() {
    // std::map-backed JSON: lookups are cheap, and the order of the entries comes from the binding,
    // which lists the keys in the file's order.
    nlohmann::json document;
    try {
      document = nlohmann::json::parse(embedded::ReferenceParametersJson());
    } catch (const nlohmann::json::exception& e) {
      throw std::logic_error(std::string("reference parameter file is not valid JSON: ") + e.what());
    }
    std::size_t schema_keys = 0;
    for (const auto& [section, keys] : document.items()) {
      if (section.rfind('_', 0) != 0) schema_keys += keys.size();
    }
    ParameterSet probe;
    VisitParameters(probe, [&](const char* section, const char* key, auto& field) {
      using T = std::decay_t<decltype(field)>;
      const auto section_it = document.find(section);
      if (section_it == document.end() || !section_it->contains(key)) {
        throw std::logic_error(std::string("parameter schema has no entry ") + section + "." + key);
      }
      const nlohmann::json& entry = section_it->at(key);
      SchemaEntry e;
      e.info.section = section;
      e.info.key = key;
      e.info.kind = KindOf<T>();
      e.info.unit = entry.value("unit", "");
      e.info.range = entry.value("range", "");
      e.info.source = entry.value("source", "");
      e.info.note = entry.value("note", "");
      if (entry.contains("choices")) e.info.choices = entry.at("choices").get<std::vector<std::string>>();
      const bool needs_range = e.info.kind == ParameterInfo::Kind::kReal ||
                               e.info.kind == ParameterInfo::Kind::kInteger;
      if (needs_range == e.info.range.empty() ||
          (e.info.kind == ParameterInfo::Kind::kChoice) == e.info.choices.empty()) {
        throw std::logic_error(std::string("parameter schema: ") + section + "." + key +
                               ": range/choices do not fit its type");
      }
      if (!e.info.range.empty()) e.interval = ParseInterval(e.info.range, std::string(section) + "." + key);
      e.default_value = entry.at("value");
      index_[key] = entries_.size();
      entries_.push_back(std::move(e));
    });
    if (entries_.size() != schema_keys) {
      for (const auto& [section, keys] : document.items()) {
        for (const auto& [key, entry] : keys.items()) {
          if (section.rfind('_', 0) != 0 && Find(key) == nullptr) {
            throw std::logic_error("parameter schema entry " + section + "." + key + " is bound to no field");
          }
        }
      }
    }
    for (const auto& e : entries_) infos_.push_back(e.info);
  }

  const SchemaEntry* Find(std::string_view key) const {
    const auto it = index_.find(std::string(key));
    return it == index_.end() ? nullptr : &entries_[it->second];
  }
  const std::vector<ParameterInfo>& infos() const { return infos_; }
  bool HasSection(std::string_view section) const {
    for (const auto& e : entries_) {
      if (e.info.section == section) return true;
    }
    return false;
  }

 private:
  std::vector<SchemaEntry> entries_;
  std::map<std::string, std::size_t> index_;
  std::vector<ParameterInfo> infos_;
};

const Schema& GetSchema() {
  static const Schema schema;  // immutable after construction; C++ guarantees thread-safe init
  return schema;
}

std::string Qualified(const SchemaEntry& e) { return e.info.section + "." + e.info.key; }

std::string RangeText(const SchemaEntry& e) {
  return e.info.range + (e.info.unit.empty() || e.info.unit == "-" ? "" : " " + e.info.unit);
}

// Assigns a JSON value to one field, checking type, finiteness and range. `origin` says where the
// value came from ("parameter file 'x.json'", "--set m_P=3").
template <class T, class Json>
void AssignJson(T& field, const Json& value, const SchemaEntry& e, const std::string& origin) {
  const std::string name = "'" + Qualified(e) + "'";
  const auto bad_type = [&](const char* expected) {
    throw ConfigError(origin + ": " + name + " expects " + expected + ", got " + value.dump());
  };
  if constexpr (std::is_same_v<T, double>) {
    if (!value.is_number()) bad_type("a number");
    const double x = value.template get<double>();
    if (!std::isfinite(x)) throw ConfigError(origin + ": " + name + " = " + value.dump() + " is not finite");
    if (!e.interval.Contains(x)) {
      throw ConfigError(origin + ": " + name + " = " + FormatNumber(x) + " is out of range " + RangeText(e));
    }
    field = x;
  } else if constexpr (std::is_same_v<T, int>) {
    if (!value.is_number_integer()) bad_type("an integer");
    const auto x = value.template get<long long>();
    if (!e.interval.Contains(static_cast<double>(x))) {
      throw ConfigError(origin + ": " + name + " = " + std::to_string(x) + " is out of range " + RangeText(e));
    }
    field = static_cast<int>(x);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!value.is_boolean()) bad_type("true or false");
    field = value.template get<bool>();
  } else {
    if (!value.is_string()) bad_type("a string");
    const auto text = value.template get<std::string>();
    for (const auto& [enumerator, enum_name] : EnumNames<T>::kNames) {
      if (text == enum_name) {
        field = enumerator;
        return;
      }
    }
    std::string choices;
    for (const auto& c : e.info.choices) choices += (choices.empty() ? "" : ", ") + c;
    throw ConfigError(origin + ": " + name + " = '" + text + "' is not one of: " + choices);
  }
}

// Turns the text of a --set value into the JSON value it stands for, for the field's kind.
json JsonFromText(ParameterInfo::Kind kind, const std::string& text, const std::string& origin,
                  const std::string& name) {
  switch (kind) {
    case ParameterInfo::Kind::kReal: {
      const auto x = ParseNumber(text);
      if (!x) {
        if (text == "nan" || text == "NaN" || text == "-nan") {
          throw ConfigError(origin + ": " + name + " = " + text + " is not finite");
        }
        throw ConfigError(origin + ": " + name + " expects a number, got '" + text + "'");
      }
      if (!std::isfinite(*x)) throw ConfigError(origin + ": " + name + " = " + text + " is not finite");
      return *x;
    }
    case ParameterInfo::Kind::kInteger: {
      long long x = 0;
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
      if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
        throw ConfigError(origin + ": " + name + " expects an integer, got '" + text + "'");
      }
      return x;
    }
    case ParameterInfo::Kind::kBoolean:
      if (text == "true" || text == "on" || text == "1") return true;
      if (text == "false" || text == "off" || text == "0") return false;
      throw ConfigError(origin + ": " + name + " expects true or false, got '" + text + "'");
    case ParameterInfo::Kind::kChoice:
      return text;
  }
  return nullptr;
}

// Assigns `value` to the field bound to `key`.
template <class Json>
void AssignByKey(ParameterSet& set, const SchemaEntry& e, const Json& value, const std::string& origin) {
  VisitParameters(set, [&](const char*, const char* key, auto& field) {
    if (e.info.key == key) AssignJson(field, value, e, origin);
  });
}

}  // namespace

ParameterSet ReferenceParameters() {
  const Schema& schema = GetSchema();
  ParameterSet set;
  VisitParameters(set, [&](const char*, const char* key, auto& field) {
    const SchemaEntry& e = *schema.Find(key);
    AssignJson(field, e.default_value, e, "reference parameter file");
  });
  return set;
}

const std::vector<ParameterInfo>& ParameterSchema() { return GetSchema().infos(); }

void ApplyParameterFile(ParameterSet& set, const std::string& path) {
  const std::string origin = "parameter file '" + path + "'";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(origin + ": cannot open: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(origin + ": cannot read: " + std::strerror(errno));
  json document;
  try {
    document = json::parse(text.str());
  } catch (const json::exception& e) {  // parse errors, and numbers that overflow a double
    throw ConfigError(origin + ": not valid JSON: " + e.what());
  }
  if (!document.is_object()) throw ConfigError(origin + ": the top level must be an object of sections");
  const Schema& schema = GetSchema();
  for (const auto& [section, keys] : document.items()) {
    if (section.rfind('_', 0) == 0) continue;  // comments such as "_about"
    if (!schema.HasSection(section)) {
      throw ConfigError(origin + ": unknown section '" + section +
                        "' (sections: plant, controller, scenario, solver, sensors)");
    }
    if (!keys.is_object()) throw ConfigError(origin + ": section '" + section + "' must be an object");
    for (const auto& [key, entry] : keys.items()) {
      const SchemaEntry* e = schema.Find(key);
      if (e == nullptr || e->info.section != section) {
        throw ConfigError(origin + ": unknown key '" + section + "." + key + "'" +
                          (e ? " (it belongs to section '" + e->info.section + "')" : ""));
      }
      const std::string name = "'" + Qualified(*e) + "'";
      if (!entry.is_object()) {
        AssignByKey(set, *e, entry, origin);
        continue;
      }
      if (!entry.contains("value")) throw ConfigError(origin + ": " + name + " has no \"value\"");
      for (const auto& [field, field_value] : entry.items()) {
        if (field == "value" || field == "source" || field == "note" || field == "choices") continue;
        if (field == "unit") {
          if (!field_value.is_string() || field_value.get<std::string>() != e->info.unit) {
            throw ConfigError(origin + ": " + name + " has unit " + field_value.dump() + ", expected \"" +
                              e->info.unit + "\" (values are SI)");
          }
        } else if (field == "range") {
          if (!field_value.is_string() || field_value.get<std::string>() != e->info.range) {
            throw ConfigError(origin + ": " + name + " has range " + field_value.dump() +
                              ", but its valid range is fixed at \"" + e->info.range + "\"");
          }
        } else {
          throw ConfigError(origin + ": " + name + " has unknown field '" + field +
                            "' (fields: value, unit, range, source, note)");
        }
      }
      AssignByKey(set, *e, entry.at("value"), origin);
    }
  }
}

void ApplyParameterOverride(ParameterSet& set, std::string_view assignment) {
  const std::string origin = "--set " + std::string(assignment);
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos || equals == 0) {
    throw ConfigError(origin + ": expected key=value");
  }
  std::string key(assignment.substr(0, equals));
  const std::string text(assignment.substr(equals + 1));
  std::string section;
  if (const auto dot = key.find('.'); dot != std::string::npos) {
    section = key.substr(0, dot);
    key = key.substr(dot + 1);
  }
  const SchemaEntry* e = GetSchema().Find(key);
  if (e == nullptr || (!section.empty() && e->info.section != section)) {
    throw ConfigError(origin + ": unknown key '" + (section.empty() ? "" : section + ".") + key + "'");
  }
  AssignByKey(set, *e, JsonFromText(e->info.kind, text, origin, "'" + Qualified(*e) + "'"), origin);
}

namespace {
const SchemaEntry& RealEntry(std::string_view key, const std::string& origin) {
  std::string_view bare = key;
  if (const auto dot = key.find('.'); dot != std::string_view::npos) bare = key.substr(dot + 1);
  const SchemaEntry* e = GetSchema().Find(bare);
  if (e == nullptr || (bare != key && e->info.section != key.substr(0, key.find('.')))) {
    throw ConfigError(origin + ": unknown parameter '" + std::string(key) + "'");
  }
  if (e->info.kind != ParameterInfo::Kind::kReal) {
    throw ConfigError(origin + ": parameter '" + Qualified(*e) + "' is not a real number and cannot be faulted");
  }
  return *e;
}
}  // namespace

double& RealParameter(ParameterSet& set, std::string_view key, const std::string& origin) {
  const SchemaEntry& e = RealEntry(key, origin);
  double* found = nullptr;
  VisitParameters(set, [&](const char*, const char* name, auto& field) {
    if constexpr (std::is_same_v<std::decay_t<decltype(field)>, double>) {
      if (e.info.key == name) found = &field;
    }
  });
  return *found;  // RealEntry found a real key, and the binding covers every key
}

void SetRealParameter(ParameterSet& set, std::string_view key, double value, const std::string& origin) {
  const SchemaEntry& e = RealEntry(key, origin);
  AssignJson(RealParameter(set, key, origin), json(value), e, origin);
}

void ValidateParameterSet(const ParameterSet& set) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw ConfigError("parameters: " + message);
  };
  const auto n = [](double x) { return FormatNumber(x); };
  const auto& p = set.plant;
  require(p.a_R < p.a_P, "'plant.a_R' = " + n(p.a_R) + " must be below 'plant.a_P' = " + n(p.a_P));
  require(p.H_S <= p.D_S, "'plant.H_S' = " + n(p.H_S) + " must not exceed 'plant.D_S' = " + n(p.D_S) +
                              " (asin(H_S / D_S) in eq. 7)");
  require(p.u_s_min < p.u_s_max,
          "'plant.u_s_min' = " + n(p.u_s_min) + " must be below 'plant.u_s_max' = " + n(p.u_s_max));
  require(p.u_PC_min < p.u_PC_max,
          "'plant.u_PC_min' = " + n(p.u_PC_min) + " must be below 'plant.u_PC_max' = " + n(p.u_PC_max));
  require(p.p_T < p.p_h1, "'plant.p_T' = " + n(p.p_T) + " must be below 'plant.p_h1' = " + n(p.p_h1));
  const auto& c = set.controller;
  const auto exponents = [&](const char* loop, int alpha, int gamma) {
    require(alpha < gamma && gamma < 2 * alpha,
            std::string("'controller.alpha_") + loop + "' = " + std::to_string(alpha) + " and 'controller.gamma_" +
                loop + "' = " + std::to_string(gamma) + " must satisfy alpha < gamma < 2 alpha");
  };
  exponents("P", c.alpha_P, c.gamma_P);
  exponents("SV", c.alpha_SV, c.gamma_SV);
  exponents("PC", c.alpha_PC, c.gamma_PC);
  require(c.pBT_min + c.pBT_margin < p.eta_H * p.p_ST,
          "'controller.pBT_min' + 'controller.pBT_margin' = " + n(c.pBT_min + c.pBT_margin) +
              " Pa must be below the nominal valve inlet pressure eta_H p_ST = " + n(p.eta_H * p.p_ST) + " Pa");
  const auto& s = set.scenario;
  require(s.pulse_t_on <= s.pulse_t_off, "'scenario.pulse_t_on' = " + n(s.pulse_t_on) +
                                             " must not be after 'scenario.pulse_t_off' = " + n(s.pulse_t_off));
  for (std::size_t i = 0; i < kSensorChannelCount; ++i) {
    const auto& channel = set.sensors.channels[i];
    const std::string name = kSensorChannels[i].name;
    require(channel.min < channel.max, "'sensors." + name + "_min' = " + n(channel.min) +
                                           " must be below 'sensors." + name + "_max' = " + n(channel.max));
  }
}

ParameterSet LoadParameterSet(const std::string& parameter_file, const std::vector<std::string>& overrides,
                              std::optional<double> t_end_s) {
  ParameterSet set = ReferenceParameters();
  if (!parameter_file.empty()) ApplyParameterFile(set, parameter_file);
  for (const std::string& o : overrides) ApplyParameterOverride(set, o);
  if (t_end_s) set.scenario.t_end = *t_end_s;
  ValidateParameterSet(set);
  return set;
}

nlohmann::ordered_json ParameterSetToJson(const ParameterSet& set) {
  json out = json::object();
  VisitParameters(set, [&](const char* section, const char* key, const auto& field) {
    using T = std::decay_t<decltype(field)>;
    if constexpr (std::is_enum_v<T>) {
      out[section][key] = std::string(ToString(field));
    } else {
      out[section][key] = field;
    }
  });
  return out;
}

namespace {
template <class E>
std::string_view EnumName(E value) {
  for (const auto& [e, name] : EnumNames<E>::kNames) {
    if (e == value) return name;
  }
  return "?";
}
}  // namespace

std::string_view ToString(EtaMode mode) { return EnumName(mode); }
std::string_view ToString(FlowForceMode mode) { return EnumName(mode); }
std::string_view ToString(LinearSolverKind kind) { return EnumName(kind); }

}  // namespace hehpa::emulator
