// SPDX-License-Identifier: Apache-2.0
#pragma once
// The narrow CAN port every transport implements (SocketCAN here; an in-memory bus for tests), in the
// style of Vector SIL Kit's CAN controller: Start, Send, AddFrameHandler, and Poll to receive.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "hehpa/emulator/errors.h"

namespace hehpa::io_bridge {

struct CanFrame {
  std::uint32_t id = 0;  ///< identifier without flag bits (error class for error frames)
  bool extended = false;
  bool fd = false;               ///< CAN FD frame
  bool bit_rate_switch = false;  ///< CAN FD with BRS
  bool error = false;            ///< an error frame reported by the controller
  std::uint8_t length = 0;       ///< payload bytes
  std::array<std::uint8_t, 64> data{};
  std::int64_t timestamp_ns = 0;  ///< CLOCK_REALTIME of reception (kernel timestamp), 0 if unknown
};

/// Counters every transport keeps.
struct TransportStatistics {
  std::uint64_t sent = 0;
  std::uint64_t received = 0;
  std::uint64_t dropped_no_buffer = 0;   ///< sends refused with ENOBUFS (frame dropped, not fatal)
  std::uint64_t rx_queue_overflows = 0;  ///< frames the kernel dropped before we read them (SO_RXQ_OVFL)
  std::uint64_t error_frames = 0;
  std::uint64_t malformed_reads = 0;  ///< reads of neither CAN_MTU nor CANFD_MTU bytes
  std::uint64_t send_failures = 0;    ///< other send errors
};

enum class SendStatus {
  kSent,
  kNoBuffer,  ///< the transmit queue was full; the frame is dropped and counted
  kFailed,    ///< another error, counted
};

/// Setup errors of a transport (an interface that does not exist, a socket call refused).
class TransportError : public emulator::SetupError {
 public:
  explicit TransportError(const std::string& message) : emulator::SetupError(message) {}
};

class CanController {
 public:
  using FrameHandler = std::function<void(const CanFrame&)>;
  virtual ~CanController() = default;
  /// Opens the interface; throws TransportError naming it and the failing call with errno.
  virtual void Start() = 0;
  virtual void Stop() = 0;
  virtual SendStatus Send(const CanFrame& frame) = 0;
  virtual void AddFrameHandler(FrameHandler handler) = 0;
  /// Calls the handlers for every frame that has arrived, waiting up to `timeout` for the first one.
  /// Returns the number of frames delivered.
  virtual int Poll(std::chrono::microseconds timeout) = 0;
  virtual TransportStatistics statistics() const = 0;
  /// Interface name, for logs ("vcan0").
  virtual std::string name() const = 0;
};

/// An in-memory bus: a frame one attached controller sends reaches every other started one (not
/// itself), in order. The controllers may be used from different threads, one thread each; Poll
/// waits up to its timeout for a frame.
class LoopbackCanBus {
 public:
  LoopbackCanBus();
  ~LoopbackCanBus();
  std::unique_ptr<CanController> Attach(const std::string& name);

  struct State;

 private:
  std::shared_ptr<State> state_;
};

}  // namespace hehpa::io_bridge
