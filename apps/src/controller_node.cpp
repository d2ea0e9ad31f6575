#include "hehpa/apps/controller_node.h"

#include <chrono>
#include <cmath>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/plant_runtime.h"

namespace hehpa {

ControllerNodeResult RunControllerNode(bus::ControllerLink& link, const ParameterSet& parameters,
                                       const AccelerationProfile& profile, const ControllerNodeOptions& options) {
  using Clock = std::chrono::steady_clock;
  const double samples_per_period = parameters.controller.T_s * 1e9 / static_cast<double>(options.step_ns);
  const auto steps_per_sample = static_cast<std::int64_t>(std::llround(samples_per_period));
  if (steps_per_sample < 1 || std::abs(samples_per_period - static_cast<double>(steps_per_sample)) > 1e-9) {
    throw ConfigError("'controller.T_s' = " + FormatNumber(parameters.controller.T_s) +
                      " s is not a whole multiple of the I/O step " +
                      FormatNumber(static_cast<double>(options.step_ns) / 1e3) + " us (--step-us)");
  }
  ReferenceController controller(options.kind, parameters.controller, parameters.plant);
  ControllerNodeResult result;
  ValveInputs command;
  auto last_sample = Clock::now();
  while (true) {
    const std::vector<bus::ControllerSample> samples = link.Poll(std::chrono::microseconds(100'000));
    if (!samples.empty()) last_sample = Clock::now();
    if (options.measure_round_trip) {
      if (const auto us = link.TakeRoundTripUs()) result.round_trip_us.push_back(*us);
    }
    for (const bus::ControllerSample& sample : samples) {
      switch (sample.status.state) {
        case bus::PlantRunState::kWaiting:
          link.SendControl(bus::ControlCommand::kStart);
          continue;
        case bus::PlantRunState::kStopped:
          result.plant_stopped = true;
          result.rejections = link.rejections();
          return result;
        case bus::PlantRunState::kRunning:
        case bus::PlantRunState::kSafe:
          break;
      }
      const std::int64_t k = sample.status.step;
      if (!sample.complete) ++result.incomplete_samples;
      if (k % steps_per_sample == 0) {
        command = controller.Step(sample.measurement, profile.At(TimeOfStep(k, options.step_ns))).command;
      }
      for (const auto& [step, fault_command] : options.fault_commands) {
        if (step == k) link.SendFaultCommand(fault_command);
      }
      if (options.measure_round_trip) link.MarkRoundTrip();
      link.SendCommand(command);
      if (sample.status.mode == bus::RunMode::kLockstep) link.SendTick(static_cast<std::uint32_t>(k));
      ++result.samples;
    }
    if (link.peer_lost()) {
      result.error = "the plant was lost (liveliness lapsed on " + link.name() + ")";
      result.rejections = link.rejections();
      return result;
    }
    if (std::chrono::duration<double>(Clock::now() - last_sample).count() > options.idle_timeout_s) {
      result.error = "no sample from the plant on " + link.name() + " for " + FormatNumber(options.idle_timeout_s) + " s";
      result.rejections = link.rejections();
      return result;
    }
  }
}

}  // namespace hehpa
