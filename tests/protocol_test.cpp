// The HEHPA protocol over an in-memory CAN bus: the transport-independent cases of link_cases.cpp
// (lockstep identical to sim --bus-quantization, the watchdog, resets, stop, start timeout) on CAN
// frames, and what is CAN's own: frames with a broken CRC are rejected and never applied.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "hehpa/io_bridge/codec.h"
#include "link_cases.h"

namespace hehpa::testing {
namespace {

using bus::LoopbackCanBus;

// The loopback bus with a CanController for each end; `raw` is the controller side's, for frames
// the protocol would never send.
struct CanMedium {
  LoopbackCanBus bus;
  std::unique_ptr<bus::CanController> plant_can, controller_can;
};

LinkPair LoopbackCanLinks(bus::RunMode /*mode*/, double /*watchdog_s*/) {
  auto medium = std::make_shared<CanMedium>();
  medium->plant_can = medium->bus.Attach("plant");
  medium->controller_can = medium->bus.Attach("controller");
  medium->plant_can->Start();
  medium->controller_can->Start();
  LinkPair links;
  links.plant = std::make_unique<bus::CanPlantLink>(*medium->plant_can);
  links.controller = std::make_unique<bus::CanControllerLink>(*medium->controller_can);
  links.medium = medium;
  return links;
}

// The bus faults at the frame level, under the protocol: a CanController behind the gate.
void AddCanFaults(LinkPair& links, bus::BusFaultGate& gate) {
  auto medium = std::static_pointer_cast<CanMedium>(links.medium);
  links.plant.reset();  // its handlers live in the controller it was built on: both go
  medium->plant_can = bus::WithBusFaults(medium->bus.Attach("plant"), gate);
  medium->plant_can->Start();
  links.plant = std::make_unique<bus::CanPlantLink>(*medium->plant_can);
}

INSTANTIATE_TEST_SUITE_P(Can, LinkProtocolTest,
                         ::testing::Values(Transport{"loopback_can", LoopbackCanLinks, 250e-6, AddCanFaults}),
                         TransportName);

TEST(ProtocolTest, ARejectedCommandIsNeverApplied) {
  // A controller whose every other command is corrupted on the wire: the plant holds the last valid
  // one and counts the bad CRCs.
  LinkPair links = LoopbackCanLinks(bus::RunMode::kLockstep, 250e-6);
  bus::CanController& raw = *std::static_pointer_cast<CanMedium>(links.medium)->controller_can;
  const BusRun run = RunAgainst(
      std::move(links),
      [&raw](bus::ControllerLink& link) {
        bus::MessageSender corrupt(bus::BusSchema::Builtin().Message("ValveCommand"));
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (std::chrono::steady_clock::now() < give_up) {
          for (const auto& sample : link.Poll(std::chrono::microseconds(50'000))) {
            if (sample.status.state == bus::PlantRunState::kWaiting) link.SendControl(bus::ControlCommand::kStart);
            if (sample.status.state == bus::PlantRunState::kStopped) return;
            if (sample.status.state != bus::PlantRunState::kRunning) continue;
            const std::uint32_t k = sample.status.step;
            link.SendCommand({0.5, 5.0});  // valid
            if (k % 2 == 1) {              // then a wild one with a broken CRC
              bus::CanFrame frame = corrupt.Begin();
              corrupt.Set(frame, 2, 9.0);
              corrupt.Finish(frame);
              frame.data[0] ^= 0xFF;
              raw.Send(frame);
            }
            link.SendTick(k);
          }
        }
      },
      0.002);
  for (const TraceRow& row : run.rows.rows) {
    if (row.k > 0) {
      EXPECT_NEAR(row.valves.u_s, 0.5, 1e-5) << row.k;
    }
  }
  EXPECT_GE(run.driver->rejections()[bus::RejectReason::kBadCrc], 9u);
  EXPECT_EQ(run.driver->watchdog_trips(), 0u);
}

TEST(ProtocolTest, ANotFiniteCommandIsNotSent) {
  // A NaN from a controller is never encoded as some value: the frame stays unsent.
  LinkPair links = LoopbackCanLinks(bus::RunMode::kLockstep, 250e-6);
  links.controller->SendCommand({std::nan(""), 5.0});
  const bus::PlantInbox inbox = links.plant->Poll(std::chrono::microseconds(1000));
  EXPECT_FALSE(inbox.command);
  bool counted = false;
  for (const auto& [key, value] : links.controller->counters()) counted |= key == "unsent_frames" && value == 1;
  EXPECT_TRUE(counted);
}

}  // namespace
}  // namespace hehpa::testing
