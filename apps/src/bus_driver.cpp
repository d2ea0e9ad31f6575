#include "hehpa/apps/bus_driver.h"

#include "hehpa/emulator/number_format.h"

namespace hehpa {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::duration;
using std::chrono::microseconds;

constexpr int kDiagnosticsEverySteps = 100;  // 10 ms at 100 us: the Diagnostics cycle time
constexpr int kStoppedAnnouncements = 5;

}  // namespace

BusValveDriver::BusValveDriver(bus::CanController& can, const BusDriverOptions& options)
    : can_(can), endpoint_(can), options_(options) {}

void BusValveDriver::BeforeRun() {
  const auto deadline = Clock::now() + duration<double>(options_.start_timeout_s);
  bus::PlantStatus waiting;
  waiting.mode = options_.mode;
  waiting.state = bus::PlantRunState::kWaiting;
  while (Clock::now() < deadline) {
    endpoint_.SendStatus(waiting);
    const auto next_announce = Clock::now() + std::chrono::milliseconds(100);
    while (Clock::now() < next_announce) {
      can_.Poll(microseconds(10'000));
      for (const bus::ControlCommand c : endpoint_.Take().controls) {
        if (c == bus::ControlCommand::kStart) {
          events_.push_back({0.0, 0, "controller started the run"});
          last_command_wall_ = Clock::now();
          return;
        }
      }
    }
  }
  throw BusPeerError("no Control(start) on " + can_.name() + " within " + FormatNumber(options_.start_timeout_s) +
                     " s: is the controller (hehpa-ctrl) running on the same bus?");
}

void BusValveDriver::TripWatchdog(std::int64_t k, double t) {
  if (safe_) return;
  safe_ = true;
  watchdog_tripped_ = true;
  ++watchdog_trips_;
  events_.push_back({t, k, "watchdog: no valid valve command for " + FormatNumber(options_.watchdog_s * 1e6) +
                               " us; safe state (u_s = 0, u_PC = 0) until Control(reset)"});
}

void BusValveDriver::Handle(const bus::PlantBusEndpoint::Received& received, std::int64_t k, double t) {
  if (received.command) {
    command_ = *received.command;
    last_command_wall_ = Clock::now();
    last_command_step_ = k;
  }
  for (const bus::ControlCommand c : received.controls) {
    if (c == bus::ControlCommand::kStop && stop_reason_.empty()) {
      stop_reason_ = "Control(stop) from the controller";
      events_.push_back({t, k, stop_reason_});
    } else if (c == bus::ControlCommand::kReset && safe_) {
      safe_ = false;
      watchdog_tripped_ = false;
      last_command_wall_ = Clock::now();
      last_command_step_ = k;
      events_.push_back({t, k, "Control(reset): left the safe state"});
    }
  }
}

void BusValveDriver::Publish(std::int64_t k, const PlantMeasurement& measurement) {
  endpoint_.SendMeasurement(measurement);
  bus::PlantStatus status;
  status.step = static_cast<std::uint32_t>(k);
  status.mode = options_.mode;
  status.state = safe_ ? bus::PlantRunState::kSafe : bus::PlantRunState::kRunning;
  status.watchdog_tripped = watchdog_tripped_;
  status.overrun = overran_;
  overran_ = false;
  endpoint_.SendStatus(status);
  if (k % kDiagnosticsEverySteps == 0) endpoint_.SendDiagnostics(overruns_);
}

ValveInputs BusValveDriver::Drive(std::int64_t k, double t, const PlantMeasurement& measurement,
                                  const ReferenceSample& /*reference*/, ControllerTargets& targets) {
  targets = NoTargets();
  if (options_.mode == bus::RunMode::kRealtime) {
    can_.Poll(microseconds(0));
    Handle(endpoint_.Take(), k, t);
    if (duration<double>(Clock::now() - last_command_wall_).count() > options_.watchdog_s) TripWatchdog(k, t);
    Publish(k, measurement);
  } else {
    Publish(k, measurement);
    const auto deadline = Clock::now() + duration<double>(options_.lockstep_timeout_s);
    bool ticked = false;
    while (!ticked && stop_reason_.empty()) {
      if (Clock::now() > deadline) {
        lost_controller_ = true;
        stop_reason_ = "no Tick(" + std::to_string(k) + ") within " + FormatNumber(options_.lockstep_timeout_s) +
                       " s: the controller stopped answering";
        events_.push_back({t, k, stop_reason_});
        break;
      }
      can_.Poll(microseconds(100'000));
      const bus::PlantBusEndpoint::Received received = endpoint_.Take();
      Handle(received, k, t);
      for (const std::uint32_t tick : received.ticks) ticked |= tick == static_cast<std::uint32_t>(k);
    }
    // Virtual time: the steps since the last valid command.
    const double since_command = static_cast<double>(k - last_command_step_) * static_cast<double>(options_.step_ns) / 1e9;
    if (since_command > options_.watchdog_s + 1e-12) TripWatchdog(k, t);
  }
  return safe_ ? ValveInputs{} : command_;
}

std::vector<SessionEvent> BusValveDriver::TakeEvents() {
  std::vector<SessionEvent> out = std::move(events_);
  events_.clear();
  return out;
}

void BusValveDriver::AfterRun(std::int64_t last_step) {
  bus::PlantStatus stopped;
  stopped.step = static_cast<std::uint32_t>(last_step < 0 ? 0 : last_step);
  stopped.mode = options_.mode;
  stopped.state = bus::PlantRunState::kStopped;
  stopped.watchdog_tripped = watchdog_tripped_;
  endpoint_.SendDiagnostics(overruns_);
  // Several times over 100 ms: a controller that fell behind (its receive queue full) still learns
  // that the run is over.
  for (int i = 0; i < kStoppedAnnouncements; ++i) {
    endpoint_.SendStatus(stopped);
    can_.Poll(microseconds(20'000));
    endpoint_.Take();
  }
}

}  // namespace hehpa
