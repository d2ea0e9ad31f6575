// SPDX-License-Identifier: Apache-2.0
#pragma once
// A CanController that writes every frame sent and received through it in `candump -L` format:
// "(seconds.microseconds) interface id#data" (id##flags+data for CAN FD), replayable with canplayer.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "hehpa/io_bridge/can_bus.h"

namespace hehpa::io_bridge {

/// One log line, without the newline. `timestamp_ns` is CLOCK_REALTIME.
std::string CandumpLine(const CanFrame& frame, const std::string& interface, std::int64_t timestamp_ns);

class LoggingCanController final : public CanController {
 public:
  /// Throws TransportError if the log cannot be created.
  LoggingCanController(std::unique_ptr<CanController> inner, const std::string& log_path);
  ~LoggingCanController() override;

  void Start() override { inner_->Start(); }
  void Stop() override { inner_->Stop(); }
  SendStatus Send(const CanFrame& frame) override;
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds timeout) override { return inner_->Poll(timeout); }
  TransportStatistics statistics() const override { return inner_->statistics(); }
  std::string name() const override { return inner_->name(); }

 private:
  void Write(const CanFrame& frame, std::int64_t timestamp_ns);
  std::unique_ptr<CanController> inner_;
  std::FILE* log_ = nullptr;
  std::vector<FrameHandler> handlers_;
};

}  // namespace hehpa::io_bridge
