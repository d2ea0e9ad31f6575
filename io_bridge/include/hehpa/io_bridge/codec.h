// SPDX-License-Identifier: Apache-2.0
#pragma once
// Signal and frame codecs that follow the bus schema: bit layout, scaling, E2E protection (CRC-8 SAE
// J1850 over the data id and payload, 4-bit alive counter), and the receiver's checks.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string_view>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"
#include "hehpa/io_bridge/can_bus.h"

namespace hehpa::io_bridge {

/// CRC-8/SAE-J1850: polynomial 0x1D, initial 0xFF, final xor 0xFF, not reflected ("123456789" -> 0x4B).
std::uint8_t Crc8SaeJ1850(const std::uint8_t* data, std::size_t length);

/// The E2E CRC of a frame: over the data id (low byte, high byte) then bytes 1..length-1.
std::uint8_t E2eCrc(const MessageSpec& message, const std::uint8_t* payload);

/// The signal's raw bits (unsigned, as laid out) and as a signed or unsigned integer.
std::uint64_t ReadRawBits(const std::uint8_t* data, const SignalSpec& signal);
void WriteRawBits(std::uint8_t* data, const SignalSpec& signal, std::uint64_t bits);
std::int64_t RawValue(const std::uint8_t* data, const SignalSpec& signal);

enum class EncodeStatus {
  kOk,
  kSaturated,  ///< outside min..max: the nearest end was sent
  kNotFinite,  ///< NaN or infinite: nothing was written
};

/// Writes `value` scaled and rounded to the nearest raw value, saturated to the signal's range.
EncodeStatus EncodeSignal(const SignalSpec& signal, double value, std::uint8_t* data);
/// The physical value of the signal; `in_range` false when the raw value is outside min..max.
double DecodeSignal(const SignalSpec& signal, const std::uint8_t* data, bool* in_range = nullptr);
/// What a receiver sees for `value`: the decode of its encode (NaN stays NaN).
double Quantize(const SignalSpec& signal, double value);

/// Builds the frames of one message: signal values by name or index, counter and CRC stamped on
/// Finish(). Keeps the alive counter between frames.
class MessageSender {
 public:
  explicit MessageSender(const MessageSpec& message) : message_(&message) {}
  /// Starts a frame with every signal raw 0 (then Set the signals it carries).
  CanFrame Begin() const;
  /// Encodes one signal; the status says whether it saturated or could not be encoded.
  EncodeStatus Set(CanFrame& frame, int signal_index, double value) const;
  /// Stamps the next alive counter and the CRC.
  void Finish(CanFrame& frame);
  const MessageSpec& spec() const { return *message_; }

 private:
  const MessageSpec* message_;
  std::uint8_t counter_ = 0;
};

enum class RejectReason : int {
  kWrongLength = 0,
  kBadCrc,
  kBadCounter,  ///< repeated, skipped, or the invalid value 15
  kOutOfRange,
  kUnknownId,
};
inline constexpr int kRejectReasonCount = 5;
std::string_view ToString(RejectReason reason);

struct RejectionCounts {
  std::array<std::uint64_t, kRejectReasonCount> by_reason{};
  std::uint64_t operator[](RejectReason r) const { return by_reason[static_cast<std::size_t>(r)]; }
  std::uint64_t total() const;
};

/// The receiver's checks, in order: known id, length, CRC, alive counter, every signal in range. Error
/// frames are not messages: they pass through with no message and no rejection (transports count them). A
/// rejected frame is counted by reason and never applied. After a skipped counter the receiver
/// follows the new sequence (the next frame in it is accepted); a repeated one changes nothing.
class FrameValidator {
 public:
  explicit FrameValidator(const BusSchema& schema) : schema_(&schema) {}
  struct Result {
    const MessageSpec* message = nullptr;  ///< the message, when the id is known
    std::optional<RejectReason> rejected;
  };
  Result Check(const CanFrame& frame);
  /// Only the messages `accepted_sender` sends are wanted; others are ignored (not counted), so a
  /// node does not reject the traffic of its own side on a shared bus.
  void AcceptOnlyFrom(std::string sender) { accepted_sender_ = std::move(sender); }
  /// Forgets the counter sequences (after a restart of the other side).
  void ResetSequences() { last_counter_.clear(); }
  const RejectionCounts& rejections() const { return rejections_; }

 private:
  const BusSchema* schema_;
  std::string accepted_sender_;
  std::map<std::uint32_t, std::uint8_t> last_counter_;
  RejectionCounts rejections_;
};

}  // namespace hehpa::io_bridge
