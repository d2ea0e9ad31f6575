// SPDX-License-Identifier: Apache-2.0
#pragma once
// Wall-clock pacing of the fixed-step runtime: each step starts at its absolute deadline on
// CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME, so lateness does not accumulate), and the
// wake-up latency and execution time of every step are counted in fixed-size histograms.

#include <cstdint>
#include <string>
#include <vector>

namespace hehpa::emulator {

struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
};
/// Nearest-rank percentiles of `samples` (sorted in place).
Percentiles ComputePercentiles(std::vector<double>& samples);

/// Durations [ns] counted in buckets: exact below 2048 ns, within 1/1024 (0.1 %) above, up to
/// 2^41 ns (36 min; longer ones count there). Its memory is fixed (256 KB), so a run of any length
/// records every step in it, and recording never allocates.
class DurationHistogram {
 public:
  DurationHistogram();
  void Add(std::int64_t ns);
  void Clear();
  std::int64_t count() const { return count_; }
  /// Nearest-rank percentiles in microseconds, each the lower end of its bucket; the max is exact.
  Percentiles PercentilesUs() const;

 private:
  static constexpr int kSubBits = 10;  // 1024 buckets per power of two
  static constexpr int kTopBit = 40;
  static std::size_t Bucket(std::int64_t ns);
  static std::int64_t LowerEnd(std::size_t bucket);
  std::vector<std::uint64_t> counts_;
  std::int64_t count_ = 0, max_ns_ = 0;
};

/// What PrepareRealtimeProcess could get: memory locked (mlockall) and SCHED_FIFO, or why not.
struct RealtimeEnvironment {
  bool memory_locked = false;
  bool fifo_scheduling = false;
  int fifo_priority = 0;
  int cpu = -1;        ///< the CPU the calling thread is pinned to, -1 if not pinned
  std::string notice;  ///< empty when both were granted
};
/// Locks the process's memory and asks for SCHED_FIFO at `priority` for the calling thread; never
/// fails, reports instead. With `cpu` >= 0 it also pins the calling thread to that CPU
/// (sched_setaffinity) and throws ConfigError if it cannot (see CheckCpuAvailable).
RealtimeEnvironment PrepareRealtimeProcess(int priority, int cpu = -1);

/// Throws ConfigError naming `option` and the CPUs this process may use unless it may run on `cpu`.
void CheckCpuAvailable(int cpu, const std::string& option);

class RealtimePacer {
 public:
  /// With `spin_ns` > 0 it sleeps until that long before each deadline and spins the rest: a precise
  /// wake-up where the timer is coarse (virtual machines), for the price of a busy CPU.
  explicit RealtimePacer(std::int64_t period_ns, std::int64_t spin_ns = 0);
  /// Step 0's deadline is 1 ms (or one period, if longer) from now.
  void Start();
  /// Sleeps until step k's deadline; returns how late the wake-up was [ns].
  std::int64_t WaitForStep(std::int64_t k);
  /// Step k's work is done; true when it finished after step k+1's deadline (an overrun).
  bool EndStep(std::int64_t k);
  /// The last WaitForStep's lateness and the last EndStep's execution time [ns] (0 before them).
  std::int64_t last_wake_latency_ns() const { return last_late_ns_; }
  std::int64_t last_execution_ns() const { return last_execution_ns_; }

  struct Statistics {
    std::int64_t steps = 0;
    std::int64_t overruns = 0;
    Percentiles wake_latency_us;
    Percentiles execution_us;
  };
  Statistics ComputeStatistics() const;

 private:
  std::int64_t period_ns_;
  std::int64_t spin_ns_;
  std::int64_t start_ns_ = 0;
  std::int64_t woke_ns_ = 0;
  std::int64_t overruns_ = 0;
  std::int64_t last_late_ns_ = 0;
  std::int64_t last_execution_ns_ = 0;
  DurationHistogram wake_latency_;
  DurationHistogram execution_;
};

}  // namespace hehpa::emulator
