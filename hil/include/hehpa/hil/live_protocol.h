// SPDX-License-Identifier: Apache-2.0
#pragma once
// What a live client sends (the client side of the Foxglove WebSocket protocol, foxglove.websocket.v1),
// read into plain data: text messages with an `op` (subscribe, unsubscribe, advertise, unadvertise),
// binary Client Message Data (opcode 0x01, uint32 little-endian channel id, payload), and the payload
// of a /fault_command: {"fault": I, "start": true|false, "token": "..."}. Pure functions of the bytes,
// never throwing: what they cannot read they say in `error` (a status message for the client).

#include <cstdint>
#include <string>
#include <vector>

namespace hehpa::hil::live_protocol {

struct Subscription {
  std::uint32_t id = 0;
  std::int64_t channel = 0;
};

struct ClientChannel {
  std::uint32_t id = 0;
  std::string topic, encoding;
};

struct ClientText {
  std::string op;                        ///< empty with `error`
  std::vector<Subscription> subscribe;   ///< op subscribe
  std::vector<std::uint32_t> ids;        ///< op unsubscribe (subscription ids), unadvertise (channel ids)
  std::vector<ClientChannel> advertise;  ///< op advertise
  std::string error;                     ///< non-empty: the message is not one of these
};
ClientText ParseClientText(const std::string& payload);

struct ClientData {
  std::uint32_t channel = 0;
  std::string payload;
  std::string error;
};
ClientData ParseClientBinary(const std::string& message);

struct FaultRequest {
  std::int64_t fault = 0;
  bool start = true;  ///< false: stop
  std::string token;
  std::string error;
};
FaultRequest ParseFaultRequest(const std::string& payload);

}  // namespace hehpa::hil::live_protocol
