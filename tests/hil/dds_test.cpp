// SPDX-License-Identifier: Apache-2.0
// The HEHPA protocol on DDS (Cyclone, loopback-only configuration; scripts/dds-tests.sh runs this in
// a private network namespace): the transport-independent cases of link_cases.cpp, then what is
// DDS's own: discovery and names as other DDS and ROS 2 tools see them, each QoS behaviour (a missed
// deadline trips the watchdog, lapsed liveliness is a lost controller), samples with bad values
// rejected and counted, and CAN + DDS at once.
#include <gtest/gtest.h>

#include <dds/dds.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <set>
#include <thread>

#include "hehpa/hil/controller_node.h"
#include "hehpa/io_bridge/dds_links.h"
#include "link_cases.h"
#include "test_support.h"

namespace hehpa::testing {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::microseconds;

// A domain of its own for every test, so that nothing one test leaves behind reaches another.
std::uint32_t TestDomain() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = std::string(info->test_suite_name()) + "." + info->name();
  return 1 + static_cast<std::uint32_t>(std::hash<std::string>{}(name) % 200);
}

io_bridge::DdsOptions Options(double lease_s = 1.0, bool ros2_names = false) {
  io_bridge::DdsOptions options;
  options.domain_id = TestDomain();
  options.lease_s = lease_s;
  options.ros2_names = ros2_names;
  return options;
}

