#include "hehpa/apps/bus_driver.h"

#include <cmath>

#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/sensors.h"

namespace hehpa {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::duration;
using std::chrono::microseconds;

constexpr int kDiagnosticsEverySteps = 100;  // 10 ms at 100 us: the Diagnostics cycle time
constexpr int kStoppedAnnouncements = 5;

}  // namespace

BusValveDriver::BusValveDriver(bus::PlantLink& link, const BusDriverOptions& options) : link_(link), options_(options) {}

void BusValveDriver::BeforeRun() {
  const auto deadline = Clock::now() + duration<double>(options_.start_timeout_s);
  bus::PlantStatus waiting;
  waiting.mode = options_.mode;
  waiting.state = bus::PlantRunState::kWaiting;
  bool started = false;
  while (Clock::now() < deadline) {
    if (!started) link_.SendStatus(waiting);
    const auto next_announce = Clock::now() + std::chrono::milliseconds(100);
    while (Clock::now() < next_announce) {
      for (const bus::ControlCommand c : link_.Poll(microseconds(10'000)).controls) started |= c == bus::ControlCommand::kStart;
      // The controller's start can come before this side's matching is complete (DDS): wait for it.
      if (started && link_.ReadyToStart()) {
        events_.push_back({0.0, 0, "controller started the run"});
        last_command_wall_ = Clock::now();
        return;
      }
    }
  }
  const std::string problems = link_.Problems();
  throw BusPeerError((started ? "Control(start) came, but the transport " + link_.name() + " did not connect within "
                              : "no Control(start) on " + link_.name() + " within ") +
                     FormatNumber(options_.start_timeout_s) + " s" + (problems.empty() ? "" : ": " + problems) +
                     ": is the controller (hehpa-ctrl) running on the same bus?");
}

void BusValveDriver::TripWatchdog(std::int64_t k, double t, const std::string& why) {
  if (safe_) return;
  safe_ = true;
  watchdog_tripped_ = true;
  ++watchdog_trips_;
  events_.push_back({t, k, "watchdog: " + why + "; safe state (u_s = 0, u_PC = 0) until Control(reset)"});
}

void BusValveDriver::Handle(const bus::PlantInbox& received, std::int64_t k, double t) {
  for (const bus::FaultCommand& f : received.faults) {
    // From the next step on, for the plant (the session's injector) and the transport (the gate).
    if (options_.fault_gate != nullptr) options_.fault_gate->Trigger(f.fault, f.start, k + 1);
    fault_commands_.push_back(f);
  }
  if (received.command) {
    command_ = *received.command;
    last_command_wall_ = Clock::now();
    last_command_step_ = k;
  }
  for (const bus::ControlCommand c : received.controls) {
    if (c == bus::ControlCommand::kStop && stop_reason_.empty()) {
      stop_reason_ = "Control(stop) from the controller";
      events_.push_back({t, k, stop_reason_});
    } else if (c == bus::ControlCommand::kReset && safe_ && !lost_controller_) {
      safe_ = false;
      watchdog_tripped_ = false;
      last_command_wall_ = Clock::now();
      last_command_step_ = k;
      events_.push_back({t, k, "Control(reset): left the safe state"});
    }
  }
  if (received.deadline_missed > 0 && options_.mode == bus::RunMode::kRealtime) {
    TripWatchdog(k, t, "the ValveCommand deadline (" + FormatNumber(options_.watchdog_s * 1e6) + " us) was missed on " +
                           link_.name());
  }
  if (received.controller_lost) {
    TripWatchdog(k, t, "the controller's liveliness lapsed on " + link_.name() + " (controller lost)");
    if (options_.mode == bus::RunMode::kLockstep && stop_reason_.empty()) {
      lost_controller_ = true;
      stop_reason_ = "the controller was lost (liveliness lapsed on " + link_.name() + ")";
      events_.push_back({t, k, stop_reason_});
    }
  }
}

void BusValveDriver::Publish(std::int64_t k, const PlantMeasurement& measurement) {
  if (dropped_channels_ == 0) {
    link_.SendMeasurement(static_cast<std::uint32_t>(k), measurement);
  } else {
    // A sensor dropout: no frame carrying the channel goes out (the links send no frame with a NaN).
    PlantMeasurement y = measurement;
    for (std::size_t i = 0; i < kSensorChannelNames.size(); ++i) {
      if (dropped_channels_ & (std::uint32_t{1} << i)) y.*SensorChannelField(i) = std::nan("");
    }
    link_.SendMeasurement(static_cast<std::uint32_t>(k), y);
  }
  bus::PlantStatus status;
  status.step = static_cast<std::uint32_t>(k);
  status.mode = options_.mode;
  status.state = safe_ ? bus::PlantRunState::kSafe : bus::PlantRunState::kRunning;
  status.watchdog_tripped = watchdog_tripped_;
  status.overrun = overran_;
  status.fault_active = faults_active_ || (options_.fault_gate != nullptr && options_.fault_gate->active());
  overran_ = false;
  link_.SendStatus(status);
  if (k % kDiagnosticsEverySteps == 0) link_.SendDiagnostics(overruns_);
}

ValveInputs BusValveDriver::Drive(std::int64_t k, double t, const PlantMeasurement& measurement,
                                  const ReferenceSample& /*reference*/, ControllerTargets& targets) {
  targets = NoTargets();
  if (options_.fault_gate != nullptr) options_.fault_gate->BeginStep(k);
  if (options_.mode == bus::RunMode::kRealtime) {
    // The watchdog counts from the first step: the pacer's lead-in lies between the start and it, and
    // the first command can only answer sample 0.
    if (k == 0) last_command_wall_ = Clock::now();
    Handle(link_.Poll(microseconds(0)), k, t);
    if (duration<double>(Clock::now() - last_command_wall_).count() > options_.watchdog_s) {
      TripWatchdog(k, t, "no valid valve command for " + FormatNumber(options_.watchdog_s * 1e6) + " us");
    }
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
      const bus::PlantInbox received = link_.Poll(microseconds(100'000));
      Handle(received, k, t);
      for (const std::uint32_t tick : received.ticks) ticked |= tick == static_cast<std::uint32_t>(k);
    }
    // Virtual time: the steps since the last valid command.
    const double since_command = static_cast<double>(k - last_command_step_) * static_cast<double>(options_.step_ns) / 1e9;
    if (since_command > options_.watchdog_s + 1e-12) {
      TripWatchdog(k, t, "no valid valve command for " + FormatNumber(options_.watchdog_s * 1e6) + " us");
    }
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
  link_.SendDiagnostics(overruns_);
  // Several times over 100 ms: a controller that fell behind (its receive queue full) still learns
  // that the run is over.
  for (int i = 0; i < kStoppedAnnouncements; ++i) {
    link_.SendStatus(stopped);
    const auto next = Clock::now() + std::chrono::milliseconds(20);
    while (Clock::now() < next) link_.Poll(std::chrono::duration_cast<microseconds>(next - Clock::now()));
  }
}

}  // namespace hehpa
