// SPDX-License-Identifier: Apache-2.0
// The HEHPA protocol over an in-memory CAN bus: the transport-independent cases of link_cases.cpp
// (lockstep identical to sim --bus-quantization, the watchdog, resets, stop, start timeout) on CAN
// frames, and what is CAN's own: frames with a broken CRC are rejected and never applied.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "hehpa/io_bridge/codec.h"
#include "link_cases.h"
#include "test_support.h"

namespace hehpa::testing {
namespace {

using io_bridge::LoopbackCanBus;

// The loopback bus with a CanController for each end; `raw` is the controller side's, for frames
// the protocol would never send.
struct CanMedium {
  LoopbackCanBus bus;
  std::unique_ptr<io_bridge::CanController> plant_can, controller_can;
};

LinkPair LoopbackCanLinks(io_bridge::RunMode /*mode*/, double /*watchdog_s*/) {
  auto medium = std::make_shared<CanMedium>();
  medium->plant_can = medium->bus.Attach("plant");
  medium->controller_can = medium->bus.Attach("controller");
  medium->plant_can->Start();
  medium->controller_can->Start();
  LinkPair links;
  links.plant = std::make_unique<io_bridge::CanPlantLink>(*medium->plant_can);
  links.controller = std::make_unique<io_bridge::CanControllerLink>(*medium->controller_can);
  links.medium = medium;
  return links;
}

// The bus faults at the frame level, under the protocol: a CanController behind the gate.
void AddCanFaults(LinkPair& links, io_bridge::MessageGate& gate) {
  auto medium = std::static_pointer_cast<CanMedium>(links.medium);
  links.plant.reset();  // its handlers live in the controller it was built on: both go
  medium->plant_can = io_bridge::WithMessageGate(medium->bus.Attach("plant"), gate);
  medium->plant_can->Start();
  links.plant = std::make_unique<io_bridge::CanPlantLink>(*medium->plant_can);
}

INSTANTIATE_TEST_SUITE_P(Can, LinkProtocolTest,
                         ::testing::Values(Transport{"loopback_can", LoopbackCanLinks, 250e-6, AddCanFaults}),
                         TransportName);

TEST(ProtocolTest, ARejectedCommandIsNeverApplied) {
  // A controller whose every other command is corrupted on the wire: the plant holds the last valid
  // one and counts the bad CRCs.
  LinkPair links = LoopbackCanLinks(io_bridge::RunMode::kLockstep, 250e-6);
  io_bridge::CanController& raw = *std::static_pointer_cast<CanMedium>(links.medium)->controller_can;
  const BusRun run = RunAgainst(
      std::move(links),
      [&raw](io_bridge::ControllerLink& link) {
        io_bridge::MessageSender corrupt(io_bridge::BusSchema::Builtin().Message("ValveCommand"));
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (std::chrono::steady_clock::now() < give_up) {
          for (const auto& sample : link.Poll(std::chrono::microseconds(50'000))) {
            if (sample.status.state == io_bridge::PlantRunState::kWaiting)
              link.SendControl(io_bridge::ControlCommand::kStart);
            if (sample.status.state == io_bridge::PlantRunState::kStopped) return;
            if (sample.status.state != io_bridge::PlantRunState::kRunning) continue;
            const std::uint32_t k = sample.status.step;
            link.SendCommand({0.5, 5.0});  // valid
            if (k % 2 == 1) {              // then a wild one with a broken CRC
              io_bridge::CanFrame frame = corrupt.Begin();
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
  EXPECT_GE(run.node->rejections()[io_bridge::RejectReason::kBadCrc], 9u);
  EXPECT_EQ(run.node->watchdog_trips(), 0u);
}

TEST(ProtocolTest, ANotFiniteCommandIsNotSent) {
  // A NaN from a controller is never encoded as some value: the frame stays unsent.
  LinkPair links = LoopbackCanLinks(io_bridge::RunMode::kLockstep, 250e-6);
  links.controller->SendCommand({std::nan(""), 5.0});
  const io_bridge::PlantInbox inbox = links.plant->Poll(std::chrono::microseconds(1000));
  EXPECT_FALSE(inbox.command);
  bool counted = false;
  for (const auto& [key, value] : links.controller->counters()) counted |= key == "unsent_frames" && value == 1;
  EXPECT_TRUE(counted);
}

}  // namespace
}  // namespace hehpa::testing
