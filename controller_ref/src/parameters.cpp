// SPDX-License-Identifier: Apache-2.0
#include "hehpa/controller_ref/parameters.h"

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::controller_ref {
void VisitFields(ControllerParameters& p, emulator::FieldVisitor& v) {
  v.Real("T_s", p.T_s);
  v.Boolean("ismc_zero_init", p.ismc_zero_init);
  v.Boolean("raw_ref_B", p.raw_ref_B);
  v.Integer("alpha_P", p.alpha_P);
  v.Integer("gamma_P", p.gamma_P);
  v.Real("beta1_P", p.beta1_P);
  v.Real("eref_P", p.eref_P);
  v.Real("mu1_P", p.mu1_P);
  v.Real("eps_P", p.eps_P);
  v.Real("zref_P", p.zref_P);
  v.Real("mu3_P", p.mu3_P);
  v.Real("bl_P", p.bl_P);
  v.Real("emin_P", p.emin_P);
  v.Real("pBT_min", p.pBT_min);
  v.Real("pBT_margin", p.pBT_margin);
  v.Real("wf_B", p.wf_B);
  v.Real("beta_iB", p.beta_iB);
  v.Real("mu1_B", p.mu1_B);
  v.Real("mu2_B", p.mu2_B);
  v.Real("bl_B", p.bl_B);
  v.Real("wf_SV", p.wf_SV);
  v.Real("chiT_max", p.chiT_max);
  v.Integer("alpha_SV", p.alpha_SV);
  v.Integer("gamma_SV", p.gamma_SV);
  v.Real("beta1_SV", p.beta1_SV);
  v.Real("eref_SV", p.eref_SV);
  v.Real("mu1_SV", p.mu1_SV);
  v.Real("eps_SV", p.eps_SV);
  v.Real("zref_SV", p.zref_SV);
  v.Real("mu3_SV", p.mu3_SV);
  v.Real("bl_SV", p.bl_SV);
  v.Real("emin_SV", p.emin_SV);
  v.Real("beta_iS", p.beta_iS);
  v.Real("mu1_S", p.mu1_S);
  v.Real("mu2_S", p.mu2_S);
  v.Real("bl_S", p.bl_S);
  v.Real("wf_PC", p.wf_PC);
  v.Integer("alpha_PC", p.alpha_PC);
  v.Integer("gamma_PC", p.gamma_PC);
  v.Real("beta1_PC", p.beta1_PC);
  v.Real("eref_PC", p.eref_PC);
  v.Real("mu1_PC", p.mu1_PC);
  v.Real("eps_PC", p.eps_PC);
  v.Real("zref_PC", p.zref_PC);
  v.Real("mu3_PC", p.mu3_PC);
  v.Real("bl_PC", p.bl_PC);
  v.Real("emin_PC", p.emin_PC);
}

const emulator::SectionSchema& ControllerSection() {
  static const emulator::SectionSchema schema = emulator::BuildSectionSchema<ControllerParameters>("controller");
  return schema;
}

ControllerParameters ReferenceControllerParameters() {
  return emulator::ReferenceValues<ControllerParameters>(ControllerSection());
}

void ValidateControllerParameters(const ControllerParameters& c, const emulator::PlantParameters& p) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw emulator::ConfigError("parameters: " + message);
  };
  const auto n = [](double x) { return emulator::FormatNumber(x); };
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
}

}  // namespace hehpa::controller_ref
