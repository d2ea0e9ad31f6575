// SPDX-License-Identifier: Apache-2.0
#pragma once
// The bus contract as IDL for DDS (io_bridge/hehpa.idl = GenerateIdl(BusSchema::Builtin()), printed
// by `hehpa-emu idl`; idlc compiles it to the C types the DDS transport uses). One struct per
// message, the Sensors* messages merged into one Sensors_ sample and the Reference* ones into one
// Reference_, each also carrying the step (DDS keeps no order between topics). Physical signals
// (scaled, or with a unit) are doubles holding the value the CAN signal would carry (its resolution
// and range), so a controller sees the same numbers on either transport. Integer signals keep the
// narrowest IDL integer of their width; one-bit flags are booleans. The CAN E2E header becomes a
// 32-bit `counter` (DDS checks integrity itself; the counter keeps the repeated check). Module
// hehpa::msg::dds_ and names ending in '_' are what rmw_cyclonedds expects.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::io_bridge {

std::string GenerateIdl(const BusSchema& schema);

/// The same structs as ROS 2 message files (io_bridge/ros2/hehpa/msg/<Name>.msg) for a ROS package
/// named `hehpa`, so ROS 2 tools can decode the topics: the same fields, names and order as the IDL.
std::vector<std::pair<std::string, std::string>> GenerateRos2Messages(const BusSchema& schema);

/// A CAN signal's field name on DDS and in ROS 2: the name in lower case (`a_P` is `a_p`), because
/// ROS 2 allows no capitals in field names and a ROS 2 node's type must match the IDL's member for
/// member. The trace columns and the DBC keep the paper's symbols.
std::string DdsFieldName(std::string_view signal_name);

/// The DDS struct name of a schema message ("Sensors_" for every Sensors* message, "Reference_" for
/// every Reference* one).
std::string IdlStructName(const MessageSpec& message);

/// True for a signal that is a physical quantity (carried as an IDL double).
bool IsPhysicalSignal(const SignalSpec& signal);

}  // namespace hehpa::io_bridge
