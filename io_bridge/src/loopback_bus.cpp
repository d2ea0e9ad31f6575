// SPDX-License-Identifier: Apache-2.0
#include <condition_variable>
#include <deque>
#include <mutex>
#include <vector>

#include "hehpa/io_bridge/can_bus.h"

namespace hehpa::io_bridge {

struct LoopbackCanBus::State {
  struct Node {
    std::deque<CanFrame> inbox;
    bool started = false;
    std::condition_variable arrived;
  };
  std::mutex mutex;  // guards every node's inbox and the node list
  std::vector<std::shared_ptr<Node>> nodes;
};

namespace {

// Thread-safe: nodes may live on different threads (a plant session and a controller node).
class LoopbackController final : public CanController {
 public:
  LoopbackController(std::shared_ptr<LoopbackCanBus::State> bus, std::string name)
      : bus_(std::move(bus)), node_(std::make_shared<LoopbackCanBus::State::Node>()), name_(std::move(name)) {
    const std::lock_guard<std::mutex> lock(bus_->mutex);
    bus_->nodes.push_back(node_);
  }
  void Start() override {
    const std::lock_guard<std::mutex> lock(bus_->mutex);
    node_->started = true;
  }
  void Stop() override {
    const std::lock_guard<std::mutex> lock(bus_->mutex);
    node_->started = false;
  }
  SendStatus Send(const CanFrame& frame) override {
    {
      const std::lock_guard<std::mutex> lock(bus_->mutex);
      for (const auto& node : bus_->nodes) {
        if (node != node_ && node->started) {
          node->inbox.push_back(frame);
          node->arrived.notify_one();
        }
      }
    }
    ++stats_.sent;
    return SendStatus::kSent;
  }
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds timeout) override {
    std::deque<CanFrame> frames;
    {
      std::unique_lock<std::mutex> lock(bus_->mutex);
      node_->arrived.wait_for(lock, timeout, [&] { return !node_->inbox.empty(); });
      frames.swap(node_->inbox);
    }
    for (const CanFrame& frame : frames) {
      ++stats_.received;
      for (const auto& handler : handlers_) handler(frame);
    }
    return static_cast<int>(frames.size());
  }
  TransportStatistics statistics() const override { return stats_; }
  std::string name() const override { return name_; }

 private:
  std::shared_ptr<LoopbackCanBus::State> bus_;
  std::shared_ptr<LoopbackCanBus::State::Node> node_;
  std::string name_;
  std::vector<FrameHandler> handlers_;  // used by the owning thread only
  TransportStatistics stats_;           // likewise
};

}  // namespace

LoopbackCanBus::LoopbackCanBus() : state_(std::make_shared<State>()) {}
LoopbackCanBus::~LoopbackCanBus() = default;

std::unique_ptr<CanController> LoopbackCanBus::Attach(const std::string& name) {
  return std::make_unique<LoopbackController>(state_, name);
}

}  // namespace hehpa::io_bridge