LinkPair DdsLinks(io_bridge::RunMode mode, double watchdog_s) {
  LinkPair links;
  links.plant = std::make_unique<io_bridge::DdsPlantLink>(Options(), mode, watchdog_s);
  links.controller = std::make_unique<io_bridge::DdsControllerLink>(Options(), 100'000);
  return links;
}

// A DDS round trip is ~0.1 ms at the median and ~1 ms at worst on a loaded 2-CPU machine.
INSTANTIATE_TEST_SUITE_P(Dds, LinkProtocolTest,
                         ::testing::Values(Transport{
                             "dds", DdsLinks, 3e-3,
                             [](LinkPair& links, io_bridge::MessageGate& gate) { links.plant->SetFaultGate(&gate); }}),
                         TransportName);

std::uint64_t Counter(const io_bridge::LinkCounters& counters, const std::string& key) {
  for (const auto& [k, v] : counters) {
    if (k == key) return v;
  }
  ADD_FAILURE() << "no counter " << key;
  return 0;
}

// The writers other participants of the domain have discovered: (topic name, type name), once
// `expected` of them are known (or after 5 s).
std::set<std::pair<std::string, std::string>> DiscoveredWriters(std::uint32_t domain, std::size_t expected) {
  std::set<std::pair<std::string, std::string>> found;
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  EXPECT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t reader = dds_create_reader(participant, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  EXPECT_GT(reader, 0) << dds_strretcode(reader);
  const auto give_up = Clock::now() + std::chrono::seconds(5);
  while (found.size() < expected && Clock::now() < give_up) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_take(reader, samples, infos, 16, 16);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* endpoint = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (std::string(endpoint->topic_name).find("hehpa/") != std::string::npos) {
        found.emplace(endpoint->topic_name, endpoint->type_name);
      }
    }
    if (n > 0) dds_return_loan(reader, samples, n);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  dds_delete(participant);
  return found;
}

TEST(DdsTest, Ros2NamesAreWhatOtherDdsParticipantsDiscover) {
  io_bridge::DdsPlantLink plant(Options(1.0, /*ros2_names=*/true), io_bridge::RunMode::kRealtime, 250e-6);
  io_bridge::DdsControllerLink controller(Options(1.0, true), 100'000);
  Connect(plant, controller, io_bridge::RunMode::kRealtime);
  const auto writers = DiscoveredWriters(TestDomain(), 6);
  EXPECT_TRUE(writers.count({"rt/hehpa/sensors", "hehpa::msg::dds_::Sensors_"}));
  EXPECT_TRUE(writers.count({"rt/hehpa/status", "hehpa::msg::dds_::Status_"}));
  EXPECT_TRUE(writers.count({"rt/hehpa/diagnostics", "hehpa::msg::dds_::Diagnostics_"}));
  EXPECT_TRUE(writers.count({"rt/hehpa/valve_command", "hehpa::msg::dds_::ValveCommand_"}));
  EXPECT_TRUE(writers.count({"rt/hehpa/tick", "hehpa::msg::dds_::Tick_"}));
  EXPECT_TRUE(writers.count({"rt/hehpa/control", "hehpa::msg::dds_::Control_"}));
}

TEST(DdsTest, PlainNamesByDefaultAndTheTwoNamingsDoNotMatch) {
  io_bridge::DdsPlantLink plant(Options(), io_bridge::RunMode::kLockstep, 250e-6);
  {
    const auto writers = DiscoveredWriters(TestDomain(), 3);  // the plant's: sensors, status, diagnostics
    EXPECT_TRUE(writers.count({"hehpa/sensors", "hehpa::Sensors"}));
    EXPECT_TRUE(writers.count({"hehpa/status", "hehpa::Status"}));
  }
  io_bridge::DdsControllerLink ros2_controller(Options(1.0, /*ros2_names=*/true), 100'000);
  io_bridge::PlantStatus waiting;
  waiting.mode = io_bridge::RunMode::kLockstep;
  const auto until = Clock::now() + std::chrono::milliseconds(800);
  bool heard = false;
  while (Clock::now() < until) {
    plant.SendStatus(waiting);
    heard |= !ros2_controller.Poll(microseconds(20'000)).empty();
  }
  EXPECT_FALSE(heard);
  EXPECT_FALSE(plant.ReadyToStart());
}

TEST(DdsTest, SamplesWithBadValuesAreRejectedCountedAndNeverApplied) {
  io_bridge::DdsPlantLink plant(Options(), io_bridge::RunMode::kLockstep, 250e-6);
  io_bridge::DdsRawControllerWriter raw(Options());
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (!raw.Matched() && Clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(raw.Matched());

  // One sample at a time (the command reader keeps only the newest): write, then take it.
  io_bridge::PlantInbox all;
  const auto deliver = [&](const std::function<void()>& write) {
    const std::uint64_t before = Counter(plant.counters(), "received");
    write();
    const auto until = Clock::now() + std::chrono::seconds(5);
    while (Counter(plant.counters(), "received") == before && Clock::now() < until) {
      const io_bridge::PlantInbox inbox = plant.Poll(microseconds(10'000));
      if (inbox.command) all.command = inbox.command;
      all.controls.insert(all.controls.end(), inbox.controls.begin(), inbox.controls.end());
      all.ticks.insert(all.ticks.end(), inbox.ticks.begin(), inbox.ticks.end());
    }
    ASSERT_GT(Counter(plant.counters(), "received"), before) << "a sample did not arrive";
  };
  deliver([&] { raw.WriteCommand(0, 1.0, 5.0); });           // valid
  deliver([&] { raw.WriteCommand(1, std::nan(""), 5.0); });  // not a number
  deliver([&] { raw.WriteCommand(2, 50.0, 5.0); });          // u_s outside -10..10 V
  deliver([&] { raw.WriteCommand(3, 1.0, -1.0); });          // u_PC outside 0..10 V
  deliver([&] { raw.WriteCommand(3, 2.0, 5.0); });           // the counter repeated
  deliver([&] { raw.WriteControl(0, 9); });                  // no such command
  deliver([&] { raw.WriteControl(1, 1); });                  // start: valid
  deliver([&] { raw.WriteTick(0, 3); });                     // valid

  ASSERT_TRUE(all.command);
  EXPECT_EQ(all.command->u_s, 1.0);  // the one valid command, never a rejected one
  EXPECT_EQ(all.command->u_PC, 5.0);
  ASSERT_EQ(all.controls.size(), 1u);
  EXPECT_EQ(all.controls[0], io_bridge::ControlCommand::kStart);
  ASSERT_EQ(all.ticks.size(), 1u);
  EXPECT_EQ(all.ticks[0], 3u);
  EXPECT_EQ(plant.rejections()[io_bridge::RejectReason::kOutOfRange], 4u);
  EXPECT_EQ(plant.rejections()[io_bridge::RejectReason::kBadCounter], 1u);
  EXPECT_EQ(plant.rejections().total(), 5u);
}

TEST(DdsTest, AMissedCommandDeadlineTripsTheWatchdog) {
  // The plant's own watchdog is set out of reach (10 s): only the DDS deadline (1 ms) can trip it.
  PlantBusNodeOptions options;
  options.mode = io_bridge::RunMode::kRealtime;
  options.watchdog_s = 10;
  LinkPair links;
  links.plant = std::make_unique<io_bridge::DdsPlantLink>(Options(), io_bridge::RunMode::kRealtime, 1e-3);
  links.controller = std::make_unique<io_bridge::DdsControllerLink>(Options(), 100'000);
  io_bridge::PlantLink& plant = *links.plant;
  // 0.2 s: Cyclone reports the missed deadline on its own listener thread, which a loaded machine
  // (the TSan build beside other jobs) can delay past a shorter run's end.
  const BusRun run = RunAgainst(std::move(links), ControllerFallingSilentAfter(99), 0.2, options);
  EXPECT_EQ(run.node->watchdog_trips(), 1u);
  EXPECT_TRUE(HasEvent(run.result, "deadline")) << "the watchdog tripped, but not on the DDS deadline";
  EXPECT_GE(Counter(plant.counters(), "deadline_missed"), 1u);
  EXPECT_EQ(run.rows.rows.back().valves.u_s, 0.0);
  EXPECT_EQ(run.rows.rows.back().valves.u_PC, 0.0);
}

TEST(DdsTest, LapsedLivelinessPutsARealtimePlantInItsSafeState) {
  // Deadline and watchdog out of reach: the controller's going away is seen through liveliness.
  PlantBusNodeOptions options;
  options.mode = io_bridge::RunMode::kRealtime;
  options.watchdog_s = 10;
  LinkPair links;
  links.plant = std::make_unique<io_bridge::DdsPlantLink>(Options(0.2), io_bridge::RunMode::kRealtime, 10.0);
  links.controller = std::make_unique<io_bridge::DdsControllerLink>(Options(0.2), 100'000);
  io_bridge::PlantLink& plant = *links.plant;
  const BusRun run = RunAgainst(
      std::move(links),
      [](io_bridge::ControllerLink& link) {
        ScriptedController(
            link,
            [](std::uint32_t) {
              return std::optional<ValveInputs>(ValveInputs{1.0, 5.0});
            },
            nullptr,
            /*tick=*/false, [](std::uint32_t k) { return k >= 100; });
      },
      0.5, options);
  EXPECT_TRUE(HasEvent(run.result, "liveliness")) << "the plant did not see the controller go";
  EXPECT_EQ(Counter(plant.counters(), "liveliness_lost"), 1u);
  EXPECT_EQ(run.node->watchdog_trips(), 1u);
  EXPECT_EQ(run.rows.rows.back().valves.u_s, 0.0);
  EXPECT_EQ(run.rows.rows.back().valves.u_PC, 0.0);
  EXPECT_FALSE(run.node->lost_controller());  // realtime goes on, safe, until stopped or reset
}

TEST(DdsTest, LapsedLivelinessEndsALockstepRunAsALostController) {
  PlantBusNodeOptions options = Lockstep();
  options.lockstep_timeout_s = 30;  // far beyond the test's bound: liveliness must end it
  LinkPair links;
  links.plant = std::make_unique<io_bridge::DdsPlantLink>(Options(0.2), io_bridge::RunMode::kLockstep, 250e-6);
  links.controller = std::make_unique<io_bridge::DdsControllerLink>(Options(0.2), 100'000);
  const auto started = Clock::now();
  const BusRun run = RunAgainst(
      std::move(links),
      [](io_bridge::ControllerLink& link) {
        ScriptedController(
            link,
            [](std::uint32_t) {
              return std::optional<ValveInputs>(ValveInputs{1.0, 5.0});
            },
            nullptr,
            /*tick=*/true, [](std::uint32_t k) { return k >= 50; });
      },
      0.1, options);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - started).count(), 10.0);
  EXPECT_TRUE(run.node->lost_controller());
  EXPECT_TRUE(HasEvent(run.result, "liveliness"));
  EXPECT_EQ(run.rows.rows.size(), 51u);  // samples 0..50: the controller left without answering 50
}

TEST(DdsTest, AnIncompatibleDeadlineIsNamedWhenNoControllerCanStart) {
  // The plant asks for a command every 50 us; the controller offers one per 100 us step: no match.
  io_bridge::DdsPlantLink plant(Options(), io_bridge::RunMode::kRealtime, 50e-6);
  std::atomic<bool> done{false};
  std::thread controller([&] {
    io_bridge::DdsControllerLink link(Options(), 100'000);
    while (!done) {
      for (const auto& sample : link.Poll(microseconds(20'000))) {
        if (sample.status.state == io_bridge::PlantRunState::kWaiting)
          link.SendControl(io_bridge::ControlCommand::kStart);
      }
    }
  });
  PlantBusNodeOptions options;
  options.mode = io_bridge::RunMode::kRealtime;
  options.start_timeout_s = 1.5;
  PlantBusNode node(plant, options);
  std::string message;
  RunContext context;
  try {
    node.BeforeRun(context);
  } catch (const BusPeerError& e) {
    message = e.what();
  }
  done = true;
  controller.join();
  EXPECT_NE(message.find("deadline"), std::string::npos) << message;
}

TEST(DdsTest, NotFiniteValuesAreNeverWritten) {
  LinkPair links = DdsLinks(io_bridge::RunMode::kLockstep, 250e-6);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  PlantMeasurement y;
  y.p_B = std::nan("");
  links.plant->SendMeasurement(1, y, 0);
  links.controller->SendCommand({std::nan(""), 1.0});
  EXPECT_EQ(Counter(links.plant->counters(), "unsent_not_finite"), 1u);
  EXPECT_EQ(Counter(links.controller->counters(), "unsent_not_finite"), 1u);
}

TEST(DdsTest, ControllerOnCanWhileDdsMonitorsEverySample) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.02;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);

  io_bridge::LoopbackCanBus can_bus;
  auto plant_can = can_bus.Attach("plant"), controller_can = can_bus.Attach("controller");
  plant_can->Start();
  controller_can->Start();
  io_bridge::CanPlantLink can_link(*plant_can);
  io_bridge::CanControllerLink controller_link(*controller_can);
  io_bridge::DdsPlantLink dds_link(Options(), io_bridge::RunMode::kLockstep, 250e-6);
  io_bridge::DdsControllerLink monitor(Options(), 100'000);  // listens only
  io_bridge::PlantLinkGroup links({&can_link, &dds_link});

  std::vector<io_bridge::ControllerSample> seen;
  std::thread monitoring([&] {
    const auto give_up = Clock::now() + std::chrono::seconds(20);
    while (Clock::now() < give_up) {
      for (const auto& sample : monitor.Poll(microseconds(50'000))) {
        if (sample.status.state == io_bridge::PlantRunState::kStopped) return;
        if (sample.status.state != io_bridge::PlantRunState::kWaiting) seen.push_back(sample);
      }
    }
  });
  // The monitor must be listening before the run begins (volatile durability: no history); it
  // learns the run's mode from Status(waiting).
  io_bridge::PlantStatus waiting;
  waiting.mode = io_bridge::RunMode::kLockstep;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (!dds_link.ReadyToStart() && Clock::now() < give_up) {
    dds_link.SendStatus(waiting);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_TRUE(dds_link.ReadyToStart());
  ControllerNodeResult node;
  std::thread controller([&] {
    node = RunControllerNode(controller_link, set, &profile, {ControllerKind::kFtsmc, config.step_ns, 10});
  });
  PlantBusNode plant(links, Lockstep());
  Rows rows;
  RunSession(set, config, profile, plant, {&rows});
  controller.join();
  monitoring.join();

  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(links.name(), can_link.name() + "+dds:" + std::to_string(TestDomain()));
  ASSERT_EQ(seen.size(), rows.rows.size());
  const io_bridge::BusQuantizer quantizer;
  for (std::size_t k = 0; k < seen.size(); ++k) {
    ASSERT_TRUE(seen[k].complete) << k;
    ASSERT_EQ(seen[k].status.step, k);
    ASSERT_EQ(seen[k].measurement.a_P, quantizer.Measurement(rows.rows[k].measurement).a_P) << k;
    ASSERT_EQ(seen[k].measurement.p_B, quantizer.Measurement(rows.rows[k].measurement).p_B) << k;
    ASSERT_TRUE(seen[k].reference) << k;  // the Reference_ of every sample, paired by its step
    ASSERT_EQ(seen[k].reference->a_T, quantizer.Reference(rows.rows[k].reference).a_T) << k;
    ASSERT_EQ(seen[k].reference->x_T, quantizer.Reference(rows.rows[k].reference).x_T) << k;
  }
  EXPECT_EQ(monitor.rejections().total(), 0u);
}

}  // namespace
}  // namespace hehpa::testing
