// SPDX-License-Identifier: Apache-2.0
// Virtual sensors: ideal by default, and each effect (period, noise, range, quantization, latency).
#include <gtest/gtest.h>

#include <random>

#include <cmath>

#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/emulator/sensors.h"
#include "test_support.h"

namespace hehpa {
namespace {

PlantMeasurement Truth(std::int64_t k) {
  PlantMeasurement y;
  for (std::size_t i = 0; i < kSensorChannelCount; ++i) y.*kSensorChannels[i].field = 0.001 * (k + 1) * (i + 1);
  return y;
}

constexpr std::size_t kPosition = 2;  // x_P
static_assert(std::string_view(kSensorChannels[kPosition].name) == "x_P");

TEST(SensorsTest, ReferenceSensorsReadEveryChannelExactly) {
  SensorBank bank(ReferenceSensorParameters());
  for (std::int64_t k = 0; k < 50; ++k) {
    const PlantMeasurement truth = Truth(k), reading = bank.Read(k, truth);
    for (std::size_t i = 0; i < kSensorChannelCount; ++i) {
      EXPECT_EQ(reading.*kSensorChannels[i].field, truth.*kSensorChannels[i].field) << kSensorChannels[i].name;
    }
  }
}

TEST(SensorsTest, QuantizesAndSaturates) {
  SensorParameters p = ReferenceSensorParameters();
  p.channels[kPosition].quantum = 1e-4;
  p.channels[kPosition].max = 0.01;
  SensorBank bank(p);
  for (std::int64_t k = 0; k < 10; ++k) {
    const double truth = 0.00123 * (k + 1), reading = bank.Read(k, PlantMeasurement{0, 0, truth}).x_P;
    EXPECT_NEAR(std::round(reading / 1e-4) * 1e-4, reading, 1e-15);  // a multiple of the quantum
    EXPECT_LE(std::abs(reading - std::min(truth, 0.01)), 0.5e-4 + 1e-15);
    EXPECT_LE(reading, 0.01);
  }
}

TEST(SensorsTest, NoiseHasItsStandardDeviationAndIsTheSameForTheSameSeed) {
  SensorParameters p = ReferenceSensorParameters();
  p.channels[kPosition].noise = 2e-6;
  SensorBank a(p), b(p);
  p.seed = 2;
  SensorBank c(p);
  double sum = 0, sum_sq = 0;
  bool c_differs = false;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const PlantMeasurement truth{0, 0, 0.5};
    const double e = a.Read(k, truth).x_P - 0.5;
    EXPECT_EQ(b.Read(k, truth).x_P - 0.5, e);  // same seed, same noise
    c_differs |= c.Read(k, truth).x_P - 0.5 != e;
    sum += e;
    sum_sq += e * e;
  }
  EXPECT_TRUE(c_differs);
  const double mean = sum / n, sd = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5 * 2e-6 / std::sqrt(n));  // 5 standard errors
  EXPECT_NEAR(sd, 2e-6, 0.05 * 2e-6);
}

TEST(SensorsTest, SamplePeriodHoldsAndLatencyDelays) {
  SensorParameters p = ReferenceSensorParameters();
  p.channels[kPosition].period_steps = 4;
  p.channels[0].latency_steps = 3;  // a_P
  SensorBank bank(p);
  for (std::int64_t k = 0; k < 20; ++k) {
    const PlantMeasurement reading = bank.Read(k, Truth(k));
    EXPECT_EQ(reading.x_P, Truth(k - k % 4).x_P) << k;                         // the sample of the last multiple of 4
    EXPECT_EQ(reading.a_P, Truth(std::max<std::int64_t>(0, k - 3)).a_P) << k;  // three steps late
    EXPECT_EQ(reading.v_P, Truth(k).v_P);                                      // the others untouched
  }
}

TEST(RealtimeTest, PacesStepsByTheWallClock) {
  // Sanity only (speed is a benchmark's business): 20 steps of 1 ms cannot take less than ~20 ms.
  RealtimePacer pacer(1'000'000);
  const auto start = std::chrono::steady_clock::now();
  pacer.Start();
  for (int k = 0; k < 20; ++k) {
    EXPECT_GE(pacer.WaitForStep(k), 0);
    pacer.EndStep(k);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed, 0.019);
  EXPECT_LT(elapsed, 5.0);
  const auto stats = pacer.ComputeStatistics();
  EXPECT_EQ(stats.steps, 20);
  EXPECT_LE(stats.wake_latency_us.p50, stats.wake_latency_us.max);
}

TEST(RealtimeTest, PercentilesAreNearestRank) {
  std::vector<double> samples;
  for (int i = 1000; i >= 1; --i) samples.push_back(i);
  const Percentiles p = ComputePercentiles(samples);
  EXPECT_EQ(p.p50, 500);
  EXPECT_EQ(p.p99, 990);
  EXPECT_EQ(p.p999, 999);
  EXPECT_EQ(p.max, 1000);
}

// The pacer's histogram: exact below 2048 ns, within 1/1024 above, nearest rank as ComputePercentiles.
TEST(RealtimeTest, DurationHistogramPercentilesAreNearestRankWithinATenthOfAPercent) {
  std::mt19937_64 rng(3);
  std::lognormal_distribution<double> latency(std::log(3000.0), 1.0);
  for (const bool small : {true, false}) {
    DurationHistogram histogram;
    std::vector<double> samples_us;
    for (int i = 0; i < 100'000; ++i) {
      const auto ns = small ? static_cast<std::int64_t>(rng() % 2048) : static_cast<std::int64_t>(latency(rng));
      histogram.Add(ns);
      samples_us.push_back(static_cast<double>(ns) / 1e3);
    }
    const Percentiles exact = ComputePercentiles(samples_us);
    const Percentiles binned = histogram.PercentilesUs();
    EXPECT_EQ(histogram.count(), 100'000);
    EXPECT_EQ(binned.max, exact.max);
    for (const auto& [b, e] : {std::pair{binned.p50, exact.p50}, {binned.p99, exact.p99}, {binned.p999, exact.p999}}) {
      if (small) {
        EXPECT_EQ(b, e);
      } else {
        EXPECT_LE(b, e);
        EXPECT_GE(b, e * (1 - 1.0 / 1024) - 1e-9);
      }
    }
  }
  DurationHistogram huge;
  huge.Add(std::int64_t{1} << 50);  // past the top: counted in the last bucket, max exact
  huge.Add(-5);                     // never negative: counted as 0
  EXPECT_EQ(huge.count(), 2);
  EXPECT_EQ(huge.PercentilesUs().max, static_cast<double>(std::int64_t{1} << 50) / 1e3);
  EXPECT_EQ(huge.PercentilesUs().p50, 0.0);
}

}  // namespace
}  // namespace hehpa
