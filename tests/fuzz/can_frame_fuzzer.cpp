// SPDX-License-Identifier: Apache-2.0
// libFuzzer: arbitrary frames into every decoder and both receive paths (the plant's and the
// controller's endpoint behind a CanController). Each frame of the input is 11 bytes: flags, id (2),
// length, 7 data bytes after the CRC; flag bit 0 asks the harness to seal the frame with a valid CRC
// and the next counter, so the fuzzer gets past the E2E checks into the signal decoders.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "hehpa/io_bridge/can_log.h"
#include "hehpa/io_bridge/codec.h"
#include "hehpa/io_bridge/protocol.h"

namespace {

using namespace hehpa::io_bridge;

// A CanController that only delivers what the fuzzer hands it.
class FuzzController final : public CanController {
 public:
  void Start() override {}
  void Stop() override {}
  SendStatus Send(const CanFrame&) override { return SendStatus::kSent; }
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds) override { return 0; }
  TransportStatistics statistics() const override { return {}; }
  std::string name() const override { return "fuzz0"; }
  void Deliver(const CanFrame& frame) {
    for (const auto& h : handlers_) h(frame);
  }

 private:
  std::vector<FrameHandler> handlers_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const BusSchema& schema = BusSchema::Builtin();
  FuzzController plant_can, controller_can;
  PlantBusEndpoint plant(plant_can);
  ControllerBusEndpoint controller(controller_can);
  std::uint8_t counter = 0;
  for (std::size_t at = 0; at + 11 <= size; at += 11) {
    const std::uint8_t* f = data + at;
    CanFrame frame;
    frame.error = (f[0] & 0x02) != 0;
    frame.extended = (f[0] & 0x04) != 0;
    frame.fd = (f[0] & 0x08) != 0;
    frame.id = static_cast<std::uint32_t>(f[1] | (f[2] << 8)) & (frame.extended ? 0x1FFFFFFFU : 0x7FFU);
    frame.length = static_cast<std::uint8_t>(f[3] % 65);
    for (int i = 0; i < 7; ++i) frame.data[static_cast<std::size_t>(1 + i)] = f[4 + i];
    if (f[0] & 0x01) {
      if (const MessageSpec* m = schema.FindById(frame.id)) {
        frame.data[1] = static_cast<std::uint8_t>((frame.data[1] & 0xF0) | (counter++ % kCounterModulo));
        frame.data[0] = E2eCrc(*m, frame.data.data());
      }
    }
    // Every decoder on every message layout, whatever the frame's id.
    for (const MessageSpec& m : schema.messages()) {
      for (const SignalSpec& s : m.signals) {
        bool in_range = false;
        (void)DecodeSignal(s, frame.data.data(), &in_range);
      }
    }
    (void)CandumpLine(frame, "fuzz0", 1);
    plant_can.Deliver(frame);
    controller_can.Deliver(frame);
  }
  (void)plant.Take();
  (void)controller.TakeSamples();
  return 0;
}
