// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/can_log.h"

#include <cerrno>
#include <cstring>
#include <ctime>

namespace hehpa::io_bridge {
namespace {

std::int64_t RealtimeNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

constexpr std::uint32_t kErrorFlag = 0x20000000U;  // CAN_ERR_FLAG, as candump prints error frames

}  // namespace

std::string CandumpLine(const CanFrame& frame, const std::string& interface, std::int64_t timestamp_ns) {
  char head[96];
  const long long seconds = timestamp_ns / 1'000'000'000;
  const long long micros = (timestamp_ns % 1'000'000'000) / 1000;
  const bool long_id = frame.extended || frame.error;
  const std::uint32_t id = frame.error ? (frame.id | kErrorFlag) : frame.id;
  std::snprintf(head, sizeof head, long_id ? "(%lld.%06lld) %s %08X#" : "(%lld.%06lld) %s %03X#", seconds, micros,
                interface.c_str(), id);
  std::string line = head;
  if (frame.fd) {
    line += '#';
    line += frame.bit_rate_switch ? '1' : '0';  // flags nibble: BRS
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (int i = 0; i < frame.length; ++i) {
    line += kHex[frame.data[static_cast<std::size_t>(i)] >> 4];
    line += kHex[frame.data[static_cast<std::size_t>(i)] & 0xF];
  }
  return line;
}

LoggingCanController::LoggingCanController(std::unique_ptr<CanController> inner, const std::string& log_path)
    : inner_(std::move(inner)) {
  log_ = std::fopen(log_path.c_str(), "w");
  if (log_ == nullptr) throw TransportError("--can-log '" + log_path + "': " + std::strerror(errno));
  inner_->AddFrameHandler([this](const CanFrame& frame) {
    Write(frame, frame.timestamp_ns != 0 ? frame.timestamp_ns : RealtimeNowNs());
    for (const auto& handler : handlers_) handler(frame);
  });
}

LoggingCanController::~LoggingCanController() {
  if (log_ != nullptr) std::fclose(log_);
}

SendStatus LoggingCanController::Send(const CanFrame& frame) {
  const SendStatus status = inner_->Send(frame);
  if (status == SendStatus::kSent) Write(frame, RealtimeNowNs());
  return status;
}

void LoggingCanController::Write(const CanFrame& frame, std::int64_t timestamp_ns) {
  const std::string line = CandumpLine(frame, inner_->name(), timestamp_ns);
  std::fprintf(log_, "%s\n", line.c_str());
}

}  // namespace hehpa::io_bridge
