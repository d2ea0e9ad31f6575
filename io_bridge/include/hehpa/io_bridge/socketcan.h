// SPDX-License-Identifier: Apache-2.0
#pragma once
// SocketCAN transport: a raw CAN socket bound to an interface by name (vcan0 in CI, can0 on a bench),
// in the way can-utils does it: every system call checked with errno reported, reads checked against
// CAN_MTU / CANFD_MTU, kernel receive timestamps (SO_TIMESTAMPNS), kernel drop counts (SO_RXQ_OVFL),
// error frames subscribed and counted, ENOBUFS on send counted and the frame dropped.

#include <string>
#include <vector>

#include "hehpa/io_bridge/can_bus.h"

namespace hehpa::io_bridge {

class SocketCanController final : public CanController {
 public:
  struct Options {
    std::string interface;
    bool fd = false;               ///< send CAN FD frames (with bit-rate switch); receive both kinds
    int receive_buffer_bytes = 0;  ///< SO_RCVBUF; 0 keeps the kernel's default
  };
  explicit SocketCanController(Options options);
  ~SocketCanController() override;
  SocketCanController(const SocketCanController&) = delete;
  SocketCanController& operator=(const SocketCanController&) = delete;

  void Start() override;
  void Stop() override;
  SendStatus Send(const CanFrame& frame) override;
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds timeout) override;
  TransportStatistics statistics() const override { return stats_; }
  std::string name() const override { return options_.interface; }

 private:
  Options options_;
  int socket_ = -1;
  std::vector<FrameHandler> handlers_;
  TransportStatistics stats_;
};

}  // namespace hehpa::io_bridge
