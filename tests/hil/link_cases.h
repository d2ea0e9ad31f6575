// SPDX-License-Identifier: Apache-2.0
#pragma once
// The protocol's behaviour, written once against the PlantLink / ControllerLink ports and run over
// every transport: protocol_test instantiates it on the in-memory CAN bus, dds_test on DDS. Same
// lockstep proof, watchdog, reset, stop and start rules whatever carries the samples.

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/plant_bus_node.h"
#include "hehpa/hil/session.h"
#include "hehpa/io_bridge/message_gate.h"
#include "hehpa/io_bridge/links.h"
#include "test_support.h"

namespace hehpa::testing {

/// Both ends of one transport, and whatever they run on.
struct LinkPair {
  std::shared_ptr<void> medium;  ///< the bus the links use (destroyed last)
  std::unique_ptr<io_bridge::PlantLink> plant;
  std::unique_ptr<io_bridge::ControllerLink> controller;
};

struct Transport {
  std::string name;
  /// Both ends for a plant in `mode` whose command watchdog is `watchdog_s`.
  std::function<LinkPair(io_bridge::RunMode mode, double watchdog_s)> make;
  /// The watchdog of the realtime cases: a few round trips of this transport, so that a scheduling
  /// hiccup of the test machine does not trip it while commands still flow.
  double realtime_watchdog_s = 250e-6;
  /// Puts `gate` on the plant's end of `links`, where a run puts a scenario's bus faults.
  std::function<void(LinkPair& links, io_bridge::MessageGate& gate)> add_faults;
};

inline std::string TransportName(const ::testing::TestParamInfo<Transport>& info) { return info.param.name; }
inline void PrintTo(const Transport& transport, std::ostream* out) { *out << transport.name; }

struct Rows final : TraceSink {
  std::vector<TraceRow> rows;
  void Append(const TraceRow& row) override { rows.push_back(row); }
};

PlantBusNodeOptions Lockstep();
bool HasEvent(const SessionResult& result, const std::string& fragment);

/// Lets both ends find each other (DDS discovery) the way a run does: the plant announces
/// Status(waiting) until the controller hears it and the plant side is ready. Fails the test on a
/// timeout.
void Connect(io_bridge::PlantLink& plant, io_bridge::ControllerLink& controller, io_bridge::RunMode mode);

/// A controller that answers every sample with `command(k)` (nullopt: none) and a tick, sends
/// `extra(k)` control messages, and ends when the plant stops, or when `until(k)` says so.
void ScriptedController(io_bridge::ControllerLink& link,
                        const std::function<std::optional<ValveInputs>(std::uint32_t)>& command,
                        const std::function<std::optional<io_bridge::ControlCommand>(std::uint32_t)>& extra = nullptr,
                        bool tick = true, const std::function<bool(std::uint32_t)>& until = nullptr);

/// A realtime controller that commands {1 V, 5 V} up to sample `last`, then falls silent (no ticks).
std::function<void(io_bridge::ControllerLink&)> ControllerFallingSilentAfter(std::uint32_t last);

struct BusRun {
  LinkPair links;  ///< the plant's end, which the node uses
  Rows rows;
  SessionResult result;
  std::unique_ptr<PlantBusNode> node;
};

/// A run of `duration_s` against `controller_body` on its own thread; the controller link is
/// destroyed when the body returns (a controller that goes away). `faults`: a scenario bound to it.
BusRun RunAgainst(LinkPair links, const std::function<void(io_bridge::ControllerLink&)>& controller_body,
                  double duration_s, PlantBusNodeOptions options = Lockstep(), ScenarioBinding* faults = nullptr);

class LinkProtocolTest : public ::testing::TestWithParam<Transport> {};

}  // namespace hehpa::testing
