// SPDX-License-Identifier: Apache-2.0
#pragma once
// The plant as a bus node: the valve source of a `run` that publishes the sensors and status of
// every step and takes the valve command from the bus, over any PlantLink (CAN frames, DDS samples,
// or both). The session then integrates the step.
//
//   start:    before step 0 the plant sends Status(waiting) every 100 ms until a Control(start).
//   reference: every control period (controller.T_s) the profile's targets for the sample go out
//             before its sensors, announced in its Status (a controller may track them instead of
//             a profile of its own).
//   lockstep: at step k it sends the sensors and Status(k), then waits for Tick(k); the last valid
//             ValveCommand received is applied from t_k. Virtual time: however slow either side is,
//             the run is the same.
//   realtime: at each wall-clock deadline it applies the newest valid command received so far (one
//             step of transport delay, as on a rig), then sends the sensors and Status(k).
//   valve electronics: the command is ValveSetpoint (spool setpoints) instead of ValveCommand; the
//             session's valve electronics close the spool loops at the plant's step.
//   watchdog: no valid command for `watchdog_s` (wall clock in realtime, steps in lockstep), or a
//             command deadline the transport saw missed (DDS), puts the plant in its safe state: both
//             valves de-energised (with valve electronics: the electronics too, so both voltages are
//             zero and the spools return to their spring positions, not to a setpoint), flagged in
//             Status, logged; only a Control(reset) leaves it.
//   lost:     the transport saw the controller go (DDS liveliness): safe state; in lockstep, where
//             virtual time cannot go on without it, the run ends as with a missing Tick.
//   stop:     Control(stop), or the duration's end, ends the run with Status(stopped).

#include <chrono>
#include <cstdint>
#include <string>

#include "hehpa/emulator/errors.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/hil/session.h"
#include "hehpa/io_bridge/links.h"

namespace hehpa::hil {

/// The default command watchdog: 2.5 command periods. The controller answers every sample, so its
/// command period is the I/O step, or ValveCommand's cycle time if that is longer.
double DefaultWatchdogSeconds(std::int64_t step_ns);

struct PlantBusNodeOptions {
  io_bridge::RunMode mode = io_bridge::RunMode::kLockstep;
  std::int64_t step_ns = 100'000;           ///< the I/O cycle: the bus's step counter counts these
  double watchdog_s = 250e-6;               ///< 2.5 periods of ValveCommand by default
  double start_timeout_s = 30;              ///< how long to wait for Control(start)
  double lockstep_timeout_s = 10;           ///< how long to wait for a Tick before declaring the controller lost
  std::int64_t reference_period_steps = 1;  ///< the Reference goes out every this many steps (0: never)
  /// The valves close their own spool loops: the command is ValveSetpoint (ValveCommand is ignored);
  /// the safe state de-energises their electronics.
  bool valve_electronics = false;
};

/// The options of a plant node for this parameter set: the watchdog's default, the reference every
/// controller.T_s (throws ConfigError naming the key unless it is a whole number of steps).
PlantBusNodeOptions PlantBusNodeOptionsFor(const ParameterSet& parameters, io_bridge::RunMode mode,
                                           std::int64_t step_ns);

class PlantBusNode final : public ValveSource {
 public:
  PlantBusNode(io_bridge::PlantLink& link, const PlantBusNodeOptions& options);

  /// Waits for Control(start); throws BusPeerError when none comes in time.
  void BeforeRun(RunContext& context) override;
  /// Publishes step k's sensors and status and takes the command (in lockstep: waits for Tick(k)).
  StepOutput Step(const StepInput& step, RunContext& context) override;
  void AfterRun(std::int64_t last_step, std::uint64_t overruns, RunContext& context) override;

  const io_bridge::RejectionCounts& rejections() const { return link_.rejections(); }
  SourceCounters Counters() const override { return {true, link_.rejections(), watchdog_trips_}; }
  std::uint64_t watchdog_trips() const { return watchdog_trips_; }
  bool lost_controller() const { return lost_controller_; }

 private:
  void Handle(const io_bridge::PlantInbox& received, std::int64_t k, double t, RunContext& context);
  void TripWatchdog(std::int64_t k, double t, const std::string& why, RunContext& context);
  void Publish(const StepInput& step);

  io_bridge::PlantLink& link_;
  PlantBusNodeOptions options_;
  emulator::ValveInputs command_;       ///< last valid command; zero until the first arrives
  emulator::SpoolSetpoints setpoints_;  ///< last valid setpoints (valve electronics); zero until the first
  bool wrong_contract_logged_ = false;
  std::chrono::steady_clock::time_point last_command_wall_;
  std::int64_t last_command_step_ = -1;  ///< lockstep: the step whose wait brought the last command
  bool safe_ = false;
  bool watchdog_tripped_ = false;
  std::uint64_t watchdog_trips_ = 0;
  bool lost_controller_ = false;
  std::uint64_t overruns_seen_ = 0;  ///< deadlines missed as of the last Status
  std::int64_t diagnostics_every_;   ///< I/O cycles between Diagnostics
};

/// The controller on the other side never started the run, or stopped answering in lockstep.
class BusPeerError : public emulator::SetupError {
 public:
  explicit BusPeerError(const std::string& message) : emulator::SetupError(message) {}
};

}  // namespace hehpa::hil
