// SPDX-License-Identifier: Apache-2.0
#pragma once
// The paper's multiphase controller (section III) as docs/model.md section 2 reads it, and the
// conventional SMC baseline it is compared with. Sampled at T_s with zero-order hold on the valves:
//
//   Phase 3  piston FTSMC          (x_P, v_P; x_T, v_T, a_T)  -> p_BT
//   Phase 2  switched brake ISMC   (p_B; p_BT, dp_BT/dt)      -> chi_SVT  (case A fill / case B vent)
//   Phase 1  servo spool FTSMC     (x_SV, dx_SV; chi_SVT)      -> u_s
//   Supply   ISMC on p_S -> chi_PCT, then PC spool FTSMC     -> u_PC
//
// The controller uses its own copy of the nominal plant parameters (its model); it knows the plant
// only through the measurement, so a plant whose parameters drift is a real model mismatch.
//
// StepReferenceController is pure: (state, measurement, reference) -> (next state, output). It is
// StepOuterLoops (phases 3 and 2 and the supply ISMC: the spool setpoints) then StepSpoolLoops (the
// two spool FTSMC loops: the voltages), both at T_s. With valves that close their own spool loops
// (--valve-electronics on) a controller runs StepOuterLoops only and sends the setpoints, and the
// valves' electronics (ValveElectronics) run StepSpoolLoops at the plant's step.

#include <string_view>

#include "hehpa/controller_ref/sliding_mode.h"
#include "hehpa/controller_ref/parameters.h"
#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/plant_model.h"
#include "hehpa/emulator/signals.h"

namespace hehpa::controller_ref {

enum class ControllerKind {
  kFtsmc,  ///< the paper's FTSMC/ISMC structure
  kSmc,    ///< conventional SMC baseline: no terminal or power-rate terms, plain SMC brake loop
};
std::string_view ToString(ControllerKind kind);

/// What the two spool loops carry from one sample to the next.
struct SpoolLoopsState {
  bool started = false;                  ///< false until the first sample
  sliding_mode::CommandFilter spool;     ///< on chi_SVT (wf_SV)
  sliding_mode::CommandFilter pc_spool;  ///< on chi_PCT (wf_PC)
};

/// Everything the controller carries from one sample to the next.
struct ReferenceControllerState {
  bool started = false;               ///< false until the first sample
  sliding_mode::CommandFilter brake;  ///< on p_BT (wf_B)
  double brake_integral = 0;          ///< ISMC integral of p_B - p_BT [Pa s]
  double supply_integral = 0;         ///< ISMC integral of p_S - p_ST [Pa s]
  SpoolLoopsState spools;             ///< unused when the valves close their own loops
};

/// The internal targets of one sample, for traces and plots.
struct ControllerTargets {
  double p_BT = 0;         ///< reference the brake loop tracks [Pa]
  double dp_BT = 0;        ///< its rate, from the command filter [Pa/s]
  double chi_SVT = 0;      ///< reference the servo spool loop tracks (filtered) [m]
  double chi_SVT_cmd = 0;  ///< the brake loop's output before the filter [m]
  double chi_PCT = 0;      ///< reference the PC spool loop tracks (filtered) [m]
  double chi_PCT_cmd = 0;  ///< the supply loop's output before the filter [m]
};

struct ControllerOutput {
  emulator::ValveInputs command;       ///< the voltages (StepReferenceController only)
  emulator::SpoolSetpoints setpoints;  ///< the spool setpoints (chi_SVT_cmd, chi_PCT_cmd)
  ControllerTargets targets;
};

struct ControllerStepResult {
  ReferenceControllerState next_state;
  ControllerOutput output;
};

/// The spool loops' command filters (wf_SV, wf_PC) stepped at one sample period.
struct SpoolFilterSteps {
  sliding_mode::FilterStep spool, pc_spool;
};
SpoolFilterSteps MakeSpoolFilterSteps(const ControllerParameters& parameters, double period_s);

/// The controller as designed from a parameter set: the gains of each loop, derived once.
struct ReferenceControllerDesign {
  ReferenceControllerDesign(ControllerKind k, const ControllerParameters& c, const emulator::PlantParameters& nominal)
      : kind(k), parameters(c), model(nominal) {}
  ControllerKind kind;
  ControllerParameters parameters;
  emulator::PlantModel model;  ///< the controller's nominal plant model (also p_ST and the valve ranges)
  sliding_mode::FtsmcGains piston, spool, pc_spool;
  sliding_mode::IsmcGains brake, supply;
  sliding_mode::FilterStep brake_filter;  ///< wf_B at T_s
  SpoolFilterSteps spool_filters;         ///< at T_s
};

ReferenceControllerDesign DesignReferenceController(ControllerKind kind, const ControllerParameters& parameters,
                                                    const emulator::PlantParameters& model);

/// The outer loops of one sample: targets and setpoints; the command is zero and the filtered spool
/// references (targets.chi_SVT, chi_PCT) NaN.
ControllerStepResult StepOuterLoops(const ReferenceControllerDesign& design, const ReferenceControllerState& state,
                                    const emulator::PlantMeasurement& measurement,
                                    const emulator::ReferenceSample& reference);

struct SpoolLoopsResult {
  SpoolLoopsState next_state;
  emulator::ValveInputs command;
  ControllerTargets targets;  ///< chi_SVT, chi_PCT (filtered) and chi_SVT_cmd, chi_PCT_cmd (the setpoints); the rest 0
};

/// The two spool FTSMC loops of one sample, tracking the setpoints through the command filters
/// stepped at the sample's period (`filters`); `measurement` supplies x_SV, dx_SV, x_PC, dx_PC, p_B, p_S.
SpoolLoopsResult StepSpoolLoops(const ReferenceControllerDesign& design, const SpoolLoopsState& state,
                                const emulator::PlantMeasurement& measurement,
                                const emulator::SpoolSetpoints& setpoints, const SpoolFilterSteps& filters);

/// One controller sample: StepOuterLoops, then StepSpoolLoops at T_s.
ControllerStepResult StepReferenceController(const ReferenceControllerDesign& design,
                                             const ReferenceControllerState& state,
                                             const emulator::PlantMeasurement& measurement,
                                             const emulator::ReferenceSample& reference);

/// Holds the state between samples, for callers that want an object.
class ReferenceController {
 public:
  ReferenceController(ControllerKind kind, const ControllerParameters& parameters,
                      const emulator::PlantParameters& model)
      : design_(DesignReferenceController(kind, parameters, model)) {}
  ControllerOutput Step(const emulator::PlantMeasurement& measurement, const emulator::ReferenceSample& reference) {
    ControllerStepResult result = StepReferenceController(design_, state_, measurement, reference);
    state_ = result.next_state;
    return result.output;
  }
  /// The outer loops only: the setpoints for valves with their own electronics.
  ControllerOutput StepOuter(const emulator::PlantMeasurement& measurement,
                             const emulator::ReferenceSample& reference) {
    ControllerStepResult result = StepOuterLoops(design_, state_, measurement, reference);
    state_ = result.next_state;
    return result.output;
  }
  const ReferenceControllerState& state() const { return state_; }
  const ReferenceControllerDesign& design() const { return design_; }
  double period_s() const { return design_.parameters.T_s; }

