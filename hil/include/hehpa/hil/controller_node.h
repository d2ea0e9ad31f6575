// SPDX-License-Identifier: Apache-2.0
#pragma once
// The reference controller as a bus node (hehpa-ctrl): it answers the plant's Status(waiting) with
// Control(start), computes the controller on every sample the plant closes with Status(k) (every
// T_s / step samples; the command is resent every sample in between, as a cyclic message) against
// the reference of its own profile or the one the plant sends (ReferenceSource::kBus), sends
// the ValveCommand (or, for valves with their own electronics, the outer loops' ValveSetpoint) and,
// in lockstep, Tick(k); it ends when the plant reports stopped. Over any
// ControllerLink: CAN frames or DDS samples.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "hehpa/controller_ref/reference_controller.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/io_bridge/links.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa::hil {

enum class ReferenceSource {
  kProfile,  ///< its own profile (it must be the plant's)
  kBus,      ///< the plant's Reference messages; a sample whose reference is missing reuses the last
};

struct ControllerNodeOptions {
  controller_ref::ControllerKind kind = controller_ref::ControllerKind::kFtsmc;
  std::int64_t step_ns = 100'000;   ///< the plant's I/O step (the step counter's unit)
  double idle_timeout_s = 30;       ///< give up after this long without a sample from the plant
  bool measure_round_trip = false;  ///< time each command to the plant's next sensor frame
  ReferenceSource reference = ReferenceSource::kProfile;
  /// The plant's valves close their own spool loops: run the outer loops only and send ValveSetpoint.
  bool valve_electronics = false;
  /// Serving run after run: a Status(stopped) before this run's first sample is the last run's.
  bool ignore_stops_before_start = false;
  /// FaultCommands to send, each on answering the sample of its step (a test bench's fault button).
  std::vector<std::pair<std::int64_t, io_bridge::FaultCommand>> fault_commands = {};
};

struct ControllerNodeResult {
  std::uint64_t samples = 0;             ///< samples answered
  std::uint64_t incomplete_samples = 0;  ///< samples with a sensor message missing or rejected
  /// ReferenceSource::kBus: control samples computed on the last reference for want of their own
  /// (or, before the first, not computed: the command stays at zero).
  std::uint64_t samples_without_reference = 0;
  bool plant_stopped = false;  ///< ended by the plant's Status(stopped)
  bool plant_silent = false;   ///< ended by idle_timeout_s without a sample
  std::string error;           ///< why it ended otherwise
  io_bridge::RejectionCounts rejections;
  std::vector<double> round_trip_us;  ///< with measure_round_trip: command sent -> next sensor frame
};

/// Throws ConfigError if T_s is not a whole number of steps. `profile` is not used with the bus's
/// reference and may then be null.
ControllerNodeResult RunControllerNode(io_bridge::ControllerLink& link, const ParameterSet& parameters,
                                       const profiles::AccelerationProfile* profile,
                                       const ControllerNodeOptions& options);

}  // namespace hehpa::hil
