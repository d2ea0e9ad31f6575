// SPDX-License-Identifier: Apache-2.0
#include "link_cases.h"

#include <map>

#include <chrono>
#include <cmath>
#include <thread>

#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/controller_node.h"
#include "hehpa/emulator/signals.h"
#include "test_support.h"

namespace hehpa::testing {
namespace {
using Clock = std::chrono::steady_clock;  // as the test files' own (a binary builds them as one unit)
}  // namespace
using std::chrono::microseconds;

PlantBusNodeOptions Lockstep() {
  PlantBusNodeOptions o;
  o.mode = io_bridge::RunMode::kLockstep;
  o.start_timeout_s = 10;
  o.lockstep_timeout_s = 10;
  return o;
}

bool HasEvent(const SessionResult& result, const std::string& fragment) {
  for (const auto& e : result.events) {
    if (e.what.find(fragment) != std::string::npos) return true;
  }
  return false;
}

void Connect(io_bridge::PlantLink& plant, io_bridge::ControllerLink& controller, io_bridge::RunMode mode) {
  io_bridge::PlantStatus waiting;
  waiting.mode = mode;
  waiting.state = io_bridge::PlantRunState::kWaiting;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  bool heard = false;
  while (Clock::now() < give_up) {
    plant.SendStatus(waiting);
    for (const auto& sample : controller.Poll(microseconds(20'000)))
      heard |= sample.status.state == io_bridge::PlantRunState::kWaiting;
    plant.Poll(microseconds(0));
    if (heard && plant.ReadyToStart()) return;
  }
  ADD_FAILURE() << "the two ends did not connect within 10 s";
}

void ScriptedController(io_bridge::ControllerLink& link,
                        const std::function<std::optional<ValveInputs>(std::uint32_t)>& command,
                        const std::function<std::optional<io_bridge::ControlCommand>(std::uint32_t)>& extra, bool tick,
                        const std::function<bool(std::uint32_t)>& until) {
  const auto give_up = Clock::now() + std::chrono::seconds(20);
  while (Clock::now() < give_up) {
    for (const auto& sample : link.Poll(microseconds(50'000))) {
      if (sample.status.state == io_bridge::PlantRunState::kWaiting) {
        link.SendControl(io_bridge::ControlCommand::kStart);
        continue;
      }
      if (sample.status.state == io_bridge::PlantRunState::kStopped) return;
      const std::uint32_t k = sample.status.step;
      if (until && until(k)) return;
      if (const auto u = command(k)) link.SendCommand(*u);
      if (extra) {
        if (const auto c = extra(k)) link.SendControl(*c);
      }
      if (tick) link.SendTick(k);
    }
  }
}

std::function<void(io_bridge::ControllerLink&)> ControllerFallingSilentAfter(std::uint32_t last) {
  return [last](io_bridge::ControllerLink& link) {
    ScriptedController(
        link,
        [last](std::uint32_t k) -> std::optional<ValveInputs> {
          if (k <= last) return ValveInputs{1.0, 5.0};
          return std::nullopt;
        },
        nullptr, /*tick=*/false);
  };
}

BusRun RunAgainst(LinkPair links, const std::function<void(io_bridge::ControllerLink&)>& controller_body,
                  double duration_s, PlantBusNodeOptions options, ScenarioBinding* faults) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = duration_s;
  SessionConfig config;
  config.duration_s = duration_s;
  config.realtime = options.mode == io_bridge::RunMode::kRealtime;
  config.on_overrun = OverrunPolicy::kWarn;
  config.faults = faults;
  const SinusoidProfile profile(set.scenario);
  std::unique_ptr<io_bridge::ControllerLink> controller_link = std::move(links.controller);
  std::thread controller([&] {
    controller_body(*controller_link);
    controller_link.reset();  // the controller is gone
  });
  BusRun run;
  run.links = std::move(links);
  run.node = std::make_unique<PlantBusNode>(*run.links.plant, options);
  run.result = RunSession(set, config, profile, *run.node, {&run.rows});
  controller.join();
  return run;
}

namespace {

PlantMeasurement SomeMeasurement() {
  PlantMeasurement y;
  y.a_P = 6.123456;
  y.v_P = 0.0512345;
  y.x_P = 0.001234567;
  y.p_B = 45.123456e5;
  y.p_S = 99.98765e5;
  y.x_SV = 1.23456789e-5;
  y.dx_SV = -0.0123456;
  y.x_PC = -1.80351e-4;
  y.dx_PC = 2.5e-5;
  return y;
}

TEST_P(LinkProtocolTest, SensorsArriveAsTheBusQuantizerPredicts) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  const PlantMeasurement y = SomeMeasurement();
  links.plant->SendMeasurement(42, y, 0);
  io_bridge::PlantStatus status;
  status.step = 42;
  status.mode = io_bridge::RunMode::kLockstep;
  status.state = io_bridge::PlantRunState::kRunning;
  links.plant->SendStatus(status);
  std::vector<io_bridge::ControllerSample> samples;
  for (int i = 0; i < 100 && samples.empty(); ++i) samples = links.controller->Poll(microseconds(50'000));
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_TRUE(samples[0].complete);
  EXPECT_EQ(samples[0].status.step, 42u);
  EXPECT_EQ(samples[0].status.mode, io_bridge::RunMode::kLockstep);
  const PlantMeasurement q = io_bridge::BusQuantizer().Measurement(y);
  const PlantMeasurement& r = samples[0].measurement;
  for (std::size_t i = 0; i < kSensorChannelCount; ++i) {
    const auto field = kSensorChannels[i].field;
    EXPECT_EQ(r.*field, q.*field) << kSensorChannels[i].name;                                      // bit for bit
    EXPECT_NEAR(r.*field, y.*field, 1e-4 * std::abs(y.*field) + 1e-9) << kSensorChannels[i].name;  // and close
  }
  EXPECT_NEAR(r.x_P, y.x_P, 5e-9);  // 10 nm resolution
  EXPECT_EQ(links.controller->rejections().total(), 0u);
}

TEST_P(LinkProtocolTest, StatusFlagsArriveWithTheirSample) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  io_bridge::PlantStatus status;
  status.mode = io_bridge::RunMode::kLockstep;
  status.state = io_bridge::PlantRunState::kRunning;
  for (std::uint32_t k : {3u, 4u}) {
    status.step = k;
    status.accuracy_warning = k == 3;
    status.corner_crossed = k == 4;
    status.fault_active = k == 4;
    links.plant->SendMeasurement(k, SomeMeasurement(), 0);
    links.plant->SendStatus(status);
  }
  std::vector<io_bridge::ControllerSample> samples;
  for (int i = 0; i < 100 && samples.size() < 2; ++i) {
    for (const auto& sample : links.controller->Poll(microseconds(50'000))) samples.push_back(sample);
  }
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_EQ(samples[0].status.step, 3u);
  EXPECT_TRUE(samples[0].status.accuracy_warning);
  EXPECT_FALSE(samples[0].status.corner_crossed);
  EXPECT_FALSE(samples[0].status.fault_active);
  EXPECT_FALSE(samples[1].status.accuracy_warning);
  EXPECT_TRUE(samples[1].status.corner_crossed);
  EXPECT_TRUE(samples[1].status.fault_active);
}

TEST_P(LinkProtocolTest, ReferenceArrivesWithItsSampleAsTheBusQuantizerPredicts) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  const emulator::ReferenceSample target{11.23456, 0.3456789, 0.0123456789};
  io_bridge::PlantStatus status;
  status.mode = io_bridge::RunMode::kLockstep;
  status.state = io_bridge::PlantRunState::kRunning;
  // Sample 7 with its reference, sample 8 whose target cannot be encoded (NaN: not sent, not announced).
  for (std::uint32_t k : {7u, 8u}) {
    emulator::ReferenceSample r = target;
    if (k == 8) r.v_T = std::nan("");
    status.step = k;
    status.reference_sent = links.plant->SendReference(k, r);
    EXPECT_EQ(status.reference_sent, k == 7);
    links.plant->SendMeasurement(k, SomeMeasurement(), 0);
    links.plant->SendStatus(status);
  }
  std::vector<io_bridge::ControllerSample> samples;
  for (int i = 0; i < 100 && samples.size() < 2; ++i) {
    for (const auto& sample : links.controller->Poll(microseconds(50'000))) samples.push_back(sample);
  }
  ASSERT_EQ(samples.size(), 2u);
  EXPECT_TRUE(samples[0].complete);
  EXPECT_TRUE(samples[0].status.reference_sent);
  ASSERT_TRUE(samples[0].reference);
  const emulator::ReferenceSample q = io_bridge::BusQuantizer().Reference(target);
  EXPECT_EQ(samples[0].reference->a_T, q.a_T);  // bit for bit
  EXPECT_EQ(samples[0].reference->v_T, q.v_T);
  EXPECT_EQ(samples[0].reference->x_T, q.x_T);
  EXPECT_NEAR(samples[0].reference->x_T, target.x_T, 5e-9);  // the position sensor's 10 nm
  EXPECT_NEAR(samples[0].reference->v_T, target.v_T, 5e-6);
  EXPECT_NEAR(samples[0].reference->a_T, target.a_T, 5e-5);
  EXPECT_TRUE(samples[1].complete);  // nothing announced is missing
  EXPECT_FALSE(samples[1].status.reference_sent);
  EXPECT_FALSE(samples[1].reference);
  EXPECT_EQ(links.controller->rejections().total(), 0u);
}

TEST_P(LinkProtocolTest, CommandsTicksAndControlReachThePlant) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  links.controller->SendControl(io_bridge::ControlCommand::kStart);
  links.controller->SendCommand({1.234567, 5.0});
  links.controller->SendCommand({-2.5, 4.0});
  links.controller->SendTick(7);
  io_bridge::PlantInbox received;
  for (int i = 0; i < 100 && received.ticks.empty(); ++i) {
    io_bridge::PlantInbox more = links.plant->Poll(microseconds(50'000));
    if (more.command) received.command = more.command;
    received.ticks.insert(received.ticks.end(), more.ticks.begin(), more.ticks.end());
    received.controls.insert(received.controls.end(), more.controls.begin(), more.controls.end());
  }
  ASSERT_TRUE(received.command);
  EXPECT_EQ(received.command->u_s, io_bridge::BusQuantizer().Command({-2.5, 4.0}).u_s);  // the latest one
  EXPECT_NEAR(received.command->u_PC, 4.0, 1e-6);
  ASSERT_EQ(received.ticks.size(), 1u);
  EXPECT_EQ(received.ticks[0], 7u);
  ASSERT_EQ(received.controls.size(), 1u);
  EXPECT_EQ(received.controls[0], io_bridge::ControlCommand::kStart);
  EXPECT_EQ(links.plant->rejections().total(), 0u);
}

TEST_P(LinkProtocolTest, LockstepIsIdenticalToSimWithBusQuantization) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.03;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);

  // In-process, with the codec's scaling applied to sensors, reference and commands.
  ControllerSource in_process(ControllerKind::kFtsmc, set, config.step_ns);
  QuantizingSource quantized(in_process);
  Rows expected;
  RunSession(set, config, profile, quantized, {&expected});

  // Over the transport: the plant here, the controller node on another thread tracking the plant's
  // Reference messages (it is given no profile).
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);
  ControllerNodeResult node;
  std::thread controller([&] {
    ControllerNodeOptions options{ControllerKind::kFtsmc, config.step_ns, 10};
    options.reference = ReferenceSource::kBus;
    node = RunControllerNode(*links.controller, set, nullptr, options);
  });
  PlantBusNode plant(*links.plant, Lockstep());
  Rows actual;
  const SessionResult result = RunSession(set, config, profile, plant, {&actual});
  controller.join();

  EXPECT_TRUE(result.stop_reason.empty()) << result.stop_reason;
  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(node.incomplete_samples, 0u);
  EXPECT_EQ(plant.rejections().total(), 0u);
  EXPECT_EQ(plant.watchdog_trips(), 0u);
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << "state differs at row " << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
    ASSERT_EQ(actual.rows[k].valves.u_PC, expected.rows[k].valves.u_PC) << k;
  }
}

TEST_P(LinkProtocolTest, LockstepAtAnIoCycleOfFiveStepsIsIdenticalToSimWithBusQuantization) {
  // The plant integrates at 100 us, the bus (and the controller, T_s = 500 us) runs at 500 us: the
  // bus's step counter counts I/O cycles, the controller node is told the cycle as its step.
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.03;
  set.controller.T_s = 5e-4;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  config.io_steps = 5;
  const SinusoidProfile profile(set.scenario);
  ControllerSource in_process(ControllerKind::kFtsmc, set, config.io_ns());
  QuantizingSource quantized(in_process);
  Rows expected;
  RunSession(set, config, profile, quantized, {&expected});

  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 1.25e-3);
  ControllerNodeResult node;
  std::thread controller([&] {
    ControllerNodeOptions options{ControllerKind::kFtsmc, config.io_ns(), 10};
    options.reference = ReferenceSource::kBus;
    node = RunControllerNode(*links.controller, set, nullptr, options);
  });
  PlantBusNode plant(*links.plant, PlantBusNodeOptionsFor(set, io_bridge::RunMode::kLockstep, config.io_ns()));
  Rows actual;
  const SessionResult result = RunSession(set, config, profile, plant, {&actual});
  controller.join();

  EXPECT_TRUE(result.stop_reason.empty()) << result.stop_reason;
  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(node.samples, 61u);  // I/O cycles 0 .. 60, not the 301 plant steps
  EXPECT_EQ(node.incomplete_samples, 0u);
  EXPECT_EQ(node.samples_without_reference, 0u);
  EXPECT_EQ(plant.watchdog_trips(), 0u);
  ASSERT_EQ(actual.rows.size(), 301u);
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << "state differs at row " << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
  }
}

TEST_P(LinkProtocolTest, WatchdogTripsAfterTwoAndAHalfPeriodsWithoutCommandAndOnlyResetClearsIt) {
  // Commands at every step except 10..14; a reset at step 20. Lockstep counts virtual time: the last
  // command came with step 9, so at step 12 it is 300 us old (> 250 us): safe state from step 12.
  const BusRun run = RunAgainst(
      GetParam().make(io_bridge::RunMode::kLockstep, 250e-6),
      [](io_bridge::ControllerLink& link) {
        ScriptedController(
            link,
            [](std::uint32_t k) -> std::optional<ValveInputs> {
              if (k >= 10 && k < 15) return std::nullopt;
              return ValveInputs{1.0, 5.0};
            },
            [](std::uint32_t k) -> std::optional<io_bridge::ControlCommand> {
              if (k == 20) return io_bridge::ControlCommand::kReset;
              return std::nullopt;
            });
      },
      0.004);
  const auto u_s = [&](std::size_t k) { return run.rows.rows.at(k).valves.u_s; };
  EXPECT_NEAR(u_s(11), 1.0, 1e-5);  // 200 us without a command: still held
  EXPECT_EQ(u_s(12), 0.0);          // tripped: de-energised
  EXPECT_EQ(run.rows.rows[12].valves.u_PC, 0.0);
  EXPECT_EQ(u_s(16), 0.0);  // commands are back, but the plant stays safe...
  EXPECT_EQ(u_s(19), 0.0);
  EXPECT_NEAR(u_s(20), 1.0, 1e-5);  // ...until the reset
  EXPECT_EQ(run.node->watchdog_trips(), 1u);
  EXPECT_TRUE(HasEvent(run.result, "watchdog"));
  EXPECT_TRUE(HasEvent(run.result, "reset"));
}

TEST_P(LinkProtocolTest, StopMessageEndsTheRun) {
  const BusRun run = RunAgainst(
      GetParam().make(io_bridge::RunMode::kLockstep, 250e-6),
      [](io_bridge::ControllerLink& link) {
        ScriptedController(
            link,
            [](std::uint32_t) {
              return std::optional<ValveInputs>(ValveInputs{0, 5});
            },
            [](std::uint32_t k) -> std::optional<io_bridge::ControlCommand> {
              if (k == 30) return io_bridge::ControlCommand::kStop;
              return std::nullopt;
            });
      },
      0.1);
  EXPECT_EQ(run.rows.rows.size(), 31u);  // rows 0..30: the stop came with sample 30
  EXPECT_FALSE(run.result.stop_reason.empty());
}

TEST_P(LinkProtocolTest, NoStartWithinTheTimeoutIsABusPeerError) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 250e-6);  // a controller that never answers
  PlantBusNodeOptions options = Lockstep();
  options.start_timeout_s = 0.3;
  PlantBusNode node(*links.plant, options);
  RunContext context;
  EXPECT_THROW(node.BeforeRun(context), BusPeerError);
}

TEST_P(LinkProtocolTest, RealtimeWatchdogTripsWhenTheControllerFallsSilent) {
  // Realtime: the controller answers the first 100 samples, then nothing. The plant must de-energise
  // within a few steps of the watchdog period (wall clock; generous bound).
  PlantBusNodeOptions options;
  options.mode = io_bridge::RunMode::kRealtime;
  options.watchdog_s = GetParam().realtime_watchdog_s;
  const BusRun run = RunAgainst(GetParam().make(io_bridge::RunMode::kRealtime, options.watchdog_s),
                                ControllerFallingSilentAfter(99), 0.05, options);
  ASSERT_EQ(run.rows.rows.size(), 501u);
  EXPECT_EQ(run.node->watchdog_trips(), 1u);
  std::size_t tripped_at = 0;
  for (const TraceRow& row : run.rows.rows) {
    if (row.k > 100 && row.valves.u_s == 0.0) {
      tripped_at = static_cast<std::size_t>(row.k);
      break;
    }
  }
  EXPECT_GE(tripped_at, 100u);  // never while commands still flow (the last answers sample 99)
  EXPECT_LE(tripped_at, 200u);  // and within 10 ms once they stop
  EXPECT_TRUE(HasEvent(run.result, "watchdog"));
}

TEST_P(LinkProtocolTest, BusFaultsHitTheirMessagesOnlyInTheirWindow) {
  // Lockstep, 40 steps. Sensors corrupted at steps 5-9, Status sent twice at 12-14, commands lost on
  // their way in at 20-29 (with a watchdog long enough not to trip: the plant holds the last command).
  const FaultScenario scenario = ParseFaultScenario(R"(
seed: 1
faults:
  - {kind: bus, message: sensors, mode: corrupt, start: 0.5 ms, end: 1.0 ms}
  - {kind: bus, message: status, mode: duplicate, start: 1.2 ms, end: 1.5 ms}
  - {kind: bus, message: command, mode: drop, start: 2 ms, end: 3 ms}
)",
                                                    "bus-faults");
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.004;
  ScenarioBinding faults(scenario, set, 100'000);
  BusFaultGate& gate = *faults.EnableBusFaults(/*controller_on_can=*/true);
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 1.0);
  GetParam().add_faults(links, gate);
  PlantBusNodeOptions options = Lockstep();
  options.watchdog_s = 1.0;
  io_bridge::RejectionCounts seen_by_controller;
  const BusRun run = RunAgainst(
      std::move(links),
      [&](io_bridge::ControllerLink& link) {
        ScriptedController(link, [](std::uint32_t k) { return std::optional<ValveInputs>({0.01 * k, 5.0}); });
        seen_by_controller = link.rejections();
      },
      0.004, options, &faults);
  ASSERT_FALSE(run.result.solver_failed);
  ASSERT_EQ(run.rows.rows.size(), 41u);
  for (const TraceRow& row : run.rows.rows) {
    const double expected = row.k >= 20 && row.k < 30 ? 0.19 : 0.01 * static_cast<double>(row.k);
    // The first command after the gap skips alive counters: CAN's E2E check rejects it and follows
    // the new sequence from the next one; DDS counts the skip and takes it.
    if (row.k == 30 && std::abs(row.valves.u_s - 0.19) < 1e-4) continue;
    EXPECT_NEAR(row.valves.u_s, expected, 1e-4) << "step " << row.k;
  }
  // Corrupted samples fail the receiver's check (CAN: the CRC; DDS: the value check), repeated
  // Status its counter check.
  EXPECT_GE(
      seen_by_controller[io_bridge::RejectReason::kBadCrc] + seen_by_controller[io_bridge::RejectReason::kOutOfRange],
      5u);
  EXPECT_GE(seen_by_controller[io_bridge::RejectReason::kBadCounter], 3u);
  std::map<std::string, std::uint64_t> counters;
  for (const auto& [key, value] : gate.counters()) counters[key] = value;
  EXPECT_EQ(counters["fault_dropped"], 10u);
  EXPECT_EQ(counters["fault_duplicated"], 3u);
  EXPECT_GE(counters["fault_corrupted"], 5u);
  EXPECT_EQ(run.node->watchdog_trips(), 0u);
}

TEST_P(LinkProtocolTest, FaultCommandsReachThePlant) {
  LinkPair links = GetParam().make(io_bridge::RunMode::kLockstep, 1.0);
  Connect(*links.plant, *links.controller, io_bridge::RunMode::kLockstep);
  links.controller->SendFaultCommand({3, true});
  links.controller->SendFaultCommand({3, false});
  std::vector<io_bridge::FaultCommand> received;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (received.size() < 2 && std::chrono::steady_clock::now() < give_up) {
    for (const auto& f : links.plant->Poll(std::chrono::microseconds(10'000)).faults) received.push_back(f);
  }
  EXPECT_EQ(received, (std::vector<io_bridge::FaultCommand>{{3, true}, {3, false}}));
}

}  // namespace
}  // namespace hehpa::testing
