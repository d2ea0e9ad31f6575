// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/controller_node.h"

#include <chrono>
#include <cmath>
#include <optional>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/step_clock.h"

namespace hehpa::hil {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

ControllerNodeResult RunControllerNode(io_bridge::ControllerLink& link, const ParameterSet& parameters,
                                       const profiles::AccelerationProfile* profile,
                                       const ControllerNodeOptions& options) {
  const bool bus_reference = options.reference == ReferenceSource::kBus;
  if (!bus_reference && profile == nullptr) throw emulator::ConfigError("controller node: no reference profile");
  const std::int64_t steps_per_sample =
      emulator::StepsPerPeriod(parameters.controller.T_s, options.step_ns, "controller.T_s");
  controller_ref::ReferenceController controller(options.kind, parameters.controller, parameters.plant);
  ControllerNodeResult result;
  controller_ref::ControllerOutput command;
  const auto step_controller = [&](const emulator::PlantMeasurement& y, const emulator::ReferenceSample& r) {
    command = options.valve_electronics ? controller.StepOuter(y, r) : controller.Step(y, r);
  };
  std::optional<emulator::ReferenceSample> bus_target;  // the plant's newest reference
  auto last_sample = Clock::now();
  bool in_run = false;
  while (true) {
    const std::vector<io_bridge::ControllerSample> samples = link.Poll(std::chrono::microseconds(100'000));
    if (!samples.empty()) last_sample = Clock::now();
    if (options.measure_round_trip) {
      if (const auto us = link.TakeRoundTripUs()) result.round_trip_us.push_back(*us);
    }
    for (const io_bridge::ControllerSample& sample : samples) {
      switch (sample.status.state) {
        case io_bridge::PlantRunState::kWaiting: link.SendControl(io_bridge::ControlCommand::kStart); continue;
        case io_bridge::PlantRunState::kStopped:
          if (options.ignore_stops_before_start && !in_run) continue;
          result.plant_stopped = true;
          result.rejections = link.rejections();
          return result;
        case io_bridge::PlantRunState::kRunning:
        case io_bridge::PlantRunState::kSafe: in_run = true; break;
      }
      const std::int64_t k = sample.status.step;
      if (!sample.complete) ++result.incomplete_samples;
      if (sample.reference) bus_target = sample.reference;
      if (k % steps_per_sample == 0) {
        if (!bus_reference) {
          step_controller(sample.measurement, profile->At(emulator::TimeOfStep(k, options.step_ns)));
        } else {
          if (!sample.reference) ++result.samples_without_reference;
          if (bus_target) step_controller(sample.measurement, *bus_target);
        }
      }
      for (const auto& [step, fault_command] : options.fault_commands) {
        if (step == k) link.SendFaultCommand(fault_command);
      }
      if (options.measure_round_trip) link.MarkRoundTrip();
      if (options.valve_electronics) {
        link.SendSetpoints(command.setpoints);
      } else {
        link.SendCommand(command.command);
      }
      if (sample.status.mode == io_bridge::RunMode::kLockstep) link.SendTick(static_cast<std::uint32_t>(k));
      ++result.samples;
    }
    if (link.peer_lost()) {
      result.error = "the plant was lost (liveliness lapsed on " + link.name() + ")";
      result.rejections = link.rejections();
      return result;
    }
    if (std::chrono::duration<double>(Clock::now() - last_sample).count() > options.idle_timeout_s) {
      result.plant_silent = true;
      result.error = "no sample from the plant on " + link.name() + " for " +
                     emulator::FormatNumber(options.idle_timeout_s) + " s";
      result.rejections = link.rejections();
      return result;
    }
  }
}

}  // namespace hehpa::hil
