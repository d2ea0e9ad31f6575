// SPDX-License-Identifier: Apache-2.0
#include "hehpa/controller_ref/reference_controller.h"

#include <numbers>
#include <algorithm>
#include <cmath>
#include <limits>

#include "hehpa/emulator/plant_model.h"

namespace hehpa::controller_ref {
namespace {

using sliding_mode::CommandFilter;
using sliding_mode::Ftsmc;
using sliding_mode::IsmcDelta;

constexpr double kMinimumOrificeDrop = 1e5;  // 1 bar floor under the square roots of theta (spec 2)
constexpr double kPcTargetMax = 0.2e-3;      // upper clamp of chi_PCT [m] (spec 2): a little closed

// min(max(x, lo), hi): unlike std::clamp it is defined when hi < lo (then hi wins: the valve inlet
// pressure bounds the brake pressure whatever the lower clamp says).
double ClampTo(double x, double lo, double hi) { return std::min(std::max(x, lo), hi); }

}  // namespace

std::string_view ToString(ControllerKind kind) { return kind == ControllerKind::kFtsmc ? "ftsmc" : "smc"; }

SpoolFilterSteps MakeSpoolFilterSteps(const ControllerParameters& parameters, double period_s) {
  return {sliding_mode::FilterStep::For(parameters.wf_SV, period_s),
          sliding_mode::FilterStep::For(parameters.wf_PC, period_s)};
}

ReferenceControllerDesign DesignReferenceController(ControllerKind kind, const ControllerParameters& parameters,
                                                    const emulator::PlantParameters& model) {
  const ControllerParameters& c = parameters;  // short, as the gains are below
  ReferenceControllerDesign d(kind, c, model);
  d.piston = sliding_mode::MakeFtsmcGains(c.beta1_P, c.eref_P, c.alpha_P, c.gamma_P, c.mu1_P, c.zref_P, c.eps_P,
                                          c.mu3_P, c.bl_P, c.emin_P);
  d.spool = sliding_mode::MakeFtsmcGains(c.beta1_SV, c.eref_SV, c.alpha_SV, c.gamma_SV, c.mu1_SV, c.zref_SV, c.eps_SV,
                                         c.mu3_SV, c.bl_SV, c.emin_SV);
  d.pc_spool = sliding_mode::MakeFtsmcGains(c.beta1_PC, c.eref_PC, c.alpha_PC, c.gamma_PC, c.mu1_PC, c.zref_PC,
                                            c.eps_PC, c.mu3_PC, c.bl_PC, c.emin_PC);
  d.brake = {c.beta_iB, c.mu1_B, c.mu2_B, c.bl_B};
  d.brake_filter = sliding_mode::FilterStep::For(c.wf_B, c.T_s);
  d.spool_filters = MakeSpoolFilterSteps(c, c.T_s);
  d.supply = {c.beta_iS, c.mu1_S, c.mu2_S, c.bl_S};
  if (kind == ControllerKind::kSmc) {
    // Conventional SMC: no terminal or power-rate terms in the two FTSMC loops of System 1, and the
    // brake loop a plain SMC (no integral, no square-root term). The supply loop stays as it is.
    d.piston = sliding_mode::WithoutTerminalTerms(d.piston);
    d.spool = sliding_mode::WithoutTerminalTerms(d.spool);
    d.brake.mu1 = 0;
  }
  return d;
}

ControllerStepResult StepOuterLoops(const ReferenceControllerDesign& design, const ReferenceControllerState& state,
                                    const emulator::PlantMeasurement& measurement,
                                    const emulator::ReferenceSample& reference) {
  // The paper's symbols from here on.
  const ReferenceControllerDesign& d = design;
  const emulator::PlantMeasurement& y = measurement;
  const emulator::ReferenceSample& ref = reference;
  const ControllerParameters& c = d.parameters;
  const emulator::PlantModel& model = d.model;
  const emulator::PlantParameters& m = model.parameters();
  const bool first = !state.started;
  const bool integral_action = d.kind == ControllerKind::kFtsmc;
  ControllerStepResult result;
  ReferenceControllerState& next = result.next_state;
  ControllerTargets& targets = result.output.targets;
  next = state;
  next.started = true;

  // Phase 3: piston FTSMC -> p_BT. Under Assumption 01 (v > 0) the brake term is -G(v) p_B / M.
  const double M = model.MovingMass();
  const double piston_phi =
      (model.PneumaticForce() - m.b_P * y.v_P - m.K_L * y.x_P - model.PistonFrictionMagnitude(y.v_P)) / M;
  const double piston_theta = -model.BrakeFrictionGain(y.v_P) / M;
  const double piston_delta = Ftsmc(d.piston, y.x_P - ref.x_T, y.v_P - ref.v_T, ref.a_T, piston_phi).delta;
  const double p_P = model.ValveInletPressure(y.p_S);
  const double p_BT = ClampTo(piston_delta / piston_theta, c.pBT_min, p_P - c.pBT_margin);

  // Phase 2: switched brake ISMC -> chi_SVT. The filter supplies dp_BT/dt (and, unless raw_ref_B,
  // the reference itself).
  if (first) next.brake = CommandFilter{p_BT, 0.0};
  targets.p_BT = c.raw_ref_B ? p_BT : next.brake.r;
  targets.dp_BT = next.brake.dr;
  const double brake_error = y.p_B - targets.p_BT;
  if (first) next.brake_integral = (integral_action && c.ismc_zero_init) ? -brake_error / c.beta_iB : 0.0;
  const double brake_delta =
      IsmcDelta(d.brake, brake_error, integral_action ? next.brake_integral : 0.0, targets.dp_BT, 0.0);
  const double brake_capacity = m.beta_E / m.V_B * m.w_SV * std::sqrt(2.0 / m.rho_H);
  const double chi_SVT_raw =
      brake_delta >= 0
          ? brake_delta / (brake_capacity * m.C_d3 * std::sqrt(std::max(std::abs(p_P - y.p_B), kMinimumOrificeDrop)))
          : brake_delta / (brake_capacity * m.C_d4 * std::sqrt(std::max(y.p_B - m.p_T, kMinimumOrificeDrop)));
  targets.chi_SVT_cmd = std::clamp(chi_SVT_raw, -c.chiT_max, c.chiT_max);
  if (integral_action && targets.chi_SVT_cmd == chi_SVT_raw) next.brake_integral += brake_error * c.T_s;
  next.brake = next.brake.Advanced(p_BT, d.brake_filter);

  // Supply loop: ISMC on p_S -> chi_PCT (dp_S/dt = phi + theta chi_PC while the valve is open).
  const double supply_error = y.p_S - m.p_ST;
  if (first) next.supply_integral = c.ismc_zero_init ? -supply_error / c.beta_iS : 0.0;
  const double supply_capacity = m.beta_E / m.V_S;
  const double supply_phi =
      supply_capacity * (model.FlowControllerInflow(y.p_S) - model.ServoValveFillFlow(y.x_SV, y.p_B, y.p_S));
  const double supply_theta = supply_capacity * m.C_d2 * std::numbers::pi * m.D_PC *
                              std::sqrt(std::max(y.p_S - m.p_h3, kMinimumOrificeDrop) / m.rho_H);
  const double supply_delta = IsmcDelta(d.supply, supply_error, next.supply_integral, 0.0, supply_phi);
  const double chi_PCT_raw = supply_delta / supply_theta;
  targets.chi_PCT_cmd = std::clamp(chi_PCT_raw, -m.chi_PC_max, kPcTargetMax);
  if (targets.chi_PCT_cmd == chi_PCT_raw) next.supply_integral += supply_error * c.T_s;

  result.output.setpoints = {targets.chi_SVT_cmd, targets.chi_PCT_cmd};
  // The filtered spool references are the spool loops' (StepSpoolLoops), wherever they run.
  targets.chi_SVT = targets.chi_PCT = std::numeric_limits<double>::quiet_NaN();
  return result;
}

SpoolLoopsResult StepSpoolLoops(const ReferenceControllerDesign& design, const SpoolLoopsState& state,
                                const emulator::PlantMeasurement& measurement,
                                const emulator::SpoolSetpoints& setpoints, const SpoolFilterSteps& filters) {
  const ReferenceControllerDesign& d = design;
  const emulator::PlantMeasurement& y = measurement;
  const ControllerParameters& c = d.parameters;
  const emulator::PlantModel& model = d.model;
  const emulator::PlantParameters& m = model.parameters();
  const bool first = !state.started;
  SpoolLoopsResult result;
  SpoolLoopsState& next = result.next_state;
  next = state;
  next.started = true;
  ControllerTargets& targets = result.targets;
  targets.chi_SVT_cmd = setpoints.chi_SVT;
  targets.chi_PCT_cmd = setpoints.chi_PCT;
  emulator::ValveInputs& command = result.command;

  // Phase 1: servo spool FTSMC -> u_s, tracking the filtered chi_SVT.
  if (first) next.spool = CommandFilter{targets.chi_SVT_cmd, 0.0};
  const CommandFilter spool_target = next.spool;
  targets.chi_SVT = spool_target.r;
  const double w2 = m.omega_SV * m.omega_SV;
  const double spool_phi =
      -w2 * (y.x_SV + model.SpoolFlowForceDisplacement(y.x_SV, y.p_B, y.p_S)) - 2 * m.xi_SV * m.omega_SV * y.dx_SV;
  const double spool_theta = w2 * m.K_U;
  const double spool_delta = Ftsmc(d.spool, y.x_SV - spool_target.r, y.dx_SV - spool_target.dr,
                                   spool_target.Acceleration(targets.chi_SVT_cmd, c.wf_SV), spool_phi)
                                 .delta;
  command.u_s = std::clamp(spool_delta / spool_theta, m.u_s_min, m.u_s_max);
  next.spool = spool_target.Advanced(targets.chi_SVT_cmd, filters.spool);

  // The PC spool FTSMC -> u_PC, tracking the filtered chi_PCT.
  if (first) next.pc_spool = CommandFilter{targets.chi_PCT_cmd, 0.0};
  const CommandFilter pc_target = next.pc_spool;
  targets.chi_PCT = pc_target.r;
  const double pc_phi =
      (-m.b_PC * y.dx_PC - m.c_PC * y.x_PC + 0.25 * std::numbers::pi * m.C_f * m.D_PC * m.D_PC * (y.p_S - m.p_h3)) /
      m.m_PC;
  const double pc_theta = -m.K_PC;
  const double pc_delta = Ftsmc(d.pc_spool, y.x_PC - pc_target.r, y.dx_PC - pc_target.dr,
                                pc_target.Acceleration(targets.chi_PCT_cmd, c.wf_PC), pc_phi)
                              .delta;
  command.u_PC = std::clamp(pc_delta / pc_theta, m.u_PC_min, m.u_PC_max);
  next.pc_spool = pc_target.Advanced(targets.chi_PCT_cmd, filters.pc_spool);
  return result;
}

ControllerStepResult StepReferenceController(const ReferenceControllerDesign& design,
                                             const ReferenceControllerState& state,
                                             const emulator::PlantMeasurement& measurement,
                                             const emulator::ReferenceSample& reference) {
  ControllerStepResult result = StepOuterLoops(design, state, measurement, reference);
  const SpoolLoopsResult spools =
      StepSpoolLoops(design, state.spools, measurement, result.output.setpoints, design.spool_filters);
  result.next_state.spools = spools.next_state;
  result.output.command = spools.command;
  result.output.targets.chi_SVT = spools.targets.chi_SVT;
  result.output.targets.chi_PCT = spools.targets.chi_PCT;
  return result;
}

}  // namespace hehpa::controller_ref
