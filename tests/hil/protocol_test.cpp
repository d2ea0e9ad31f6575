// SPDX-License-Identifier: Apache-2.0
// The HEHPA protocol over an in-memory CAN bus: the transport-independent cases of link_cases.cpp
// (lockstep identical to sim --bus-quantization, the watchdog, resets, stop, start timeout) on CAN
// frames, and what is CAN's own: frames with a broken CRC are rejected and never applied.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <thread>

#include "hehpa/hil/controller_node.h"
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

// Valve electronics over CAN: the controller node sends ValveSetpoint, the plant's valves close the
// spool loops at its step. Lockstep at a 1 ms I/O cycle (T_s = 1 ms) reproduces the in-process run
// through the bus codec bit for bit.
TEST(ProtocolTest, ValveElectronicsLockstepAtOneMillisecondIsIdenticalToSimWithBusQuantization) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.03;
  set.controller.T_s = 1e-3;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  config.io_steps = 10;
  config.valve_electronics = true;
  const SinusoidProfile profile(set.scenario);
  ControllerSource in_process(ControllerKind::kFtsmc, set, config.io_ns(), /*outer_loops_only=*/true);
  QuantizingSource quantized(in_process);
  Rows expected;
  ASSERT_FALSE(RunSession(set, config, profile, quantized, {&expected}).solver_failed);

  LinkPair links = LoopbackCanLinks(io_bridge::RunMode::kLockstep, 2.5e-3);
  ControllerNodeResult node;
  std::thread controller([&] {
    ControllerNodeOptions options{ControllerKind::kFtsmc, config.io_ns(), 10};
    options.reference = ReferenceSource::kBus;
    options.valve_electronics = true;
    node = RunControllerNode(*links.controller, set, nullptr, options);
  });
  PlantBusNodeOptions plant_options = PlantBusNodeOptionsFor(set, io_bridge::RunMode::kLockstep, config.io_ns());
  plant_options.valve_electronics = true;
  PlantBusNode plant(*links.plant, plant_options);
  Rows actual;
  const SessionResult result = RunSession(set, config, profile, plant, {&actual});
  controller.join();

  EXPECT_TRUE(result.stop_reason.empty()) << result.stop_reason;
  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(node.samples, 31u);
  EXPECT_EQ(node.incomplete_samples, 0u);
  EXPECT_EQ(plant.watchdog_trips(), 0u);
  EXPECT_FALSE(HasEvent(result, "ignored"));
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << "state differs at row " << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
    ASSERT_EQ(actual.rows[k].targets.chi_SVT_cmd, expected.rows[k].targets.chi_SVT_cmd) << k;
  }
  EXPECT_NE(expected.rows[11].valves.u_s, expected.rows[12].valves.u_s);  // the valves' loops run every step
}

