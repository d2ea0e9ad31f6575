// SPDX-License-Identifier: Apache-2.0
#pragma once
// The parameter set of a run, as one parameter file describes it: the sections each module declares
// (plant, solver and sensors: emulator; controller: controller_ref; scenario, the run's set-up:
// profiles), read, overridden and validated together. The file's layout is the reference file's,
// params/hehpa_reference.json.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/controller_ref/parameters.h"
#include "hehpa/emulator/parameters.h"
#include "hehpa/profiles/parameters.h"

namespace hehpa::hil {

struct ParameterSet {
  emulator::PlantParameters plant;
  controller_ref::ControllerParameters controller;
  profiles::ScenarioParameters scenario;
  emulator::SolverParameters solver;
  emulator::SensorParameters sensors;
};

/// The built-in reference set (params/hehpa_reference.json, compiled in).
ParameterSet ReferenceParameters();

/// Every key of every section, in file order.
const std::vector<emulator::ParameterInfo>& ParameterSchema();

/// Applies a parameter file over `set`: sections (plant, controller, scenario, solver, sensors) of
/// keys, each either a bare value or an object with "value" and optionally "unit" (must match the
/// schema), "range" (must match), "source", "note". Keys a file leaves out keep their value. A path
/// that is not a regular file, or over emulator::kMaxSettingsFileBytes, is refused. Throws ConfigError
/// naming the file, key and value.
void ApplyParameterFile(ParameterSet& set, const std::string& path);
/// The same for a parameter file's text; `origin` names it in errors.
void ApplyParameterJson(ParameterSet& set, const std::string& text, const std::string& origin);

/// Applies one "key=value" override (key alone or "section.key"). Throws ConfigError.
void ApplyParameterOverride(ParameterSet& set, std::string_view assignment);

/// Whether a key (alone or "section.key", as an override names it) is an integer parameter.
bool IsIntegerParameter(std::string_view key);
/// The parameter a key ("section.key" or "key") names, or nullptr.
const emulator::ParameterInfo* FindParameter(std::string_view key);

/// Checks the constraints between keys, section by section (ranges of single keys are checked on
/// assignment). Throws ConfigError naming both keys and values.
void ValidateParameterSet(const ParameterSet& set);

/// The parameters of a run: the reference set, then the file (if any), the "key=value" overrides in
/// order and the duration (scenario.t_end, if given); validated. Throws ConfigError.
ParameterSet LoadParameterSet(const std::string& parameter_file, const std::vector<std::string>& overrides,
                              std::optional<double> t_end_s = std::nullopt);

/// {section: {key: value}} in SI, in file order.
nlohmann::ordered_json ParameterSetToJson(const ParameterSet& set);

}  // namespace hehpa::hil
