// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/realtime.h"

#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <bit>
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

DurationHistogram::DurationHistogram() : counts_(Bucket(std::int64_t{1} << (kTopBit + 1)) + 1) {}

std::size_t DurationHistogram::Bucket(std::int64_t ns) {
  constexpr std::int64_t kExact = std::int64_t{2} << kSubBits;  // 2048: one bucket per nanosecond
  ns = std::clamp<std::int64_t>(ns, 0, (std::int64_t{1} << (kTopBit + 1)) - 1);
  if (ns < kExact) return static_cast<std::size_t>(ns);
  const int top = static_cast<int>(std::bit_width(static_cast<std::uint64_t>(ns))) - 1;  // >= kSubBits + 1
  const int shift = top - kSubBits;
  return static_cast<std::size_t>(kExact + (top - kSubBits - 1) * (std::int64_t{1} << kSubBits) +
                                  ((ns >> shift) - (std::int64_t{1} << kSubBits)));
}

std::int64_t DurationHistogram::LowerEnd(std::size_t bucket) {
  constexpr std::int64_t kExact = std::int64_t{2} << kSubBits;
  const auto b = static_cast<std::int64_t>(bucket);
  if (b < kExact) return b;
  const std::int64_t octave = (b - kExact) >> kSubBits;  // 0: [2048, 4096)
  const std::int64_t sub = (b - kExact) & ((std::int64_t{1} << kSubBits) - 1);
  return ((std::int64_t{1} << kSubBits) + sub) << (octave + 1);
}

void DurationHistogram::Add(std::int64_t ns) {
  ++counts_[Bucket(ns)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

void DurationHistogram::Clear() {
  std::fill(counts_.begin(), counts_.end(), 0);
  count_ = 0;
  max_ns_ = 0;
}

Percentiles DurationHistogram::PercentilesUs() const {
  if (count_ == 0) return {};
  // The value of nearest rank ceil(q n) (1-based), as Rank does over the sorted samples.
  const auto at_rank = [&](double q) {
    const auto rank = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(q * static_cast<double>(count_))));
    std::int64_t seen = 0;
    for (std::size_t b = 0; b < counts_.size(); ++b) {
      seen += static_cast<std::int64_t>(counts_[b]);
      if (seen >= rank) return static_cast<double>(std::min(LowerEnd(b), max_ns_)) / 1e3;
    }
    return static_cast<double>(max_ns_) / 1e3;
  };
  return {at_rank(0.5), at_rank(0.99), at_rank(0.999), static_cast<double>(max_ns_) / 1e3};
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
  wake_latency_.Clear();
  execution_.Clear();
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
  wake_latency_.Add(late);
  last_late_ns_ = late;
  return late;
}

bool RealtimePacer::EndStep(std::int64_t k) {
  const std::int64_t done = MonotonicNs();
  last_execution_ns_ = done - woke_ns_;
  execution_.Add(last_execution_ns_);
  const bool overrun = done > start_ns_ + (k + 1) * period_ns_;
  if (overrun) ++overruns_;
  return overrun;
}

RealtimePacer::Statistics RealtimePacer::ComputeStatistics() const {
  Statistics s;
  s.steps = execution_.count();
  s.overruns = overruns_;
  s.wake_latency_us = wake_latency_.PercentilesUs();
  s.execution_us = execution_.PercentilesUs();
  return s;
}

}  // namespace hehpa::emulator