// CAN FD packing (--can-fd): the sensors in one 32-byte frame and the reference in one 12-byte frame,
// E2E over all their bytes, the run identical to the classic one (the same scaling).
TEST(ProtocolTest, CanFdPackingCarriesEachSampleInOneSensorFrameAndIsIdenticalToSimWithBusQuantization) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.01;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);
  ControllerSource in_process(ControllerKind::kFtsmc, set, config.io_ns());
  QuantizingSource quantized(in_process);
  Rows expected;
  ASSERT_FALSE(RunSession(set, config, profile, quantized, {&expected}).solver_failed);

  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant");
  auto controller_can = bus.Attach("controller");
  auto monitor_can = bus.Attach("monitor");
  std::map<std::uint32_t, int> frames_by_id;
  std::map<std::uint32_t, int> length_by_id;
  bool all_fd = true;
  monitor_can->AddFrameHandler([&](const io_bridge::CanFrame& f) {
    ++frames_by_id[f.id];
    length_by_id[f.id] = f.length;
    const io_bridge::MessageSpec* m = io_bridge::BusSchema::Builtin().FindById(f.id);
    all_fd &= m != nullptr && f.fd == m->fd;
  });
  for (auto* c : {plant_can.get(), controller_can.get(), monitor_can.get()}) c->Start();
  io_bridge::CanPlantLink plant_link(*plant_can, /*fd_packing=*/true);
  io_bridge::CanControllerLink controller_link(*controller_can, /*fd_packing=*/true);
  ControllerNodeResult node;
  std::thread controller([&] {
    ControllerNodeOptions options{ControllerKind::kFtsmc, config.io_ns(), 10};
    options.reference = ReferenceSource::kBus;
    node = RunControllerNode(controller_link, set, nullptr, options);
  });
  PlantBusNode plant(plant_link, PlantBusNodeOptionsFor(set, io_bridge::RunMode::kLockstep, config.io_ns()));
  Rows actual;
  const SessionResult result = RunSession(set, config, profile, plant, {&actual});
  controller.join();
  monitor_can->Poll(std::chrono::microseconds(0));

  EXPECT_TRUE(result.stop_reason.empty()) << result.stop_reason;
  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(node.incomplete_samples, 0u);
  EXPECT_EQ(node.samples_without_reference, 0u);
  EXPECT_EQ(plant.rejections().total(), 0u);
  const io_bridge::BusSchema& schema = io_bridge::BusSchema::Builtin();
  EXPECT_EQ(frames_by_id[schema.Message("SensorsFd").id], 101);
  EXPECT_EQ(length_by_id[schema.Message("SensorsFd").id], 32);
  EXPECT_EQ(frames_by_id[schema.Message("ReferenceFd").id], 101);
  EXPECT_EQ(length_by_id[schema.Message("ReferenceFd").id], 12);
  EXPECT_EQ(frames_by_id.count(schema.Message("SensorsPiston").id), 0u);
  EXPECT_EQ(frames_by_id.count(schema.Message("ReferencePiston").id), 0u);
  EXPECT_TRUE(all_fd);
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << "state differs at row " << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
  }
}

TEST(ProtocolTest, AnFdFrameWithAByteChangedBeyondTheEighthFailsItsCrc) {
  // E2E covers the whole FD payload: a flipped bit in byte 30 of SensorsFd is a bad CRC.
  const io_bridge::MessageSpec& spec = io_bridge::BusSchema::Builtin().Message("SensorsFd");
  io_bridge::MessageSender sender(spec);
  io_bridge::CanFrame frame = sender.Begin();
  sender.Set(frame, spec.SignalIndex("a_P"), 1.0);
  sender.Finish(frame);
  io_bridge::FrameValidator validator(io_bridge::BusSchema::Builtin());
  io_bridge::CanFrame damaged = frame;
  damaged.data[30] ^= 0x01;
  EXPECT_FALSE(validator.Check(frame).rejected);
  EXPECT_EQ(validator.Check(damaged).rejected, io_bridge::RejectReason::kBadCrc);
}

TEST(ProtocolTest, WithValveElectronicsAVoltageCommandIsIgnoredAndTheWatchdogSeesNoCommand) {
  // A controller on the voltage contract against valves that take setpoints: the plant names the
  // mismatch once, applies nothing, and the watchdog de-energises the valves after 2.5 cycles.
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.002;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  config.valve_electronics = true;
  const SinusoidProfile profile(set.scenario);
  LinkPair links = LoopbackCanLinks(io_bridge::RunMode::kLockstep, 250e-6);
  std::unique_ptr<io_bridge::ControllerLink> controller_link = std::move(links.controller);
  std::thread controller([&] {
    ScriptedController(*controller_link, [](std::uint32_t) -> std::optional<ValveInputs> { return ValveInputs{1, 5}; });
  });
  PlantBusNodeOptions options = Lockstep();
  options.valve_electronics = true;
  PlantBusNode plant(*links.plant, options);
  Rows rows;
  const SessionResult result = RunSession(set, config, profile, plant, {&rows});
  controller.join();
  EXPECT_TRUE(HasEvent(result, "ValveCommand ignored: the plant's valves close their own spool loops"));
  EXPECT_EQ(plant.watchdog_trips(), 1u);
  EXPECT_EQ(rows.rows.back().valves.u_s, 0.0);
  EXPECT_EQ(rows.rows.back().valves.u_PC, 0.0);
}

}  // namespace
}  // namespace hehpa::testing