 private:
  ReferenceControllerDesign design_;
  ReferenceControllerState state_;
};

/// A valve's on-board electronics: the reference controller's two spool FTSMC loops (the FTSMC gains
/// *_SV and *_PC and the command filters wf_SV, wf_PC of the controller parameters, whatever the outer
/// controller), closed every `period_s` (the plant's step) on the valves' own spool transducers.
class ValveElectronics {
 public:
  ValveElectronics(const ControllerParameters& parameters, const emulator::PlantParameters& nominal, double period_s)
      : design_(DesignReferenceController(ControllerKind::kFtsmc, parameters, nominal)),
        filters_(MakeSpoolFilterSteps(parameters, period_s)) {}
  /// The voltages for the coming step; `targets` gets the filtered references and the setpoints.
  emulator::ValveInputs Step(const emulator::PlantMeasurement& spools, const emulator::SpoolSetpoints& setpoints,
                             ControllerTargets& targets) {
    SpoolLoopsResult result = StepSpoolLoops(design_, state_, spools, setpoints, filters_);
    state_ = result.next_state;
    targets.chi_SVT = result.targets.chi_SVT;
    targets.chi_PCT = result.targets.chi_PCT;
    targets.chi_SVT_cmd = setpoints.chi_SVT;
    targets.chi_PCT_cmd = setpoints.chi_PCT;
    return result.command;
  }
  /// De-energised (the plant's safe state): the filters start again from the next setpoint.
  void Reset() { state_ = {}; }

 private:
  ReferenceControllerDesign design_;
  SpoolLoopsState state_;
  SpoolFilterSteps filters_;
};

}  // namespace hehpa::controller_ref
