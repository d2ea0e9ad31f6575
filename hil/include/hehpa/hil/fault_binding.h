// SPDX-License-Identifier: Apache-2.0
#pragma once
// A fault scenario bound to one run: the injector (plant parameters, forces, sensor faults) and, on a
// run with a transport, the bus-fault gate, moved to each step together, and the one router of
// FaultCommands: a command starts or stops the scenario's bus-triggered fault in both from the next
// step on.

#include <cstdint>
#include <memory>
#include <vector>

#include "hehpa/emulator/channels.h"
#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/plant_runtime.h"
#include "hehpa/fault_injection/injector.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/bus_fault_gate.h"
#include "hehpa/hil/session.h"

namespace hehpa::hil {

class ScenarioBinding {
 public:
  /// Binds `scenario` (which must outlive the binding) to a run. Throws ConfigError if it has too many
  /// faults or a target the plant's parameters reject.
  ScenarioBinding(const fault_injection::FaultScenario& scenario, const ParameterSet& nominal, std::int64_t step_ns);

  /// The scenario's bus faults as a gate for the transport that carries the controller: on CAN at the
  /// frame level (io_bridge::WithMessageGate), on DDS at the sample level (PlantLink::SetFaultGate).
  /// Null when the scenario has no bus faults. `controller_on_can` refuses error frames off CAN.
  BusFaultGate* EnableBusFaults(bool controller_on_can);
  const BusFaultGate* bus_gate() const { return gate_.get(); }

  /// Adds the disturbance faults to the runtime's Phi_D; once, before step 0.
  void Attach(emulator::PlantRuntime& runtime) { injector_.Attach(runtime); }
  /// At t_k, before the state is measured: the plant, the forces and the bus rules of step k.
  void BeginStep(std::int64_t k, emulator::PlantRuntime& runtime);
  /// The sensor faults of step k on `reading`; returns the channels that deliver nothing.
  emulator::ChannelMask ApplySensorFaults(std::int64_t k, emulator::PlantMeasurement& reading) {
    return injector_.ApplySensorFaults(k, reading);
  }
  /// A FaultCommand from the bus, acting from step `from_step` on.
  void Trigger(int fault, bool start, std::int64_t from_step);

  std::uint64_t active_mask() const { return injector_.active_mask(); }
  bool bus_faults_active() const { return gate_ && gate_->active(); }
  std::vector<SessionEvent> TakeEvents();
  const fault_injection::FaultScenario& scenario() const { return scenario_; }

 private:
  const fault_injection::FaultScenario& scenario_;
  std::int64_t step_ns_;
  fault_injection::FaultInjector injector_;
  std::unique_ptr<BusFaultGate> gate_;
};

}  // namespace hehpa::hil
