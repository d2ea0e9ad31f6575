// SPDX-License-Identifier: Apache-2.0
#pragma once
// The live view's seam in the step loop (SessionConfig::live), and the view itself as the front ends
// see it. At each I/O cycle the view shows (its decimation: `--live-hz`), the session hands it one
// sample, and at every I/O cycle it takes the fault commands the view's clients sent; both calls are
// on the plant's thread and never block. The view's server (hil/src/live_server.cpp: the Foxglove
// WebSocket protocol and the web panel, in hehpa_hil_live) runs on a thread of its own.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "hehpa/hil/session.h"

namespace hehpa::hil {

/// One I/O cycle as the live view shows it: the trace's row and what the run's outputs say of the
/// cycle besides.
struct LiveSample {
  TraceRow row;
  std::int64_t cycle = 0;
  bool safe_state = false;            ///< the source put the valves in their safe state (watchdog)
  emulator::ChannelMask dropped = 0;  ///< sensor channels that delivered nothing
  std::uint64_t overruns = 0;         ///< real-time deadlines missed so far
  std::int64_t wake_latency_ns = -1;  ///< this cycle's wake-up lateness; -1 when not paced
  std::int64_t execution_ns = -1;     ///< the previous cycle's work; -1 when not paced (or cycle 0)
  SourceCounters counters;
};

class LiveTap {
 public:
  virtual ~LiveTap() = default;
  /// Whether the view shows I/O cycle `cycle`.
  virtual bool Due(std::int64_t cycle) const = 0;
  /// Hands a sample to the view's thread; a full hand-off drops it (counted), never waits.
  virtual void Publish(const LiveSample& sample) = 0;
  /// The next fault command a client sent, if one waits (false: none).
  virtual bool TakeFaultCommand(io_bridge::FaultCommand& command) = 0;
};

/// A scenario fault as the live view offers it: its index, name and kind, and whether a client may
/// start or stop it (`trigger: bus`).
struct LiveFault {
  int index = 0;
  std::string name, kind;
  bool bus_trigger = false;
};

struct LiveOptions {
  int port = 0;                    ///< 0: a free port, chosen by the kernel (the start line gives it)
  std::string bind = "127.0.0.1";  ///< the address the server listens on
  double rate_hz = 50;             ///< samples per second of run time
  std::int64_t step_ns = 100'000;  ///< the plant's step: a sample's timestamp is its step times this
  std::int64_t io_ns = 100'000;    ///< the I/O cycle
  std::string token;               ///< fault commands need it
  std::vector<LiveFault> faults;
  std::string name;  ///< what the server calls itself ("hehpa-emu run")
};

/// The live view of one run: a LiveTap for the session, and the server behind it.
class LiveView : public LiveTap {
 public:
  /// The port it listens on (the one asked for, or the kernel's choice for 0).
  virtual int port() const = 0;
  /// The run has ended (`state`: "stopped", "interrupted", "overrun", "solver_failure"): clients see
  /// it in /status; then the server closes their connections and stops. Idempotent.
  virtual void Finish(const std::string& state) = 0;
  /// For summary.json's `live`: samples published, dropped at the hand-off and per client, clients
  /// seen, fault commands taken and refused.
  virtual nlohmann::ordered_json Statistics() const = 0;
};

using LiveViewFactory = std::function<std::unique_ptr<LiveView>(const LiveOptions&)>;

/// Makes `--live` available (hehpa_hil_live's RegisterLiveServer calls it).
void RegisterLiveView(LiveViewFactory factory);
/// Starts the live view's server. Throws ConfigError when this program has none, or the address
/// cannot be listened on (naming it and why).
std::unique_ptr<LiveView> OpenLiveView(const LiveOptions& options);
/// A random 128-bit token, as 32 hex digits.
std::string NewLiveToken();

}  // namespace hehpa::hil
