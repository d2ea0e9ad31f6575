// SPDX-License-Identifier: Apache-2.0
#pragma once
// `--live PORT`: a WebSocket server (websocketpp on standalone asio, Debian's libwebsocketpp-dev and
// libasio-dev) on its own thread, speaking the Foxglove WebSocket protocol (subprotocol
// foxglove.websocket.v1) and serving the web panel on the same port (GET /).
//
//   channels  JSON-encoded, with JSON schemas (units in each field's description): /sensors,
//             /state, /valves, /reference, /controller, /status, /diagnostics, /faults, /realtime.
//             Each message holds `t` [s] and `k` (the plant step); its timestamp is k times the
//             step [ns], the run's own time (the server declares the `time` capability).
//   hand-off  the plant's thread copies a sample into a single-producer single-consumer ring (no
//             lock, no allocation); a full ring drops the sample and counts it. The server's thread
//             drains it every 10 ms. A client whose connection holds more than 256 KiB unsent is
//             skipped for that message (counted): a stalled client costs the plant nothing.
//   commands  a client advertises the topic /fault_command (json) and publishes
//             {"fault": i, "start": true|false, "token": "..."}; with the run's token and a fault
//             with `trigger: bus` it reaches the session as a bus FaultCommand would, from the next
//             step; otherwise it is refused with a status message (a client without the token only
//             watches).

namespace hehpa::hil {

/// Makes `--live` available in this program.
void RegisterLiveServer();

}  // namespace hehpa::hil
