// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/parameter_set.h"

#include <cctype>
#include <functional>
#include <utility>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/input_file.h"

namespace hehpa::hil {
namespace {

using emulator::ConfigError;
using emulator::FieldsOf;
using emulator::SectionSchema;
using json = nlohmann::ordered_json;

struct Section {
  const SectionSchema& schema;
  FieldsOf fields;
};

// The sections of `set`, in file order.
std::vector<Section> Sections(ParameterSet& set) {
  return {
      {emulator::PlantSection(), [&set](emulator::FieldVisitor& v) { emulator::VisitFields(set.plant, v); }},
      {controller_ref::ControllerSection(),
       [&set](emulator::FieldVisitor& v) { controller_ref::VisitFields(set.controller, v); }},
      {profiles::ScenarioSection(), [&set](emulator::FieldVisitor& v) { profiles::VisitFields(set.scenario, v); }},
      {emulator::SolverSection(), [&set](emulator::FieldVisitor& v) { emulator::VisitFields(set.solver, v); }},
      {emulator::SensorSection(), [&set](emulator::FieldVisitor& v) { emulator::VisitFields(set.sensors, v); }},
  };
}

// The section a key belongs to, "" if none.
std::string SectionOfKey(std::string_view key) {
  ParameterSet probe;
  for (const Section& s : Sections(probe)) {
    if (s.schema.Find(key) != nullptr) return s.schema.name();
  }
  return {};
}

}  // namespace

ParameterSet ReferenceParameters() {
  ParameterSet set;
  set.plant = emulator::ReferencePlantParameters();
  set.controller = controller_ref::ReferenceControllerParameters();
  set.scenario = profiles::ReferenceScenarioParameters();
  set.solver = emulator::ReferenceSolverParameters();
  set.sensors = emulator::ReferenceSensorParameters();
  return set;
}

const std::vector<emulator::ParameterInfo>& ParameterSchema() {
  static const std::vector<emulator::ParameterInfo> infos = [] {
    std::vector<emulator::ParameterInfo> all;
    ParameterSet probe;
    for (const Section& s : Sections(probe)) all.insert(all.end(), s.schema.infos().begin(), s.schema.infos().end());
    return all;
  }();
  return infos;
}

void ApplyParameterFile(ParameterSet& set, const std::string& path) {
  ApplyParameterJson(set, emulator::ReadInputFile(path, "parameter file"), "parameter file '" + path + "'");
}

void ApplyParameterJson(ParameterSet& set, const std::string& text, const std::string& origin) {
  const nlohmann::json document = emulator::ParseStrictJson(text, origin);
  if (!document.is_object()) throw ConfigError(origin + ": the top level must be an object of sections");
  const std::vector<Section> sections = Sections(set);
  for (const auto& [name, keys] : document.items()) {
    if (name.rfind('_', 0) == 0) continue;  // comments such as "_about"
    const Section* section = nullptr;
    for (const Section& s : sections) {
      if (s.schema.name() == name) section = &s;
    }
    if (section == nullptr) {
      throw ConfigError(origin + ": unknown section '" + name +
                        "' (sections: plant, controller, scenario, solver, sensors)");
    }
    section->schema.ApplyFileSection(section->fields, keys, origin, SectionOfKey);
  }
}

namespace {

// "section.key" as its section and key; "key" as no section and the key.
std::pair<std::string_view, std::string_view> SplitKey(std::string_view key) {
  const auto dot = key.find('.');
  if (dot == std::string_view::npos) return {std::string_view(), key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

}  // namespace

void ApplyParameterOverride(ParameterSet& set, std::string_view assignment) {
  const std::string origin = "--set " + std::string(assignment);
  const auto equals = assignment.find('=');
  if (equals == std::string_view::npos || equals == 0) throw ConfigError(origin + ": expected key=value");
  std::string key(assignment.substr(0, equals));
  const std::string text(assignment.substr(equals + 1));
  // 'm_P= 80' was read as 80 while 'm_P =80' named no key: neither is taken.
  const auto spaced = [](std::string_view t) {
    return !t.empty() &&
           (std::isspace(static_cast<unsigned char>(t.front())) || std::isspace(static_cast<unsigned char>(t.back())));
  };
  if (spaced(key) || spaced(text) || text.empty()) {
    throw ConfigError(origin + ": expected key=value, without spaces around '=' and with a value");
  }
  const auto [section, name] = SplitKey(key);
  if (name.empty() || (section.empty() && key.find('.') != std::string::npos)) {
    throw ConfigError(origin + ": expected key=value or section.key=value");
  }
  for (const Section& s : Sections(set)) {
    if (!section.empty() && s.schema.name() != section) continue;
    if (const emulator::ParameterInfo* info = s.schema.Find(std::string(name))) {
      s.schema.AssignText(s.fields, *info, text, origin);
      return;
    }
  }
  throw ConfigError(origin + ": unknown key '" + key + "'");
}

const emulator::ParameterInfo* FindParameter(std::string_view key) {
  const auto [section, name] = SplitKey(key);
  for (const emulator::ParameterInfo& info : ParameterSchema()) {
    if (info.key == name && (section.empty() || info.section == section)) return &info;
  }
  return nullptr;
}

bool IsIntegerParameter(std::string_view key) {
  const emulator::ParameterInfo* info = FindParameter(key);
  return info != nullptr && info->kind == emulator::ParameterInfo::Kind::kInteger;
}

void ValidateParameterSet(const ParameterSet& set) {
  emulator::ValidatePlantParameters(set.plant);
  controller_ref::ValidateControllerParameters(set.controller, set.plant);
  profiles::ValidateScenarioParameters(set.scenario);
  emulator::ValidateSensorParameters(set.sensors);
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

json ParameterSetToJson(const ParameterSet& set) {
  ParameterSet copy = set;  // the visitors see fields as mutable
  json out = json::object();
  for (const Section& s : Sections(copy)) out[s.schema.name()] = s.schema.ToJson(s.fields);
  return out;
}

}  // namespace hehpa::hil
