// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/plant_bus_node.h"

#include <algorithm>

#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::hil {
namespace {

using emulator::FormatNumber;
using Clock = std::chrono::steady_clock;
using std::chrono::duration;
using std::chrono::microseconds;

constexpr int kStoppedAnnouncements = 5;

}  // namespace

double DefaultWatchdogSeconds(std::int64_t step_ns) {
  return 2.5 * std::max(io_bridge::BusSchema::Builtin().Message("ValveCommand").cycle_time_us * 1e-6,
                        emulator::StepSeconds(step_ns));
}

PlantBusNodeOptions PlantBusNodeOptionsFor(const ParameterSet& parameters, io_bridge::RunMode mode,
                                           std::int64_t step_ns) {
  PlantBusNodeOptions options;
  options.mode = mode;
  options.step_ns = step_ns;
  options.watchdog_s = DefaultWatchdogSeconds(step_ns);
  options.reference_period_steps = emulator::StepsPerPeriod(parameters.controller.T_s, step_ns, "controller.T_s");
  return options;
}

PlantBusNode::PlantBusNode(io_bridge::PlantLink& link, const PlantBusNodeOptions& options)
    : link_(link),
      options_(options),
      // Diagnostics at their cycle time (10 ms), in I/O cycles.
      diagnostics_every_(std::max<std::int64_t>(
          1, static_cast<std::int64_t>(io_bridge::BusSchema::Builtin().Message("Diagnostics").cycle_time_us) * 1000 /
                 options.step_ns)) {}

