// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/codec.h"

#include <cmath>
#include <limits>

namespace hehpa::io_bridge {

std::uint8_t Crc8SaeJ1850(const std::uint8_t* data, std::size_t length) {
  std::uint8_t crc = 0xFF;
  for (std::size_t i = 0; i < length; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc & 0x80) ? static_cast<std::uint8_t>((crc << 1) ^ 0x1D) : static_cast<std::uint8_t>(crc << 1);
  }
  return crc ^ 0xFF;
}

std::uint8_t E2eCrc(const MessageSpec& message, const std::uint8_t* payload) {
  std::array<std::uint8_t, 2 + 64> bytes{};
  bytes[0] = static_cast<std::uint8_t>(message.data_id & 0xFF);
  bytes[1] = static_cast<std::uint8_t>(message.data_id >> 8);
  const auto n = static_cast<std::size_t>(message.length);
  for (std::size_t i = 1; i < n; ++i) bytes[1 + i] = payload[i];
  return Crc8SaeJ1850(bytes.data(), 1 + n);
}

std::uint64_t ReadRawBits(const std::uint8_t* data, const SignalSpec& signal) {
  // Little-endian: bit b of the frame is bit b % 8 of byte b / 8.
  std::uint64_t bits = 0;
  for (int i = 0; i < signal.length; ++i) {
    const int b = signal.start_bit + i;
    bits |= static_cast<std::uint64_t>((data[b / 8] >> (b % 8)) & 1U) << i;
  }
  return bits;
}

void WriteRawBits(std::uint8_t* data, const SignalSpec& signal, std::uint64_t bits) {
  for (int i = 0; i < signal.length; ++i) {
    const int b = signal.start_bit + i;
    const auto mask = static_cast<std::uint8_t>(1U << (b % 8));
    if ((bits >> i) & 1U) {
      data[b / 8] |= mask;
    } else {
      data[b / 8] &= static_cast<std::uint8_t>(~mask);
    }
  }
}

std::int64_t RawValue(const std::uint8_t* data, const SignalSpec& signal) {
  const std::uint64_t bits = ReadRawBits(data, signal);
  if (!signal.is_signed || signal.length == 64) return static_cast<std::int64_t>(bits);
  const std::uint64_t sign = std::uint64_t{1} << (signal.length - 1);
  return (bits & sign) ? static_cast<std::int64_t>(bits | ~((sign << 1) - 1)) : static_cast<std::int64_t>(bits);
}

EncodeStatus EncodeSignal(const SignalSpec& signal, double value, std::uint8_t* data) {
  if (!std::isfinite(value)) return EncodeStatus::kNotFinite;
  const double scaled = std::round((value - signal.offset) / signal.factor);
  std::int64_t raw = 0;
  EncodeStatus status = EncodeStatus::kOk;
  if (scaled < static_cast<double>(signal.raw_min)) {
    raw = signal.raw_min;
    status = EncodeStatus::kSaturated;
  } else if (scaled > static_cast<double>(signal.raw_max)) {
    raw = signal.raw_max;
    status = EncodeStatus::kSaturated;
  } else {
    raw = static_cast<std::int64_t>(scaled);
  }
  const std::uint64_t mask = signal.length == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << signal.length) - 1;
  WriteRawBits(data, signal, static_cast<std::uint64_t>(raw) & mask);
  return status;
}

double DecodeSignal(const SignalSpec& signal, const std::uint8_t* data, bool* in_range) {
  const std::int64_t raw = RawValue(data, signal);
  if (in_range != nullptr) *in_range = raw >= signal.raw_min && raw <= signal.raw_max;
  return static_cast<double>(raw) * signal.factor + signal.offset;
}

double Quantize(const SignalSpec& signal, double value) {
  std::array<std::uint8_t, 64> scratch{};
  if (EncodeSignal(signal, value, scratch.data()) == EncodeStatus::kNotFinite) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return DecodeSignal(signal, scratch.data());
}

CanFrame MessageSender::Begin() const {
  CanFrame frame;
  frame.id = message_->id;
  frame.length = static_cast<std::uint8_t>(message_->length);
  frame.fd = message_->fd;  // a transport sends it as CAN FD (with bit-rate switch) whatever its own setting
  frame.bit_rate_switch = message_->fd;
  return frame;
}

EncodeStatus MessageSender::Set(CanFrame& frame, int signal_index, double value) const {
  return EncodeSignal(message_->signals.at(static_cast<std::size_t>(signal_index)), value, frame.data.data());
}

void MessageSender::Finish(CanFrame& frame) {
  frame.data[1] = static_cast<std::uint8_t>((frame.data[1] & 0xF0) | (counter_ & 0x0F));
  counter_ = static_cast<std::uint8_t>((counter_ + 1) % kCounterModulo);
  frame.data[kCrcByte] = E2eCrc(*message_, frame.data.data());
}

std::string_view ToString(RejectReason reason) {
  switch (reason) {
    case RejectReason::kWrongLength: return "wrong_length";
    case RejectReason::kBadCrc: return "bad_crc";
    case RejectReason::kBadCounter: return "bad_counter";
    case RejectReason::kOutOfRange: return "out_of_range";
    case RejectReason::kUnknownId: return "unknown_id";
  }
  return "?";
}

std::uint64_t RejectionCounts::total() const {
  std::uint64_t sum = 0;
  for (const auto n : by_reason) sum += n;
  return sum;
}

FrameValidator::Result FrameValidator::Check(const CanFrame& frame) {
  Result result;
  const auto reject = [&](RejectReason reason) {
    ++rejections_.by_reason[static_cast<std::size_t>(reason)];
    result.rejected = reason;
    return result;
  };
  if (frame.error) return result;  // the transport counts error frames; they carry no message
  if (frame.extended) return reject(RejectReason::kUnknownId);
  result.message = schema_->FindById(frame.id);
  if (result.message == nullptr) return reject(RejectReason::kUnknownId);
  if (!accepted_sender_.empty() && result.message->sender != accepted_sender_) {
    result.message = nullptr;  // our own side's traffic on a shared bus: not for us, not an error
    return result;
  }
  const MessageSpec& m = *result.message;
  if (frame.length != m.length) return reject(RejectReason::kWrongLength);
  if (frame.data[kCrcByte] != E2eCrc(m, frame.data.data())) return reject(RejectReason::kBadCrc);
  const auto counter = static_cast<std::uint8_t>(frame.data[1] & 0x0F);
  if (counter >= kCounterModulo) return reject(RejectReason::kBadCounter);
  if (const auto last = last_counter_.find(frame.id); last != last_counter_.end()) {
    if (counter == last->second) return reject(RejectReason::kBadCounter);  // repeated: keep the sequence
    const bool in_sequence = counter == (last->second + 1) % kCounterModulo;
    last->second = counter;  // a skip resynchronises on the new value
    if (!in_sequence) return reject(RejectReason::kBadCounter);
  } else {
    last_counter_[frame.id] = counter;
  }
  for (const SignalSpec& s : m.signals) {
    bool in_range = true;
    DecodeSignal(s, frame.data.data(), &in_range);
    if (!in_range) return reject(RejectReason::kOutOfRange);
  }
  return result;
}

}  // namespace hehpa::io_bridge
