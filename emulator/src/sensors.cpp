// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/sensors.h"

#include <algorithm>
#include <cmath>

#include "hehpa/emulator/random.h"

namespace hehpa::emulator {

SensorBank::SensorBank(const SensorParameters& parameters) : parameters_(parameters) {
  channels_.resize(kSensorChannelCount);
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    channels_[i].noise.seed(StreamSeed(static_cast<std::uint64_t>(parameters.seed), i));
    channels_[i].history.reserve(static_cast<std::size_t>(parameters.channels[i].latency_steps) + 1);
  }
}

PlantMeasurement SensorBank::Read(std::int64_t k, const PlantMeasurement& truth) {
  PlantMeasurement reading = truth;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const SensorChannelParameters& p = parameters_.channels[i];
    Channel& c = channels_[i];
    // Every step and no latency is the common case: it needs none of the 64-bit divisions (about 40
    // cycles each, three per channel, on the hot path).
    if (p.period_steps == 1 || k % p.period_steps == 0) {
      double value = truth.*kSensorChannels[i].field;
      if (p.noise > 0) value += p.noise * StandardGaussian(c.noise);
      value = std::clamp(value, p.min, p.max);
      if (p.quantum > 0) value = std::round(value / p.quantum) * p.quantum;
      c.held = value;
    }
    if (p.latency_steps == 0) {
      reading.*kSensorChannels[i].field = c.held;
      continue;
    }
    const auto depth = static_cast<std::size_t>(p.latency_steps) + 1;
    if (c.history.size() != depth) c.history.assign(depth, c.held);  // (re)filled with the current reading
    c.history[static_cast<std::size_t>(k) % depth] = c.held;
    // The reading latency_steps ago is the slot the next step will overwrite.
    reading.*kSensorChannels[i].field = c.history[static_cast<std::size_t>(k + 1) % depth];
  }
  return reading;
}

}  // namespace hehpa::emulator
