// SPDX-License-Identifier: Apache-2.0
#pragma once
// The transport's port for bus faults: every message of the plant (what it sends, and the commands
// it receives) is submitted to a MessageGate, which decides whether it goes now, later, twice, after
// the next one, corrupted, or not at all. The transport supplies the two ways to deliver it (intact
// and corrupted: a CAN frame with a flipped payload bit, whose CRC-8 then fails; a DDS sample whose
// value check fails) and calls Flush() to release what is due. The gate knows nothing of CAN or DDS,
// and the transport nothing of fault scenarios (hil::BusFaultGate implements the port from one).

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>

#include "hehpa/io_bridge/can_bus.h"

namespace hehpa::io_bridge {

/// What a transport says a message is.
enum class MessageClass {
  kSensors,  ///< the plant's sensor frames or samples
  kStatus,   ///< Status and Diagnostics
  kCommand,  ///< ValveCommand or ValveSetpoint, as the plant receives it
  kOther,    ///< Tick, Control, FaultCommand
};

class MessageGate {
 public:
  using Action = std::function<void()>;
  using Clock = std::chrono::steady_clock;
  virtual ~MessageGate() = default;
  /// One message: `send` delivers it intact, `send_corrupted` damaged.
  virtual void Submit(MessageClass message, const Action& send, const Action& send_corrupted) = 0;
  /// Releases the delayed messages that are due (call from every send and poll of the transport).
  virtual void Flush() = 0;
  /// When the next delayed message is due, if any (a poll waits no longer than this).
  virtual std::optional<Clock::time_point> NextDue() const = 0;
  /// CAN error frames due since the last call (the CAN transport sends them).
  virtual int TakeErrorFramesDue() = 0;
};

/// The class of a CAN frame, by the schema's ids.
MessageClass ClassOfFrame(std::uint32_t id);

/// A CAN controller behind a gate: the plant's frames pass it on the way out, the commands on the way
/// in. The gate must outlive it.
std::unique_ptr<CanController> WithMessageGate(std::unique_ptr<CanController> inner, MessageGate& gate);

}  // namespace hehpa::io_bridge
