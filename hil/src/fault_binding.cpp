// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/fault_binding.h"

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/random.h"

namespace hehpa::hil {

ScenarioBinding::ScenarioBinding(const fault_injection::FaultScenario& scenario, const ParameterSet& nominal,
                                 std::int64_t step_ns)
    : scenario_(scenario), step_ns_(step_ns), injector_(scenario, nominal.plant, step_ns) {}

BusFaultGate* ScenarioBinding::EnableBusFaults(bool controller_on_can) {
  if (!scenario_.HasBusFaults()) return nullptr;
  for (const fault_injection::Fault& f : scenario_.faults) {
    const auto* b = std::get_if<fault_injection::BusFault>(&f.what);
    if (b && b->mode == fault_injection::BusFaultMode::kErrorFrames && !controller_on_can) {
      throw emulator::ConfigError(scenario_.origin + ": " + f.name +
                                  ": error frames exist on CAN only (--controller-on can)");
    }
  }
  // Its own random stream, apart from the injector's: adding a sensor fault leaves the bus's draws alone.
  gate_ = std::make_unique<BusFaultGate>(BusFaultRules(scenario_, step_ns_),
                                         emulator::StreamSeed(scenario_.seed, 0xB05), step_ns_);
  return gate_.get();
}

void ScenarioBinding::BeginStep(std::int64_t k, emulator::PlantRuntime& runtime) {
  injector_.BeginStep(k, runtime);
  if (gate_) gate_->BeginStep(k);
}

void ScenarioBinding::Trigger(int fault, bool start, std::int64_t from_step) {
  if (gate_) gate_->Trigger(fault, start, from_step);
  injector_.Trigger(fault, start, from_step);
}

std::vector<SessionEvent> ScenarioBinding::TakeEvents() {
  std::vector<SessionEvent> out;
  for (fault_injection::FaultEvent& e : injector_.TakeEvents()) out.push_back({e.t, e.step, std::move(e.text)});
  return out;
}

}  // namespace hehpa::hil
