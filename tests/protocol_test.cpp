// The HEHPA protocol end to end over an in-memory bus: sensors and commands as the codec predicts,
// lockstep identical to sim --bus-quantization, the watchdog, resets, rejected frames, stop.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "hehpa/apps/bus_driver.h"
#include "hehpa/apps/controller_node.h"
#include "hehpa/apps/session.h"

namespace hehpa {
namespace {

using bus::ControllerBusEndpoint;
using bus::LoopbackCanBus;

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

TEST(ProtocolTest, SensorsArriveAsTheBusQuantizerPredicts) {
  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant"), controller_can = bus.Attach("controller");
  plant_can->Start();
  controller_can->Start();
  bus::PlantBusEndpoint plant(*plant_can);
  ControllerBusEndpoint controller(*controller_can);
  const PlantMeasurement y = SomeMeasurement();
  plant.SendMeasurement(y);
  bus::PlantStatus status;
  status.step = 42;
  status.mode = bus::RunMode::kLockstep;
  status.state = bus::PlantRunState::kRunning;
  plant.SendStatus(status);
  controller_can->Poll(std::chrono::microseconds(0));
  const auto samples = controller.TakeSamples();
  ASSERT_EQ(samples.size(), 1u);
  EXPECT_TRUE(samples[0].complete);
  EXPECT_EQ(samples[0].status.step, 42u);
  EXPECT_EQ(samples[0].status.mode, bus::RunMode::kLockstep);
  const PlantMeasurement q = bus::BusQuantizer().Measurement(y);
  const PlantMeasurement& r = samples[0].measurement;
  for (std::size_t i = 0; i < kSensorChannelNames.size(); ++i) {
    const auto field = SensorChannelField(i);
    EXPECT_EQ(r.*field, q.*field) << kSensorChannelNames[i];                                   // bit for bit
    EXPECT_NEAR(r.*field, y.*field, 1e-4 * std::abs(y.*field) + 1e-9) << kSensorChannelNames[i];  // and close
  }
  EXPECT_NEAR(r.x_P, y.x_P, 5e-9);  // 10 nm resolution
}

TEST(ProtocolTest, CommandsTicksAndControlReachThePlant) {
  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant"), controller_can = bus.Attach("controller");
  plant_can->Start();
  controller_can->Start();
  bus::PlantBusEndpoint plant(*plant_can);
  ControllerBusEndpoint controller(*controller_can);
  controller.SendControl(bus::ControlCommand::kStart);
  controller.SendCommand({1.234567, 5.0});
  controller.SendCommand({-2.5, 4.0});
  controller.SendTick(7);
  plant_can->Poll(std::chrono::microseconds(0));
  const auto received = plant.Take();
  ASSERT_TRUE(received.command);
  EXPECT_EQ(received.command->u_s, bus::BusQuantizer().Command({-2.5, 4.0}).u_s);  // the latest one
  EXPECT_NEAR(received.command->u_PC, 4.0, 1e-6);
  ASSERT_EQ(received.ticks.size(), 1u);
  EXPECT_EQ(received.ticks[0], 7u);
  ASSERT_EQ(received.controls.size(), 1u);
  EXPECT_EQ(received.controls[0], bus::ControlCommand::kStart);
  EXPECT_EQ(plant.rejections().total(), 0u);
}

struct Rows final : TraceSink {
  std::vector<TraceRow> rows;
  void Append(const TraceRow& row) override { rows.push_back(row); }
};

BusDriverOptions Lockstep() {
  BusDriverOptions o;
  o.mode = bus::RunMode::kLockstep;
  o.start_timeout_s = 10;
  o.lockstep_timeout_s = 10;
  return o;
}

TEST(ProtocolTest, LockstepOverTheBusIsIdenticalToSimWithBusQuantization) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = 0.03;
  SessionConfig config;
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);

  // In-process, with the codec's scaling applied to sensors and commands.
  InProcessControllerDriver in_process(ControllerKind::kFtsmc, set, config.step_ns);
  BusQuantizingDriver quantized(in_process);
  Rows expected;
  RunSession(set, config, profile, quantized, {&expected});

