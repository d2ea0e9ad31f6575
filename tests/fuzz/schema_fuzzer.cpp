// SPDX-License-Identifier: Apache-2.0
// libFuzzer: arbitrary text into the two text decoders of the bus contract, the schema parser and the
// DBC reader. Both must reject what they cannot read with a ConfigError, and never crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hehpa/emulator/errors.h"
#include "hehpa/io_bridge/bus_schema.h"
#include "hehpa/io_bridge/dbc.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)hehpa::io_bridge::BusSchema::Parse(text);
  } catch (const hehpa::emulator::ConfigError&) {
  }
  try {
    (void)hehpa::io_bridge::ParseDbc(text);
  } catch (const hehpa::emulator::ConfigError&) {
  }
  return 0;
}
