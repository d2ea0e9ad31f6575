// SPDX-License-Identifier: Apache-2.0
#pragma once
// Applies a scenario to one run, at step boundaries, from around the plant runtime: the plant model
// stays pure, and the injector only uses the runtime's seams (parameters, forces, reinitialization)
// and post-processes the sensor readings.
//
// Physics of the drift faults:
//   viscosity: mu_visc follows the fault; with eta_mode constant the loss fraction follows Blasius,
//     (1 - eta_H) = (1 - eta_H0) (mu_visc / mu_visc0)^0.25; with eta_mode blasius the model's pipe
//     loss uses mu_visc directly.
//   pad wear: the plant's mu_d0 (and optionally V_B) change; the controller keeps its nominal copy.

#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/emulator/signals.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/fault_injection/scenario.h"

namespace hehpa::fault_injection {

struct FaultEvent {
  std::int64_t step = 0;
  double t = 0;
  std::string text;  ///< "start faults[0] (disturbance half_sine)"
};

/// The first and last step of a fault: it acts at steps start <= k < end.
struct StepWindow {
  std::int64_t start = 0;
  std::int64_t end = 0;
  bool Contains(std::int64_t k) const { return k >= start && k < end; }
};
StepWindow ToSteps(const Fault& fault, std::int64_t step_ns);

class FaultInjector {
 public:
  /// Binds the scenario to a run of the plant `nominal`: times to steps, random pulses drawn from the
  /// seed. Throws ConfigError if the scenario has too many faults or a target the plant rejects.
  FaultInjector(const FaultScenario& scenario, const emulator::PlantParameters& nominal, std::int64_t step_ns);
  ~FaultInjector();
  FaultInjector(const FaultInjector&) = delete;
  FaultInjector& operator=(const FaultInjector&) = delete;

  /// Adds the disturbance faults to the runtime's Phi_D; once, before step 0.
  void Attach(emulator::PlantRuntime& runtime);
  /// At t_k, before the state is measured: the plant parameters of step k and the forces acting over
  /// [t_k, t_k+1); the solver is reinitialized where something jumps.
  void BeginStep(std::int64_t k, emulator::PlantRuntime& runtime);
  /// The sensor faults of step k on `reading` (call once per step, from step 0). Returns the channels
  /// that deliver nothing at this step (a dropout); `reading` holds their last delivered value.
  emulator::ChannelMask ApplySensorFaults(std::int64_t k, emulator::PlantMeasurement& reading);
  /// A FaultCommand from the bus: starts (or stops) fault `fault`, a fault with trigger: bus, from step
  /// k on. Returns false (and logs why) for a fault that does not exist or is not bus-triggered.
  bool Trigger(int fault, bool start, std::int64_t k);
  /// Bit i: fault i acts at the step of the last BeginStep.
  std::uint64_t active_mask() const { return active_mask_; }
  std::vector<FaultEvent> TakeEvents();
  /// The plant parameters in force at the last BeginStep.
  const emulator::PlantParameters& plant() const { return current_; }
  const FaultScenario& scenario() const { return scenario_; }

 private:
  struct Track;
  struct SensorState;
  class Force;
  void SetWindow(std::size_t fault, StepWindow w);
  FaultScenario scenario_;
  emulator::PlantParameters nominal_, current_;
  std::int64_t step_ns_;
  std::vector<StepWindow> windows_;
  std::vector<StepWindow> nominal_windows_;  // as scheduled from t = 0 (bus-triggered: from the trigger)
  std::vector<Track> tracks_;
  std::vector<double> track_levels_;
  std::vector<SensorState> sensors_;
  std::shared_ptr<Force> force_;
  std::uint64_t active_mask_ = 0;
  std::vector<FaultEvent> events_;
  emulator::PlantMeasurement delivered_;  // the last reading of each channel that was delivered
  bool has_delivered_ = false;
};

}  // namespace hehpa::fault_injection
