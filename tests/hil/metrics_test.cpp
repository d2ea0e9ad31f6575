// SPDX-License-Identifier: Apache-2.0
// The streaming metrics against the figures of the whole series, evaluated directly: settling with a
// band known only at the end, settling and recovery in a window, and their memory.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include "hehpa/hil/metrics.h"

namespace hehpa::hil {
namespace {

// The definition: the time from `from` until |e| stays within `band` over the samples in
// [from, until); 0 if it never leaves; nullopt if the last sample looked at is outside (or none is).
std::optional<double> Direct(const std::vector<double>& t, const std::vector<double>& e, double band, double from,
                             double until) {
  std::optional<std::size_t> last_outside, last_in_window;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < from || t[k] >= until) continue;
    last_in_window = k;
    if (!(std::abs(e[k]) <= band)) last_outside = k;
  }
  if (!last_in_window) return std::nullopt;
  if (!last_outside) return 0.0;
  if (*last_outside == *last_in_window) return std::nullopt;
  return t[*last_outside + 1] - from;
}

// Errors of the shapes runs have: a decaying transient, a periodic residue, noise, NaN, steps.
std::vector<double> Series(int shape, std::size_t n, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0, 1);
  std::vector<double> e(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double x = static_cast<double>(k);
    switch (shape) {
      case 0: e[k] = 10 * std::exp(-x / 50) + 0.01 * noise(rng); break;
      case 1: e[k] = std::sin(x / 7) * (1 + 0.1 * noise(rng)); break;
      case 2: e[k] = noise(rng); break;
      case 3: e[k] = k % 97 == 13 ? std::numeric_limits<double>::quiet_NaN() : noise(rng); break;
      default: e[k] = k < n / 2 ? 5.0 : (k == n - 1 ? 6.0 : 0.5); break;
    }
  }
  return e;
}

TEST(MetricsTest, SettlingForABandKnownOnlyAtTheEndIsTheWholeSeriesFigure) {
  std::mt19937_64 rng(7);
  for (int shape = 0; shape < 5; ++shape) {
    for (const std::size_t n : {std::size_t{1}, std::size_t{2}, std::size_t{50}, std::size_t{3000}}) {
      const std::vector<double> e = Series(shape, n, rng);
      std::vector<double> t(n);
      for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) * 1e-4;
      const double until = shape == 2 ? t[n / 2] : std::numeric_limits<double>::infinity();
      SettlingRecords records(until, n);
      for (std::size_t k = 0; k < n; ++k) records.Add(t[k], e[k]);
      for (const double band : {0.0, 1e-3, 0.05, 0.3, 0.99, 1.5, 4.0, 5.0, 5.5, 20.0}) {
        EXPECT_EQ(records.TimeToStayWithin(band), Direct(t, e, band, 0.0, until))
            << "shape " << shape << " n " << n << " band " << band;
        SettlingInWindow window(2e-3, until, band);
        for (std::size_t k = 0; k < n; ++k) window.Add(t[k], e[k]);
        EXPECT_EQ(window.Result(), Direct(t, e, band, 2e-3, until)) << "shape " << shape << " n " << n;
      }
    }
  }
}

TEST(MetricsTest, SettlingRecordsStayFewForPeriodicErrorsAndBoundedForAnyError) {
  // A periodic error keeps about one period of records; a monotone decay would keep every sample,
  // so past the capacity the oldest go, and the answer is then a bound that errs long, never short.
  SettlingRecords periodic(std::numeric_limits<double>::infinity(), SettlingRecords::kMaxCapacity);
  for (int k = 0; k < 1'000'000; ++k) periodic.Add(k * 1e-4, std::sin(k * 2 * M_PI / 1000.0));
  EXPECT_LE(periodic.size(), 1001u);
  SettlingRecords decaying(std::numeric_limits<double>::infinity(), 1024);
  std::vector<double> t, e;
  for (int k = 0; k < 5000; ++k) {
    t.push_back(k * 1e-4);
    e.push_back(std::exp(-k / 1000.0));
    decaying.Add(t.back(), e.back());
  }
  EXPECT_EQ(decaying.size(), 1024u);
  for (const double band : {0.01, 0.05, 0.5}) {
    const std::optional<double> exact = Direct(t, e, band, 0.0, 1e9);
    const std::optional<double> bounded = decaying.TimeToStayWithin(band);
    ASSERT_TRUE(exact && bounded);
    EXPECT_GE(*bounded, *exact) << band;
    if (band == 0.01) {
      EXPECT_EQ(*bounded, *exact);  // its last sample outside is still kept
    }
  }
}

TEST(MetricsTest, ErrorStatsSkipNanAndSumInOrder) {
  ErrorAccumulator a;
  double sum = 0;
  for (const double e : {3.0, std::numeric_limits<double>::quiet_NaN(), -4.0, 0.5}) {
    a.Add(e);
    if (!std::isnan(e)) sum += e * e;
  }
  const ErrorStats s = a.Stats();
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.max_abs, 4.0);
  EXPECT_EQ(s.rms, std::sqrt(sum / 3));
  EXPECT_EQ(ErrorAccumulator().Stats().count, 0u);
}

}  // namespace
}  // namespace hehpa::hil