  // Over the bus: the plant here, the controller node on another thread.
  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant"), controller_can = bus.Attach("controller");
  plant_can->Start();
  controller_can->Start();
  ControllerNodeResult node;
  std::thread controller([&] { node = RunControllerNode(*controller_can, set, profile, {ControllerKind::kFtsmc, config.step_ns, 10}); });
  BusValveDriver driver(*plant_can, Lockstep());
  Rows actual;
  const SessionResult result = RunSession(set, config, profile, driver, {&actual});
  controller.join();

  EXPECT_TRUE(result.stop_reason.empty()) << result.stop_reason;
  EXPECT_TRUE(node.plant_stopped) << node.error;
  EXPECT_EQ(node.incomplete_samples, 0u);
  EXPECT_EQ(driver.rejections().total(), 0u);
  EXPECT_EQ(driver.watchdog_trips(), 0u);
  ASSERT_EQ(actual.rows.size(), expected.rows.size());
  for (std::size_t k = 0; k < actual.rows.size(); ++k) {
    ASSERT_EQ(actual.rows[k].x, expected.rows[k].x) << "state differs at row " << k;
    ASSERT_EQ(actual.rows[k].valves.u_s, expected.rows[k].valves.u_s) << k;
    ASSERT_EQ(actual.rows[k].valves.u_PC, expected.rows[k].valves.u_PC) << k;
  }
}

