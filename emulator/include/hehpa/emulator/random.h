// SPDX-License-Identifier: Apache-2.0
#pragma once
// Seeded randomness that gives the same numbers on every platform (the standard leaves the
// algorithms of its distributions open): streams split from one seed, 53-bit uniforms from
// mt19937_64, and Box-Muller Gaussians. The sensor noise, the fault injector, campaign sampling and
// the bus fault gate all draw through these.

#include <cmath>
#include <cstdint>
#include <random>

namespace hehpa::emulator {

/// splitmix64: the seed of stream `stream`, independent of the others.
inline std::uint64_t StreamSeed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Uniform in [0, 1) from the top 53 bits of one draw.
inline double UniformDouble(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// Standard normal from two uniforms (Box-Muller).
inline double StandardGaussian(std::mt19937_64& rng) {
  const double u1 = UniformDouble(rng);
  const double u2 = UniformDouble(rng);
  return std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

}  // namespace hehpa::emulator
