// SPDX-License-Identifier: Apache-2.0
#pragma once
// What a program needs to know about the DDS transport without linking Cyclone DDS: its options, its
// names, and where the transport is registered. hehpa-emu is a static executable without DDS (Cyclone
// ships as shared libraries only, and loading them triples the start-up time of a short run); its
// twin hehpa-emu-dds, and hehpa-ctrl, link the transport (hehpa_io_bridge_dds, dds_links.h) and
// register it, and hehpa-emu hands a --dds run to hehpa-emu-dds.

#include <cstdint>
#include <memory>
#include <string>

#include "hehpa/io_bridge/links.h"

namespace hehpa::io_bridge {

/// The shipped Cyclone configuration for loopback only (io_bridge/dds/cyclonedds-loopback.xml).
const std::string& LoopbackDdsConfig();

struct DdsOptions {
  std::uint32_t domain_id = 0;
  /// Cyclone XML configuration. Empty: Cyclone's own (CYCLONEDDS_URI, or its defaults, which use the
  /// network: only for benches).
  std::string config = LoopbackDdsConfig();
  std::string config_source = "built-in loopback configuration";  ///< for messages and summaries
  bool ros2_names = false;                                        ///< topics under rt/, types hehpa::msg::dds_::<Name>_
  double lease_s = 1.0;  ///< the liveliness lease the plant requests of the controller (and back)
  /// The command is ValveSetpoint_ (spool setpoints, valves with their own electronics) instead of
  /// ValveCommand_ (voltages), with the same QoS; both ends must agree (a mismatch never matches).
  bool valve_electronics = false;
};

/// The DDS topic and type name of an IDL struct ("Sensors_").
std::string DdsTopicName(const std::string& struct_name, bool ros2_names);
std::string DdsTypeName(const std::string& struct_name, bool ros2_names);

struct DdsTransport {
  std::unique_ptr<PlantLink> (*make_plant_link)(const DdsOptions&, RunMode, double command_deadline_s) = nullptr;
  std::unique_ptr<ControllerLink> (*make_controller_link)(const DdsOptions&, std::int64_t step_ns) = nullptr;
  bool available() const { return make_plant_link != nullptr && make_controller_link != nullptr; }
};

/// Empty unless the program linked and registered the DDS transport (RegisterDdsTransport).
DdsTransport& RegisteredDdsTransport();

}  // namespace hehpa::io_bridge