void PlantBusNode::BeforeRun(RunContext& context) {
  const auto deadline = Clock::now() + duration<double>(options_.start_timeout_s);
  io_bridge::PlantStatus waiting;
  waiting.mode = options_.mode;
  waiting.state = io_bridge::PlantRunState::kWaiting;
  bool started = false;
  while (Clock::now() < deadline) {
    if (!started) link_.SendStatus(waiting);
    const auto next_announce = Clock::now() + std::chrono::milliseconds(100);
    while (Clock::now() < next_announce) {
      for (const io_bridge::ControlCommand c : link_.Poll(microseconds(10'000)).controls)
        started |= c == io_bridge::ControlCommand::kStart;
      // The controller's start can come before this side's matching is complete (DDS): wait for it.
      if (started && link_.ReadyToStart()) {
        context.Log(0, 0.0, "controller started the run");
        last_command_wall_ = Clock::now();
        return;
      }
    }
  }
  const std::string problems = link_.Problems();
  throw BusPeerError((started ? "Control(start) came, but the transport " + link_.name() + " did not connect within "
                              : "no Control(start) on " + link_.name() + " within ") +
                     emulator::FormatNumber(options_.start_timeout_s) + " s" +
                     (problems.empty() ? "" : ": " + problems) +
                     ": is the controller (hehpa-ctrl) running on the same bus?");
}

void PlantBusNode::TripWatchdog(std::int64_t k, double t, const std::string& why, RunContext& context) {
  if (safe_) return;
  safe_ = true;
  watchdog_tripped_ = true;
  ++watchdog_trips_;
  context.Log(k, t, "watchdog: " + why + "; safe state (u_s = 0, u_PC = 0) until Control(reset)");
}

void PlantBusNode::Handle(const io_bridge::PlantInbox& received, std::int64_t k, double t, RunContext& context) {
  for (const io_bridge::FaultCommand& f : received.faults) context.ReceivedFaultCommand(f);
  // The contract the plant's valves take: voltages, or setpoints for their own electronics. The
  // other one refreshes nothing (the watchdog sees no command) and is logged once.
  const bool wrong_contract =
      options_.valve_electronics ? received.command.has_value() : received.setpoints.has_value();
  if (wrong_contract && !wrong_contract_logged_) {
    wrong_contract_logged_ = true;
    context.Log(k, t,
                options_.valve_electronics
                    ? "ValveCommand ignored: the plant's valves close their own spool loops and take ValveSetpoint "
                      "(--valve-electronics on)"
                    : "ValveSetpoint ignored: the plant's valves take voltages in ValveCommand (--valve-electronics "
                      "off)");
  }
  if (options_.valve_electronics ? received.setpoints.has_value() : received.command.has_value()) {
    if (received.command) command_ = *received.command;
    if (received.setpoints) setpoints_ = *received.setpoints;
    last_command_wall_ = Clock::now();
    last_command_step_ = k;
  }
  for (const io_bridge::ControlCommand c : received.controls) {
    if (c == io_bridge::ControlCommand::kStop) {
      context.Stop(k, t, "Control(stop) from the controller");
    } else if (c == io_bridge::ControlCommand::kReset && safe_ && !lost_controller_) {
      safe_ = false;
      watchdog_tripped_ = false;
      last_command_wall_ = Clock::now();
      last_command_step_ = k;
      context.Log(k, t, "Control(reset): left the safe state");
    }
  }
  if (received.deadline_missed > 0 && options_.mode == io_bridge::RunMode::kRealtime) {
    TripWatchdog(k, t,
                 "the ValveCommand deadline (" + emulator::FormatNumber(options_.watchdog_s * 1e6) +
                     " us) was missed on " + link_.name(),
                 context);
  }
  if (received.controller_lost) {
    TripWatchdog(k, t, "the controller's liveliness lapsed on " + link_.name() + " (controller lost)", context);
    if (options_.mode == io_bridge::RunMode::kLockstep && context.stop_reason().empty()) {
      lost_controller_ = true;
      context.Stop(k, t, "the controller was lost (liveliness lapsed on " + link_.name() + ")");
    }
  }
}

void PlantBusNode::Publish(const StepInput& step) {
  const bool control_sample = options_.reference_period_steps > 0 && step.k % options_.reference_period_steps == 0;
  const bool reference_sent = control_sample && step.reference != nullptr &&
                              link_.SendReference(static_cast<std::uint32_t>(step.k), *step.reference);
  // A sensor dropout: no frame (CAN) or sample (DDS) carrying a dropped channel goes out.
  link_.SendMeasurement(static_cast<std::uint32_t>(step.k), *step.measurement, step.dropped);
  io_bridge::PlantStatus status;
  status.reference_sent = reference_sent;
  status.step = static_cast<std::uint32_t>(step.k);
  status.mode = options_.mode;
  status.state = safe_ ? io_bridge::PlantRunState::kSafe : io_bridge::PlantRunState::kRunning;
  status.watchdog_tripped = watchdog_tripped_;
  status.overrun = step.overruns > overruns_seen_;  // the previous step missed its deadline
  status.fault_active = step.active_faults != 0 || step.bus_faults_active;
  status.accuracy_warning = step.accuracy_warning;
  status.corner_crossed = step.corner_crossed;
  overruns_seen_ = step.overruns;
  link_.SendStatus(status);
  if (step.k % diagnostics_every_ == 0) link_.SendDiagnostics(step.overruns);
}

StepOutput PlantBusNode::Step(const StepInput& step, RunContext& context) {
  const std::int64_t k = step.k;
  const double t = step.t;
  if (options_.mode == io_bridge::RunMode::kRealtime) {
    // The watchdog counts from the first step: the pacer's lead-in lies between the start and it, and
    // the first command can only answer sample 0.
    if (k == 0) last_command_wall_ = Clock::now();
    Handle(link_.Poll(microseconds(0)), k, t, context);
    if (duration<double>(Clock::now() - last_command_wall_).count() > options_.watchdog_s) {
      TripWatchdog(k, t, "no valid valve command for " + emulator::FormatNumber(options_.watchdog_s * 1e6) + " us",
                   context);
    }
    Publish(step);
  } else {
    Publish(step);
    const auto deadline = Clock::now() + duration<double>(options_.lockstep_timeout_s);
    bool ticked = false;
    while (!ticked && context.stop_reason().empty() && !context.interrupted()) {
      if (Clock::now() > deadline) {
        lost_controller_ = true;
        context.Stop(k, t,
                     "no Tick(" + std::to_string(k) + ") within " +
                         emulator::FormatNumber(options_.lockstep_timeout_s) + " s: the controller stopped answering");
        break;
      }
      const io_bridge::PlantInbox received = link_.Poll(microseconds(100'000));
      Handle(received, k, t, context);
      for (const std::uint32_t tick : received.ticks) ticked |= tick == static_cast<std::uint32_t>(k);
    }
    // Virtual time: the steps since the last valid command.
    const double since_command = emulator::TimeOfStep(k - last_command_step_, options_.step_ns);
    if (since_command > options_.watchdog_s + 1e-12) {
      TripWatchdog(k, t, "no valid valve command for " + emulator::FormatNumber(options_.watchdog_s * 1e6) + " us",
                   context);
    }
  }
  StepOutput out;
  out.valves = safe_ || options_.valve_electronics ? emulator::ValveInputs{} : command_;
  out.setpoints = setpoints_;
  out.de_energised = safe_;
  return out;
}

void PlantBusNode::AfterRun(std::int64_t last_step, std::uint64_t overruns, RunContext& /*context*/) {
  io_bridge::PlantStatus stopped;
  stopped.step = static_cast<std::uint32_t>(last_step < 0 ? 0 : last_step);
  stopped.mode = options_.mode;
  stopped.state = io_bridge::PlantRunState::kStopped;
  stopped.watchdog_tripped = watchdog_tripped_;
  link_.SendDiagnostics(overruns);
  // Several times over 100 ms: a controller that fell behind (its receive queue full) still learns
  // that the run is over.
  for (int i = 0; i < kStoppedAnnouncements; ++i) {
    link_.SendStatus(stopped);
    const auto next = Clock::now() + std::chrono::milliseconds(20);
    while (Clock::now() < next) link_.Poll(std::chrono::duration_cast<microseconds>(next - Clock::now()));
  }
}

}  // namespace hehpa::hil
