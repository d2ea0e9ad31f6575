// SPDX-License-Identifier: Apache-2.0
// libFuzzer: what a live client sends (hil/live_protocol.h): a text message, a binary Client Message
// Data frame and a /fault_command payload. Each must be read or refused with an error, never crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "hehpa/hil/live_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hehpa::hil::live_protocol;
  const std::string input(reinterpret_cast<const char*>(data), size);
  const ClientText text = ParseClientText(input);
  if (text.error.empty() && text.op.empty()) __builtin_trap();  // read, but no op
  const ClientData binary = ParseClientBinary(input);
  if (binary.error.empty() && binary.payload.size() + 5 != input.size()) __builtin_trap();
  const FaultRequest request = ParseFaultRequest(binary.error.empty() ? binary.payload : input);
  static_cast<void>(request);
  return 0;
}
