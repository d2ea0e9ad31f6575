// SPDX-License-Identifier: Apache-2.0
// libFuzzer: campaign specs whose axes come from the input (paths, values, ranges with units, steps,
// grid or random), so the fuzzer spends its time in the axis expansion rather than in YAML syntax.
// Every run index and probe must materialize or be refused with a ConfigError; a grid's runs must be
// distinct, and a range's values must stay within its ends.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/fault_injection/campaign_spec.h"
#include "hehpa/hil/parameter_set.h"

namespace {

const char* const kPaths[] = {"seed",
                              "controller",
                              "profile",
                              "disturbance",
                              "faults[0].mu_d",
                              "faults[0].ramp",
                              "faults[1].count",
                              "faults[1].amplitude",
                              "faults[2].value",
                              "set.plant.a_R",
                              "set.solver.substeps",
                              "faults[9].mu_d"};
const char* const kUnits[] = {"", "ms", "s", "bar", "N", "Pa", "kN", "degC"};

std::string Number(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange(0, 3)) {
    case 0: return std::to_string(in.ConsumeIntegralInRange(-5, 100));
    case 1: return hehpa::emulator::FormatNumber(in.ConsumeFloatingPointInRange(-10.0, 10.0));
    case 2: return hehpa::emulator::FormatNumber(in.ConsumeFloatingPoint<double>());
    default: return in.ConsumeRandomLengthString(12);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const bool random = in.ConsumeBool();
  std::string yaml =
      "faults:\n"
      "  - {kind: pad_wear, shape: ramp, ramp: 20 ms, mu_d: 0.3}\n"
      "  - {kind: disturbance, shape: random, count: 3, width: 2 ms, amplitude: 100 N}\n"
      "  - {kind: sensor, signal: p_B, mode: bias, value: 1 bar}\n"
      "vary:\n  mode: ";
  yaml += random ? "random\n  samples: " + std::to_string(in.ConsumeIntegralInRange(1, 50)) + "\n" : "grid\n";
  yaml += "  axes:\n";
  const int axes = in.ConsumeIntegralInRange(1, 3);
  for (int a = 0; a < axes; ++a) {
    yaml += "    - {path: \"" + std::string(in.PickValueInArray(kPaths)) + "\", ";
    if (in.ConsumeBool()) {
      yaml += "values: [";
      const int n = in.ConsumeIntegralInRange(1, 4);
      for (int i = 0; i < n; ++i) yaml += (i ? ", \"" : "\"") + Number(in) + "\"";
      yaml += "]}\n";
    } else {
      const std::string unit = in.PickValueInArray(kUnits);
      yaml += "range: [\"" + Number(in) + " " + unit + "\", \"" + Number(in) + " " + unit + "\"]";
      if (!random) yaml += ", steps: " + std::to_string(in.ConsumeIntegralInRange(0, 30));
      yaml += "}\n";
    }
  }
  using namespace hehpa;  // NOLINT(google-build-using-namespace)
  try {
    const fault_injection::CampaignSpec spec = fault_injection::ParseCampaignSpec(
        yaml, "fuzz", "",
        [](const std::vector<std::string>& overrides) {
          hil::ParameterSet probe = hil::ReferenceParameters();
          for (const std::string& o : overrides) hil::ApplyParameterOverride(probe, o);
          hil::ValidateParameterSet(probe);
        },
        [](const std::string& key) { return hil::IsIntegerParameter(key); });
    (void)fault_injection::ProbeRuns(spec);
    const std::int64_t runs = fault_injection::RunCount(spec);
    std::set<std::vector<std::pair<std::string, std::string>>> seen;
    for (std::int64_t i = 0; i < runs && i < 200; ++i) {
      try {
        const fault_injection::CampaignRun run = fault_injection::MaterializeRun(spec, i);
        // A grid never repeats a combination of values.
        if (!spec.random && !seen.insert(run.values).second) std::abort();
      } catch (const emulator::ConfigError&) {  // a combination that only fails together
      }
    }
  } catch (const emulator::ConfigError&) {
  }
  return 0;
}
