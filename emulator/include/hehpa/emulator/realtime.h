// SPDX-License-Identifier: Apache-2.0
#pragma once
// Wall-clock pacing of the fixed-step runtime: each step starts at its absolute deadline on
// CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME, so lateness does not accumulate), and the
// wake-up latency and execution time of every step are recorded.

#include <cstdint>
#include <string>
#include <vector>

namespace hehpa::emulator {

struct Percentiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
};
/// Nearest-rank percentiles of `samples` (sorted in place).
Percentiles ComputePercentiles(std::vector<double>& samples);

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

  struct Statistics {
    std::int64_t steps = 0;
    std::int64_t overruns = 0;
    Percentiles wake_latency_us;
    Percentiles execution_us;
  };
  Statistics ComputeStatistics() const;
  /// Room for `steps` samples, so recording never allocates inside the loop.
  void Reserve(std::size_t steps);

 private:
  std::int64_t period_ns_;
  std::int64_t spin_ns_;
  std::int64_t start_ns_ = 0;
  std::int64_t woke_ns_ = 0;
  std::int64_t overruns_ = 0;
  std::vector<double> wake_latency_us_;
  std::vector<double> execution_us_;
};

}  // namespace hehpa::emulator
