// SPDX-License-Identifier: Apache-2.0
// libFuzzer: arbitrary text into the scenario and campaign parsers. Anything may be rejected (with a
// ConfigError); nothing may crash, hang, leak or trip a sanitizer. A scenario that parses is also
// bound to a run and stepped, so the injector sees what the parser lets through.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/plant_model.h"
#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/fault_injection/injector.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/parameter_set.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  using namespace hehpa;  // NOLINT(google-build-using-namespace)
  using emulator::ConfigError;
  try {
    const fault_injection::FaultScenario scenario = fault_injection::ParseFaultScenario(text, "fuzz");
    static const hil::ParameterSet set = hil::ReferenceParameters();
    fault_injection::FaultInjector injector(scenario, set.plant, 100'000);
    emulator::PlantRuntime runtime(set.plant, set.solver, 100'000,
                                   emulator::InitialState(set.plant, profiles::InitialConditionsOf(set.scenario)));
    injector.Attach(runtime);
    for (std::int64_t k = 0; k < 50; ++k) {
      injector.BeginStep(k * 20, runtime);
      emulator::PlantMeasurement y;
      injector.ApplySensorFaults(k * 20, y);
      injector.Trigger(static_cast<int>(k % 3), k % 2 == 0, k * 20 + 1);
    }
  } catch (const ConfigError&) {
  }
  try {
    const auto check = [](const std::vector<std::string>& overrides) {
      hil::ParameterSet probe = hil::ReferenceParameters();
      for (const std::string& o : overrides) hil::ApplyParameterOverride(probe, o);
    };
    const fault_injection::CampaignSpec spec = fault_injection::ParseCampaignSpec(text, "fuzz", "", check);
    const std::int64_t runs = fault_injection::RunCount(spec);
    for (std::int64_t i = 0; i < runs && i < 20; ++i) fault_injection::MaterializeRun(spec, i);
  } catch (const ConfigError&) {
  }
  return 0;
}
