// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/dds_options.h"

#include <cctype>

namespace hehpa::io_bridge {
namespace embedded {
std::string_view LoopbackDdsConfigXml();  // generated from io_bridge/dds/cyclonedds-loopback.xml
}

const std::string& LoopbackDdsConfig() {
  static const std::string config(embedded::LoopbackDdsConfigXml());
  return config;
}

std::string DdsTopicName(const std::string& struct_name, bool ros2_names) {
  // "ValveCommand_" -> "valve_command"
  std::string topic;
  for (std::size_t i = 0; i + 1 < struct_name.size(); ++i) {
    const auto c = static_cast<unsigned char>(struct_name[i]);
    if (std::isupper(c) && i > 0) topic += '_';
    topic += static_cast<char>(std::tolower(c));
  }
  return (ros2_names ? "rt/hehpa/" : "hehpa/") + topic;
}

std::string DdsTypeName(const std::string& struct_name, bool ros2_names) {
  return ros2_names ? "hehpa::msg::dds_::" + struct_name : "hehpa::" + struct_name.substr(0, struct_name.size() - 1);
}

DdsTransport& RegisteredDdsTransport() {
  static DdsTransport transport;
  return transport;
}

}  // namespace hehpa::io_bridge
