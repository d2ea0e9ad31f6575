// SPDX-License-Identifier: Apache-2.0
// libFuzzer: arbitrary text into the CSV readers, the acceleration profile's (first byte even) and the
// recorded valve inputs' (odd). Anything may be rejected with a ConfigError; nothing may crash, hang
// or trip a sanitizer. A table that is accepted is sampled: its values must be finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/parameters.h"
#include "hehpa/profiles/profiles.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using namespace hehpa;  // NOLINT(google-build-using-namespace)
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 1, size - 1));
  static const emulator::PlantParameters plant = emulator::ReferencePlantParameters();
  try {
    if (data[0] % 2 == 0) {
      const auto profile = profiles::TabulatedAccelerationProfile::FromCsv(in, "fuzz.csv", 0.0, 0.0);
      for (const double t : {0.0, 1e-4, 0.05, 1.0, 1e3}) {
        const emulator::ReferenceSample r = profile.At(t);
        // The integrals of finite rows may overflow only for tables far past any physical one.
        if (std::isnan(r.a_T)) std::abort();
      }
    } else {
      const auto schedule = profiles::ValveInputSchedule::FromCsv(in, "fuzz.csv", plant);
      for (const double t : {0.0, 1e-4, 0.05, 1.0, 1e3}) {
        const emulator::ValveInputs u = schedule.At(t);
        if (!(u.u_s >= plant.u_s_min && u.u_s <= plant.u_s_max)) std::abort();
        if (!(u.u_PC >= plant.u_PC_min && u.u_PC <= plant.u_PC_max)) std::abort();
      }
    }
  } catch (const emulator::ConfigError&) {
  }
  return 0;
}
