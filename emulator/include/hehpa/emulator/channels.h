// SPDX-License-Identifier: Apache-2.0
#pragma once
// The one channel table: the plant's nine sensor channels, in the order every reader of it uses
// (sensor parameters `sensors.<name>_*`, the sensor bank, sensor faults, the bus codecs and DDS
// samples, the trace's `<name>_meas` columns), each with its unit and the PlantMeasurement field it
// fills. A bit i of a channel mask is channel i of this table.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hehpa/emulator/signals.h"

namespace hehpa::emulator {

struct SensorChannel {
  const char* name;         ///< the paper's symbol, as in parameter keys, bus signals and trace columns
  const char* unit;         ///< SI
  const char* description;  ///< what is measured (the bus schema's signal comment; a test keeps them equal)
  double PlantMeasurement::*field;
};

inline constexpr std::array<SensorChannel, 9> kSensorChannels = {{
    {"a_P", "m/s^2", "piston acceleration", &PlantMeasurement::a_P},
    {"v_P", "m/s", "piston velocity", &PlantMeasurement::v_P},
    {"x_P", "m", "piston position", &PlantMeasurement::x_P},
    {"p_B", "Pa", "brake chamber pressure", &PlantMeasurement::p_B},
    {"p_S", "Pa", "supply pressure", &PlantMeasurement::p_S},
    {"x_SV", "m", "servo spool position", &PlantMeasurement::x_SV},
    {"dx_SV", "m/s", "servo spool velocity", &PlantMeasurement::dx_SV},
    {"x_PC", "m", "pressure-control spool position", &PlantMeasurement::x_PC},
    {"dx_PC", "m/s", "pressure-control spool velocity", &PlantMeasurement::dx_PC},
}};
inline constexpr std::size_t kSensorChannelCount = kSensorChannels.size();

/// A set of channels: bit i is kSensorChannels[i].
using ChannelMask = std::uint32_t;
inline constexpr ChannelMask ChannelBit(std::size_t channel) { return ChannelMask{1} << channel; }

/// The index of the channel named `name`, or -1.
constexpr int SensorChannelIndex(std::string_view name) {
  for (std::size_t i = 0; i < kSensorChannels.size(); ++i) {
    if (name == kSensorChannels[i].name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace hehpa::emulator