// A controller on the bus that answers every sample with `command(k)` (nullopt: no command) and a
// tick, sends `extra(k)` control messages, and stops when the plant does.
void ScriptedController(bus::CanController& can, std::function<std::optional<ValveInputs>(std::uint32_t)> command,
                        std::function<std::optional<bus::ControlCommand>(std::uint32_t)> extra = nullptr,
                        bool tick = true) {
  ControllerBusEndpoint endpoint(can);
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < give_up) {
    can.Poll(std::chrono::microseconds(50'000));
    for (const auto& sample : endpoint.TakeSamples()) {
      if (sample.status.state == bus::PlantRunState::kWaiting) {
        endpoint.SendControl(bus::ControlCommand::kStart);
        continue;
      }
      if (sample.status.state == bus::PlantRunState::kStopped) return;
      const std::uint32_t k = sample.status.step;
      if (const auto u = command(k)) endpoint.SendCommand(*u);
      if (extra) {
        if (const auto c = extra(k)) endpoint.SendControl(*c);
      }
      if (tick) endpoint.SendTick(k);
    }
  }
}

struct BusRun {
  Rows rows;
  SessionResult result;
  std::unique_ptr<BusValveDriver> driver;
};

BusRun RunAgainst(const std::function<void(bus::CanController&)>& controller_body, double duration_s,
                  BusDriverOptions options = Lockstep()) {
  ParameterSet set = ReferenceParameters();
  set.scenario.t_end = duration_s;
  SessionConfig config;
  config.duration_s = duration_s;
  config.realtime = options.mode == bus::RunMode::kRealtime;
  config.on_overrun = OverrunPolicy::kWarn;
  const SinusoidProfile profile(set.scenario);
  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant"), controller_can = bus.Attach("controller");
  plant_can->Start();
  controller_can->Start();
  std::thread controller([&] { controller_body(*controller_can); });
  BusRun run;
  run.driver = std::make_unique<BusValveDriver>(*plant_can, options);
  run.result = RunSession(set, config, profile, *run.driver, {&run.rows});
  controller.join();
  return run;
}

bool HasEvent(const SessionResult& r, const std::string& fragment) {
  for (const auto& e : r.events) {
    if (e.what.find(fragment) != std::string::npos) return true;
  }
  return false;
}

TEST(ProtocolTest, WatchdogTripsAfterTwoAndAHalfPeriodsWithoutCommandAndOnlyResetClearsIt) {
  // Commands at every step except 10..14; a reset at step 20. Lockstep counts virtual time: the last
  // command came with step 9, so at step 12 it is 300 us old (> 250 us): safe state from step 12.
  const BusRun run = RunAgainst(
      [](bus::CanController& can) {
        ScriptedController(
            can, [](std::uint32_t k) -> std::optional<ValveInputs> {
              if (k >= 10 && k < 15) return std::nullopt;
              return ValveInputs{1.0, 5.0};
            },
            [](std::uint32_t k) -> std::optional<bus::ControlCommand> {
              if (k == 20) return bus::ControlCommand::kReset;
              return std::nullopt;
            });
      },
      0.004);
  const auto u_s = [&](std::size_t k) { return run.rows.rows.at(k).valves.u_s; };
  EXPECT_NEAR(u_s(11), 1.0, 1e-5);  // 200 us without a command: still held
  EXPECT_EQ(u_s(12), 0.0);          // tripped: de-energised
  EXPECT_EQ(run.rows.rows[12].valves.u_PC, 0.0);
  EXPECT_EQ(u_s(16), 0.0);          // commands are back, but the plant stays safe...
  EXPECT_EQ(u_s(19), 0.0);
  EXPECT_NEAR(u_s(20), 1.0, 1e-5);  // ...until the reset
  EXPECT_EQ(run.driver->watchdog_trips(), 1u);
  EXPECT_TRUE(HasEvent(run.result, "watchdog"));
  EXPECT_TRUE(HasEvent(run.result, "reset"));
}

TEST(ProtocolTest, ARejectedCommandIsNeverApplied) {
  // A controller whose every other command is corrupted on the wire: the plant holds the last valid
  // one and counts the bad CRCs.
  const BusRun run = RunAgainst(
      [](bus::CanController& can) {
        ControllerBusEndpoint endpoint(can);
        bus::MessageSender corrupt(bus::BusSchema::Builtin().Message("ValveCommand"));
        const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
        while (std::chrono::steady_clock::now() < give_up) {
          can.Poll(std::chrono::microseconds(50'000));
          for (const auto& sample : endpoint.TakeSamples()) {
            if (sample.status.state == bus::PlantRunState::kWaiting) endpoint.SendControl(bus::ControlCommand::kStart);
            if (sample.status.state == bus::PlantRunState::kStopped) return;
            if (sample.status.state != bus::PlantRunState::kRunning) continue;
            const std::uint32_t k = sample.status.step;
            endpoint.SendCommand({0.5, 5.0});  // valid
            if (k % 2 == 1) {                  // then a wild one with a broken CRC
              bus::CanFrame frame = corrupt.Begin();
              corrupt.Set(frame, 2, 9.0);
              corrupt.Finish(frame);
              frame.data[0] ^= 0xFF;
              can.Send(frame);
            }
            endpoint.SendTick(k);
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

TEST(ProtocolTest, StopMessageEndsTheRun) {
  const BusRun run = RunAgainst(
      [](bus::CanController& can) {
        ScriptedController(
            can, [](std::uint32_t) { return std::optional<ValveInputs>(ValveInputs{0, 5}); },
            [](std::uint32_t k) -> std::optional<bus::ControlCommand> {
              if (k == 30) return bus::ControlCommand::kStop;
              return std::nullopt;
            });
      },
      0.1);
  EXPECT_EQ(run.rows.rows.size(), 31u);  // rows 0..30: the stop came with sample 30
  EXPECT_FALSE(run.result.stop_reason.empty());
}

TEST(ProtocolTest, NoStartWithinTheTimeoutIsABusPeerError) {
  LoopbackCanBus bus;
  auto plant_can = bus.Attach("plant");
  plant_can->Start();
  BusDriverOptions options = Lockstep();
  options.start_timeout_s = 0.3;
  BusValveDriver driver(*plant_can, options);
  EXPECT_THROW(driver.BeforeRun(), BusPeerError);
}

TEST(ProtocolTest, RealtimeWatchdogTripsWhenTheControllerFallsSilent) {
  // Realtime over the in-memory bus: the controller answers the first 100 samples, then nothing. The
  // plant must de-energise within a few steps of the 250 us timeout (wall clock; generous bound).
  BusDriverOptions options;
  options.mode = bus::RunMode::kRealtime;
  const BusRun run = RunAgainst(
      [](bus::CanController& can) {
        ScriptedController(
            can, [](std::uint32_t k) -> std::optional<ValveInputs> {
              if (k < 100) return ValveInputs{1.0, 5.0};
              return std::nullopt;
            },
            nullptr, /*tick=*/false);
      },
      0.05, options);
  ASSERT_EQ(run.rows.rows.size(), 501u);
  EXPECT_EQ(run.driver->watchdog_trips(), 1u);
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

}  // namespace
}  // namespace hehpa
