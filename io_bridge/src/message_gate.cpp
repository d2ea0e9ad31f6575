// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/message_gate.h"

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::io_bridge {

MessageClass ClassOfFrame(std::uint32_t id) {
  static const std::map<std::uint32_t, MessageClass> classes = [] {
    std::map<std::uint32_t, MessageClass> m;
    for (const MessageSpec& spec : BusSchema::Builtin().messages()) {
      MessageClass c = MessageClass::kOther;
      if (spec.name.rfind("Sensor", 0) == 0) c = MessageClass::kSensors;
      if (spec.name == "Status" || spec.name == "Diagnostics") c = MessageClass::kStatus;
      if (spec.name == "ValveCommand" || spec.name == "ValveSetpoint") c = MessageClass::kCommand;
      m[spec.id] = c;
    }
    return m;
  }();
  const auto it = classes.find(id);
  return it == classes.end() ? MessageClass::kOther : it->second;
}

namespace {

CanFrame Corrupted(CanFrame frame) {
  if (frame.length > 0) frame.data[0] ^= 0x10;  // a bit of the first byte: the CRC byte no longer matches
  return frame;
}

class FaultyCanController final : public CanController {
 public:
  FaultyCanController(std::unique_ptr<CanController> inner, MessageGate& gate) : inner_(std::move(inner)), gate_(gate) {
    inner_->AddFrameHandler([this](const CanFrame& frame) {
      const auto deliver = [this](const CanFrame& f) {
        for (const FrameHandler& h : handlers_) h(f);
      };
      if (frame.error) return deliver(frame);
      gate_.Submit(
          ClassOfFrame(frame.id), [deliver, frame] { deliver(frame); },
          [deliver, frame] { deliver(Corrupted(frame)); });
    });
  }
  void Start() override { inner_->Start(); }
  void Stop() override { inner_->Stop(); }
  SendStatus Send(const CanFrame& frame) override {
    SendErrorFrames();
    // The frame may go later or not at all: the inner controller counts what it really sends.
    gate_.Submit(
        ClassOfFrame(frame.id), [this, frame] { inner_->Send(frame); },
        [this, frame] { inner_->Send(Corrupted(frame)); });
    return SendStatus::kSent;
  }
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds timeout) override {
    SendErrorFrames();
    gate_.Flush();
    if (const auto due = gate_.NextDue()) {
      const auto until = std::chrono::duration_cast<std::chrono::microseconds>(*due - MessageGate::Clock::now());
      timeout = std::clamp(until, std::chrono::microseconds(0), timeout);
    }
    const int n = inner_->Poll(timeout);
    gate_.Flush();
    return n;
  }
  TransportStatistics statistics() const override { return inner_->statistics(); }
  std::string name() const override { return inner_->name(); }

 private:
  // CAN error frames on the bus: an error-passive node's view of a disturbed bus (CAN_ERR_PROT).
  void SendErrorFrames() {
    for (int i = gate_.TakeErrorFramesDue(); i > 0; --i) {
      CanFrame error;
      error.error = true;
      error.id = 0x008;  // CAN_ERR_PROT: protocol violation
      error.length = 8;
      error.data[2] = 0x04;  // CAN_ERR_PROT_BIT0: unable to send a dominant bit
      inner_->Send(error);
    }
  }

  std::unique_ptr<CanController> inner_;
  MessageGate& gate_;
  std::vector<FrameHandler> handlers_;
};

}  // namespace

std::unique_ptr<CanController> WithMessageGate(std::unique_ptr<CanController> inner, MessageGate& gate) {
  return std::make_unique<FaultyCanController>(std::move(inner), gate);
}

}  // namespace hehpa::io_bridge
