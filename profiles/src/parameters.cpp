// SPDX-License-Identifier: Apache-2.0
#include "hehpa/profiles/parameters.h"

#include <string>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::profiles {
void VisitFields(ScenarioParameters& p, emulator::FieldVisitor& v) {
  v.Real("t_end", p.t_end);
  v.Real("x0", p.x0);
  v.Real("v0", p.v0);
  v.Real("pB0", p.pB0);
  v.Real("pS0", p.pS0);
  v.Real("sin_A0", p.sin_A0);
  v.Real("sin_A1", p.sin_A1);
  v.Real("sin_f", p.sin_f);
  v.Real("pulse_base", p.pulse_base);
  v.Real("pulse_peak", p.pulse_peak);
  v.Real("pulse_t_on", p.pulse_t_on);
  v.Real("pulse_t_off", p.pulse_t_off);
  v.Real("pulse_t_rise", p.pulse_t_rise);
  v.Real("dist_amp", p.dist_amp);
  v.Real("dist_t0", p.dist_t0);
  v.Real("dist_t_rise", p.dist_t_rise);
  v.Real("dist_hold", p.dist_hold);
}

const emulator::SectionSchema& ScenarioSection() {
  static const emulator::SectionSchema schema = emulator::BuildSectionSchema<ScenarioParameters>("scenario");
  return schema;
}

ScenarioParameters ReferenceScenarioParameters() {
  return emulator::ReferenceValues<ScenarioParameters>(ScenarioSection());
}

void ValidateScenarioParameters(const ScenarioParameters& s) {
  if (!(s.pulse_t_on <= s.pulse_t_off)) {
    throw emulator::ConfigError("parameters: 'scenario.pulse_t_on' = " + emulator::FormatNumber(s.pulse_t_on) +
                                " must not be after 'scenario.pulse_t_off' = " + emulator::FormatNumber(s.pulse_t_off));
  }
}

emulator::InitialConditions InitialConditionsOf(const ScenarioParameters& s) { return {s.x0, s.v0, s.pB0, s.pS0}; }

}  // namespace hehpa::profiles
