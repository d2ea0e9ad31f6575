#pragma once
// The plant as a bus node: a ValveDriver that publishes the sensors and status of every step and
// takes the valve command from the bus, over any PlantLink (CAN frames, DDS samples, or both).
//
//   start:    before step 0 the plant sends Status(waiting) every 100 ms until a Control(start).
//   lockstep: at step k it sends the sensors and Status(k), then waits for Tick(k); the last valid
//             ValveCommand received is applied from t_k. Virtual time: however slow either side is,
//             the run is the same.
//   realtime: at each wall-clock deadline it applies the newest valid command received so far (one
//             step of transport delay, as on a rig), then sends the sensors and Status(k).
//   watchdog: no valid command for `watchdog_s` (wall clock in realtime, steps in lockstep), or a
//             command deadline the transport saw missed (DDS), puts the plant in its safe state: both
//             valves de-energised, flagged in Status, logged; only a Control(reset) leaves it.
//   lost:     the transport saw the controller go (DDS liveliness): safe state; in lockstep, where
//             virtual time cannot go on without it, the run ends as with a missing Tick.
//   stop:     Control(stop), or the duration's end, ends the run with Status(stopped).

#include <chrono>
#include <cstdint>
#include <string>

#include "hehpa/apps/session.h"
#include "hehpa/io_bridge/bus_faults.h"
#include "hehpa/io_bridge/links.h"

namespace hehpa {

struct BusDriverOptions {
  bus::RunMode mode = bus::RunMode::kLockstep;
  std::int64_t step_ns = 100'000;
  double watchdog_s = 250e-6;       ///< 2.5 periods of ValveCommand by default
  double start_timeout_s = 30;      ///< how long to wait for Control(start)
  double lockstep_timeout_s = 10;   ///< how long to wait for a Tick before declaring the controller lost
  bus::BusFaultGate* fault_gate = nullptr;  ///< a scenario's bus faults (moved to each step), if any
};

class BusValveDriver final : public ValveDriver {
 public:
  BusValveDriver(bus::PlantLink& link, const BusDriverOptions& options);

  /// Waits for Control(start); throws BusPeerError when none comes in time.
  void BeforeRun() override;
  ValveInputs Drive(std::int64_t k, double t, const PlantMeasurement& measurement, const ReferenceSample& reference,
                    ControllerTargets& targets) override;
  std::string stop_reason() const override { return stop_reason_; }
  std::vector<SessionEvent> TakeEvents() override;
  void NoteOverrun(std::int64_t /*k*/) override {
    ++overruns_;
    overran_ = true;
  }
  void AfterRun(std::int64_t last_step) override;
  std::vector<bus::FaultCommand> TakeFaultCommands() override {
    std::vector<bus::FaultCommand> out;
    out.swap(fault_commands_);
    return out;
  }
  void SetFaultState(std::uint64_t active_faults, std::uint32_t dropped_channels) override {
    faults_active_ = active_faults != 0;
    dropped_channels_ = dropped_channels;
  }

  const bus::RejectionCounts& rejections() const { return link_.rejections(); }
  std::uint64_t watchdog_trips() const { return watchdog_trips_; }
  bool lost_controller() const { return lost_controller_; }

 private:
  void Handle(const bus::PlantInbox& received, std::int64_t k, double t);
  void TripWatchdog(std::int64_t k, double t, const std::string& why);
  void Publish(std::int64_t k, const PlantMeasurement& measurement);

  bus::PlantLink& link_;
  BusDriverOptions options_;
  ValveInputs command_;                  ///< last valid command; zero until the first arrives
  std::chrono::steady_clock::time_point last_command_wall_;
  std::int64_t last_command_step_ = -1;  ///< lockstep: the step whose wait brought the last command
  bool safe_ = false;
  bool watchdog_tripped_ = false;
  std::uint64_t watchdog_trips_ = 0;
  bool lost_controller_ = false;
  std::uint64_t overruns_ = 0;
  bool overran_ = false;  ///< flag the next Status
  bool faults_active_ = false;
  std::uint32_t dropped_channels_ = 0;
  std::vector<bus::FaultCommand> fault_commands_;
  std::string stop_reason_;
  std::vector<SessionEvent> events_;
};

/// The controller on the other side never started the run, or stopped answering in lockstep.
class BusPeerError : public SetupError {
 public:
  explicit BusPeerError(const std::string& message) : SetupError(message) {}
};

}  // namespace hehpa
