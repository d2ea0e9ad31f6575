// SPDX-License-Identifier: Apache-2.0
// Google Benchmark for the closed-loop step and its parts: right-hand side, Jacobian, controller,
// one integrator step, one closed-loop step, the whole 0.1 s scenario. Percentiles of the step
// (which Google Benchmark does not report) come from `hehpa-emu bench`.
#include <benchmark/benchmark.h>

#include "hehpa/hil/session.h"
#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/emulator/plant_runtime.h"

namespace hehpa {
namespace {

using controller_ref::ControllerKind;
using controller_ref::DesignReferenceController;
using controller_ref::ReferenceControllerState;
using controller_ref::StepReferenceController;
using hil::ControllerSource;
using hil::SessionConfig;
using hil::SessionResult;
using profiles::SinusoidProfile;

emulator::PlantState TypicalState(const hil::ParameterSet& set) {
  emulator::PlantState x = emulator::InitialState(set.plant, profiles::InitialConditionsOf(set.scenario));
  x[emulator::kPistonVelocity] = 0.3;
  x[emulator::kServoSpoolPosition] = 2e-5;
  x[emulator::kBrakeChamberPressure] = 45e5;
  return x;
}

void BM_RightHandSide(benchmark::State& state) {
  const hil::ParameterSet set = hil::ReferenceParameters();
  const emulator::PlantModel model(set.plant);
  emulator::PlantState x = TypicalState(set);
  const emulator::PlantInputs u{{1.0, 5.0}, 100.0};
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(model.Derivatives(0, x, u));
  }
}
BENCHMARK(BM_RightHandSide);

void BM_Jacobian(benchmark::State& state) {
  const hil::ParameterSet set = hil::ReferenceParameters();
  const emulator::PlantModel model(set.plant);
  emulator::PlantState x = TypicalState(set);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(model.Jacobian(0, x, {}));
  }
}
BENCHMARK(BM_Jacobian);

void BM_ControllerStep(benchmark::State& state) {
  const hil::ParameterSet set = hil::ReferenceParameters();
  const auto design = DesignReferenceController(ControllerKind::kFtsmc, set.controller, set.plant);
  const emulator::PlantState x = TypicalState(set);
  const emulator::PlantMeasurement y = emulator::IdealMeasurement(x, emulator::PlantModel(set.plant).Outputs(0, x, {}));
  const SinusoidProfile profile(set.scenario);
  ReferenceControllerState controller;
  double t = 0;
  for (auto _ : state) {
    controller = StepReferenceController(design, controller, y, profile.At(t)).next_state;
    t += 1e-4;
    benchmark::DoNotOptimize(controller);
  }
}
BENCHMARK(BM_ControllerStep);

// One 100 us I/O step of the plant alone with a changing input, open loop (with CVODE each change is
// one restart).
void IntegratorStep(benchmark::State& state, emulator::IntegrationMethod method) {
  hil::ParameterSet set = hil::ReferenceParameters();
  set.solver.method = method;
  emulator::PlantRuntime runtime(set.plant, set.solver, 100'000,
                                 emulator::InitialState(set.plant, profiles::InitialConditionsOf(set.scenario)));
  std::int64_t k = 0;
  for (auto _ : state) {
    ++k;
    runtime.SetValveInputs({0.5 * (((k - 1) % 40) < 20 ? 1 : -1) + 1e-3 * static_cast<double>(k % 7), 5.0});
    if (!runtime.Step().ok()) state.SkipWithError("solver failure");
  }
  state.counters["solver_steps_per_io_step"] =
      static_cast<double>(runtime.solver_statistics().steps) / static_cast<double>(state.iterations());
}
void BM_IntegratorStep(benchmark::State& state) { IntegratorStep(state, emulator::IntegrationMethod::kRos34pw2); }
BENCHMARK(BM_IntegratorStep);
void BM_IntegratorStepCvode(benchmark::State& state) { IntegratorStep(state, emulator::IntegrationMethod::kCvode); }
BENCHMARK(BM_IntegratorStepCvode);

// The whole closed-loop 0.1 s scenario (sine, FTSMC, disturbance): 1000 closed-loop steps, no trace.
void BM_ClosedLoopScenario(benchmark::State& state) {
  const hil::ParameterSet set = hil::ReferenceParameters();
  const SinusoidProfile profile(set.scenario);
  SessionConfig config;
  long solver_steps = 0;
  for (auto _ : state) {
    ControllerSource controller(ControllerKind::kFtsmc, set, config.io_ns());
    const SessionResult result = hil::RunSession(set, config, profile, controller, {});
    solver_steps = result.solver.steps;
    if (result.solver_failed) state.SkipWithError("solver failure");
  }
  state.counters["closed_loop_step_us"] =
      benchmark::Counter(1000.0 * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
  state.counters["solver_steps_per_io_step"] = static_cast<double>(solver_steps) / 1000.0;
  state.SetLabel("per closed_loop_step_us: 1000 steps of 100 us");
}
BENCHMARK(BM_ClosedLoopScenario)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hehpa
