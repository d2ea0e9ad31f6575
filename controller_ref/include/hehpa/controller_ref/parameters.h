// SPDX-License-Identifier: Apache-2.0
#pragma once
// The reference controller's section of the parameter file ("controller"): its gains, filters and
// sample period, as docs/model.md section 2 reads the paper. Values, units and ranges are data in
// params/hehpa_reference.json (compiled in); see emulator/parameter_schema.h.

#include <string>

#include "hehpa/emulator/parameter_schema.h"
#include "hehpa/emulator/parameters.h"

namespace hehpa::controller_ref {

struct ControllerParameters {
  double T_s = 0;              ///< control period [s]
  bool ismc_zero_init = true;  ///< start each ISMC integral so that zeta(0) = 0
  bool raw_ref_B = true;       ///< brake ISMC tracks the raw p_BT; only dp_BT/dt is filtered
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
  double beta1_SV = 0, eref_SV = 0, mu1_SV = 0, eps_SV = 0, zref_SV = 0, mu3_SV = 0, bl_SV = 0, emin_SV = 0;
  // Supply loop: ISMC on p_S -> chi_PCT, FTSMC on the PC spool -> u_PC.
  double beta_iS = 0, mu1_S = 0, mu2_S = 0, bl_S = 0;
  double wf_PC = 0;
  int alpha_PC = 0, gamma_PC = 0;
  double beta1_PC = 0, eref_PC = 0, mu1_PC = 0, eps_PC = 0, zref_PC = 0, mu3_PC = 0, bl_PC = 0, emin_PC = 0;
};

/// The fields with their keys, in file order.
void VisitFields(ControllerParameters& p, emulator::FieldVisitor& v);
/// The schema of the section "controller".
const emulator::SectionSchema& ControllerSection();
ControllerParameters ReferenceControllerParameters();
/// The constraints between keys (the terminal exponents, the brake target's room below the valve
/// inlet pressure of the controller's nominal `plant`). Throws ConfigError naming keys and values.
void ValidateControllerParameters(const ControllerParameters& c, const emulator::PlantParameters& plant);

}  // namespace hehpa::controller_ref
