// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/realtime.h"

#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

#include "hehpa/emulator/errors.h"

namespace hehpa::emulator {
namespace {

constexpr std::int64_t kLeadInNs = 1'000'000;

std::int64_t MonotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

double Rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const auto index = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::min(index == 0 ? 0 : index - 1, sorted.size() - 1)];
}

}  // namespace

Percentiles ComputePercentiles(std::vector<double>& samples) {
  std::sort(samples.begin(), samples.end());
  return {Rank(samples, 0.5), Rank(samples, 0.99), Rank(samples, 0.999), samples.empty() ? 0.0 : samples.back()};
}

void CheckCpuAvailable(int cpu, const std::string& option) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    throw ConfigError(option + " " + std::to_string(cpu) + ": sched_getaffinity: " + std::strerror(errno));
  }
  if (cpu >= 0 && cpu < CPU_SETSIZE && CPU_ISSET(cpu, &allowed)) return;
  std::string cpus;
  for (int i = 0; i < CPU_SETSIZE; ++i) {
    if (CPU_ISSET(i, &allowed)) cpus += (cpus.empty() ? "" : " ") + std::to_string(i);
  }
  throw ConfigError(option + " " + std::to_string(cpu) + ": not a CPU this process may run on (allowed: " + cpus + ")");
}

RealtimeEnvironment PrepareRealtimeProcess(int priority, int cpu) {
  RealtimeEnvironment env;
  if (cpu >= 0) {
    CheckCpuAvailable(cpu, "--cpu");
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    // pid 0: the calling thread only, so the trace writer and the bus threads stay free to move.
    if (sched_setaffinity(0, sizeof one, &one) != 0) {
      throw ConfigError("--cpu " + std::to_string(cpu) + ": sched_setaffinity: " + std::strerror(errno));
    }
    env.cpu = cpu;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    env.memory_locked = true;
  } else {
    env.notice += std::string("mlockall: ") + std::strerror(errno) + " (page faults may delay steps); ";
  }
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
    env.fifo_scheduling = true;
    env.fifo_priority = priority;
  } else {
    env.notice += std::string("SCHED_FIFO: ") + std::strerror(errno) +
                  " (running at normal priority; grant CAP_SYS_NICE or an rtprio limit for better latency)";
  }
  return env;
}

RealtimePacer::RealtimePacer(std::int64_t period_ns, std::int64_t spin_ns) : period_ns_(period_ns), spin_ns_(spin_ns) {}

void RealtimePacer::Reserve(std::size_t steps) {
  wake_latency_us_.reserve(steps);
  execution_us_.reserve(steps);
}

void RealtimePacer::Start() {
  // A lead-in before step 0, so the first deadline is not lost to start-up: a few paced sleeps warm
  // the timer path (the first clock_nanosleep of a process wakes tens of microseconds late).
  const std::int64_t warm_up_start = MonotonicNs();
  for (int i = 1; i <= 10; ++i) {
    const std::int64_t at_ns = warm_up_start + i * (kLeadInNs / 20);
    const timespec at{static_cast<time_t>(at_ns / 1'000'000'000), static_cast<long>(at_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
    }
  }
  start_ns_ = MonotonicNs() + std::max<std::int64_t>(period_ns_, kLeadInNs / 2);
  wake_latency_us_.clear();  // keeps the reserved capacity
  execution_us_.clear();
  overruns_ = 0;
}

std::int64_t RealtimePacer::WaitForStep(std::int64_t k) {
  const std::int64_t deadline = start_ns_ + k * period_ns_;
  const std::int64_t sleep_until = deadline - spin_ns_;
  const timespec at{static_cast<time_t>(sleep_until / 1'000'000'000), static_cast<long>(sleep_until % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr) == EINTR) {
  }
  woke_ns_ = MonotonicNs();
  while (woke_ns_ < deadline) woke_ns_ = MonotonicNs();  // the spin (none when spin_ns is 0)
  const std::int64_t late = woke_ns_ - deadline;
  wake_latency_us_.push_back(static_cast<double>(late) / 1e3);
  return late;
}

bool RealtimePacer::EndStep(std::int64_t k) {
  const std::int64_t done = MonotonicNs();
  execution_us_.push_back(static_cast<double>(done - woke_ns_) / 1e3);
  const bool overrun = done > start_ns_ + (k + 1) * period_ns_;
  if (overrun) ++overruns_;
  return overrun;
}

RealtimePacer::Statistics RealtimePacer::ComputeStatistics() const {
  Statistics s;
  s.steps = static_cast<std::int64_t>(execution_us_.size());
  s.overruns = overruns_;
  std::vector<double> wake = wake_latency_us_, execution = execution_us_;
  s.wake_latency_us = ComputePercentiles(wake);
  s.execution_us = ComputePercentiles(execution);
  return s;
}

}  // namespace hehpa::emulator
