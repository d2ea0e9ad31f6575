// SPDX-License-Identifier: Apache-2.0
#pragma once
// The rig's sensors between the plant's true state and what a controller reads. Per channel, in this
// order: sampled every `period_steps` I/O steps (held in between), Gaussian noise added (seeded, one
// stream per channel), saturated to the measuring range, quantized, and reported `latency_steps`
// later. Ideal by default (the reading is the true value), so runs compare exactly.

#include <cstdint>
#include <random>
#include <vector>

#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/signals.h"

namespace hehpa::emulator {

class SensorBank {
 public:
  explicit SensorBank(const SensorParameters& parameters);
  /// The reading at step k (call once per step, k = 0, 1, 2, ...).
  PlantMeasurement Read(std::int64_t k, const PlantMeasurement& truth);
  const SensorParameters& parameters() const { return parameters_; }

 private:
  struct Channel {
    std::mt19937_64 noise;
    double held = 0;
    std::vector<double> history;  // ring of the held value over the last latency+1 steps
  };
  SensorParameters parameters_;
  std::vector<Channel> channels_;
};

}  // namespace hehpa::emulator
