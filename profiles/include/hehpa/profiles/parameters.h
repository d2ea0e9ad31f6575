// SPDX-License-Identifier: Apache-2.0
#pragma once
// The run's set-up, the section "scenario" of the parameter file: its duration, the plant's initial
// state, the reference profiles' shapes and the composite disturbance Phi_D (docs/model.md section
// 3). Not to be confused with a fault scenario (fault_injection::FaultScenario). Values, units and
// ranges are data in params/hehpa_reference.json (compiled in); see emulator/parameter_schema.h.

#include "hehpa/emulator/parameter_schema.h"
#include "hehpa/emulator/parameters.h"

namespace hehpa::profiles {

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

/// The fields with their keys, in file order.
void VisitFields(ScenarioParameters& p, emulator::FieldVisitor& v);
/// The schema of the section "scenario".
const emulator::SectionSchema& ScenarioSection();
ScenarioParameters ReferenceScenarioParameters();
/// The constraints between keys (the pulse's on before its off). Throws ConfigError.
void ValidateScenarioParameters(const ScenarioParameters& s);
/// The plant's initial state of this set-up.
emulator::InitialConditions InitialConditionsOf(const ScenarioParameters& s);

}  // namespace hehpa::profiles
