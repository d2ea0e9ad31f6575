// SPDX-License-Identifier: Apache-2.0
// libFuzzer: arbitrary text as a parameter file (the strict JSON reader and every section's schema),
// then the cross-key validation. Anything may be rejected with a ConfigError; nothing may crash, hang,
// leak or trip a sanitizer, and a set that validates must print back to JSON.
#include <cstddef>
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/hil/parameter_set.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  using namespace hehpa;  // NOLINT(google-build-using-namespace)
  hil::ParameterSet set = hil::ReferenceParameters();
  try {
    hil::ApplyParameterJson(set, text, "fuzz");
    hil::ValidateParameterSet(set);
    (void)hil::ParameterSetToJson(set).dump();
  } catch (const emulator::ConfigError&) {
  }
  return 0;
}
