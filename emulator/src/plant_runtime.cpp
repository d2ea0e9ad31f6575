// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/plant_runtime.h"

#include <cmath>
#include <string>
#include <utility>

#include <cvode/cvode.h>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::emulator {
namespace {
std::int64_t CheckedStep(std::int64_t step_ns) {
  if (step_ns <= 0) throw ConfigError("I/O step = " + std::to_string(step_ns) + " ns must be positive");
  return step_ns;
}
}  // namespace

PlantRuntime::PlantRuntime(const PlantParameters& plant, const SolverParameters& solver, std::int64_t step_ns,
                           const PlantState& x0)
    : step_ns_(CheckedStep(step_ns)), integrator_(plant, solver, 0.0, x0, &forces_) {}

void PlantRuntime::AddForce(std::shared_ptr<const ExternalForce> force) {
  forces_.Add(std::move(force));
  integrator_.Reinitialize(time(), state());
}

void PlantRuntime::Reinitialize() { integrator_.Reinitialize(time(), state()); }

PlantOutputs PlantRuntime::Outputs() const {
  const double t = time();
  return model().Outputs(t, state(), PlantInputs{valves_, DisturbanceForceAt(t)});
}

AdvanceStatus PlantRuntime::Step() {
  // A non-finite voltage would only surface as repeated right-hand-side failures; name it instead.
  for (const auto& [name, value] : {std::pair{"u_s", valves_.u_s}, std::pair{"u_PC", valves_.u_PC}}) {
    if (!std::isfinite(value)) {
      AdvanceStatus status;
      status.flag = CV_ILL_INPUT;
      status.t = time();
      status.message = std::string("valve input ") + name + " = " + FormatNumber(value) + " V is not finite";
      return status;
    }
  }
  AdvanceStatus status = integrator_.AdvanceTo(TimeOfStep(step_index_ + 1), valves_);  // not const: moved out
  if (status.ok()) ++step_index_;
  return status;
}

}  // namespace hehpa::emulator
