// SPDX-License-Identifier: Apache-2.0
#pragma once
// The bus contract (io_bridge/bus_schema.json, compiled in): every message between the plant and a
// controller, with each signal's layout and scaling. The codecs, the DBC and the DDS types all follow
// this one description.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace hehpa::io_bridge {

struct SignalSpec {
  std::string name;
  int start_bit = 0;  ///< least significant bit, DBC numbering (little-endian: bit i of byte i/8)
  int length = 0;     ///< bits, 1..64
  bool little_endian = true;
  bool is_signed = false;
  double factor = 1;  ///< physical = raw * factor + offset
  double offset = 0;
  double min = 0;  ///< physical range the receiver accepts
  double max = 0;
  std::string unit;
  std::string comment;
  std::vector<std::pair<std::int64_t, std::string>> values;  ///< named raw values (DBC VAL_)
  // Derived: the raw values that decode inside [min, max].
  std::int64_t raw_min = 0;
  std::int64_t raw_max = 0;
};

struct MessageSpec {
  std::string name;
  std::uint32_t id = 0;   ///< 11-bit CAN identifier
  int length = 8;         ///< bytes
  int cycle_time_us = 0;  ///< 0: sent on events
  std::string sender;
  std::uint16_t data_id = 0;  ///< E2E data id: enters the CRC, so a frame under another id fails it
  std::string comment;
  std::vector<SignalSpec> signals;
  /// A CAN FD frame (length 8..64, one of the FD sizes), sent with --can-fd instead of the classic
  /// messages in `replaces`, whose signals it carries (same names and scaling).
  bool fd = false;
  std::vector<std::string> replaces;

  /// The signal named `name`; throws std::out_of_range if there is none.
  const SignalSpec& Signal(std::string_view name) const;
  int SignalIndex(std::string_view name) const;  ///< -1 if none
};

class BusSchema {
 public:
  /// Parses and validates a schema document; throws ConfigError naming the message and signal.
  static BusSchema Parse(std::string_view json_text);
  /// The built-in contract (io_bridge/bus_schema.json).
  static const BusSchema& Builtin();

  const std::string& name() const { return name_; }
  const std::vector<std::string>& nodes() const { return nodes_; }
  /// The I/O cycle the cycle times are written for: a message with this cycle time goes out every
  /// I/O cycle, whatever the run's (CycleTimeUs).
  int io_cycle_us() const { return io_cycle_us_; }
  /// The message's cycle time [us] at an I/O cycle of `io_us` (0: the schema's own).
  int CycleTimeUs(const MessageSpec& message, int io_us = 0) const {
    return io_us > 0 && message.cycle_time_us == io_cycle_us_ ? io_us : message.cycle_time_us;
  }
  const std::vector<MessageSpec>& messages() const { return messages_; }
  /// Null for an id the schema does not define.
  const MessageSpec* FindById(std::uint32_t id) const;
  /// Throws std::out_of_range for an unknown name.
  const MessageSpec& Message(std::string_view name) const;

 private:
  std::string name_;
  std::vector<std::string> nodes_;
  int io_cycle_us_ = 0;
  std::vector<MessageSpec> messages_;
};

/// The header every message carries (AUTOSAR E2E profile 1 style).
inline constexpr int kCrcByte = 0;          ///< CRC-8 in byte 0
inline constexpr int kCounterStartBit = 8;  ///< alive counter in the low nibble of byte 1
inline constexpr int kCounterModulo = 15;   ///< 0..14, then 0 again (15 is never sent)

}  // namespace hehpa::io_bridge
