// SPDX-License-Identifier: Apache-2.0
#pragma once
// A scenario's bus faults as the transport's MessageGate: the rules of the current step and one
// seeded random stream decide each message's fate, the same for CAN frames and DDS samples. Error
// frames (CAN only) come at their rate; bus-off silences the node both ways and loses what was
// queued.

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "hehpa/fault_injection/scenario.h"
#include "hehpa/io_bridge/links.h"
#include "hehpa/io_bridge/message_gate.h"

namespace hehpa::hil {

/// One bus fault of a scenario, placed in steps.
struct BusFaultRule {
  fault_injection::BusFault fault;
  std::int64_t start_step = 0, end_step = 0;  ///< acts at steps start <= k < end
  int scenario_fault = -1;                    ///< index of the scenario's fault (for FaultCommand)
  std::int64_t duration_steps = 0;  ///< a bus-triggered rule's length once started (kNeverStep: until stopped)
};

/// The bus faults of `scenario` as rules (bus-triggered ones wait, inactive, for their command).
std::vector<BusFaultRule> BusFaultRules(const fault_injection::FaultScenario& scenario, std::int64_t step_ns);

class BusFaultGate final : public io_bridge::MessageGate {
 public:
  BusFaultGate(std::vector<BusFaultRule> rules, std::uint64_t seed, std::int64_t step_ns);

  /// The rules of step k apply from now on.
  void BeginStep(std::int64_t k);
  /// A FaultCommand: the rules of scenario fault `fault` start (for their duration) or stop at step k.
  void Trigger(int fault, bool start, std::int64_t k);

  void Submit(io_bridge::MessageClass message, const Action& send, const Action& send_corrupted) override;
  void Flush() override;
  std::optional<Clock::time_point> NextDue() const override;
  int TakeErrorFramesDue() override;

  bool bus_off() const { return bus_off_; }
  bool active() const { return active_; }  ///< some rule acts at this step
  io_bridge::LinkCounters counters() const;

 private:
  struct Pending {
    Clock::time_point due;
    std::uint64_t order;
    Action action;
  };
  bool Applies(const BusFaultRule& rule, io_bridge::MessageClass message) const;

  std::vector<BusFaultRule> rules_;
  std::vector<int> burst_left_;
  std::vector<std::int64_t> error_frames_sent_;
  std::int64_t step_ns_;
  std::int64_t step_ = 0;
  std::mt19937_64 rng_;
  bool bus_off_ = false, active_ = false;
  int error_frames_due_ = 0;
  std::deque<Pending> pending_;  // sorted by (due, order)
  std::uint64_t order_ = 0;
  std::optional<Action> held_[3];  // reorder: one message per class (sensors, status, command) waits for the next
  struct Counts {
    std::uint64_t dropped = 0, delayed = 0, duplicated = 0, reordered = 0, corrupted = 0, error_frames = 0,
                  bus_off_dropped = 0;
  } counts_;
};

}  // namespace hehpa::hil
