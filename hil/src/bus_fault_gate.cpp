// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/bus_fault_gate.h"

#include <algorithm>
#include <cmath>

#include "hehpa/emulator/random.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/fault_injection/injector.h"

namespace hehpa::hil {

using fault_injection::BusFaultMode;
using fault_injection::BusMessage;
using io_bridge::MessageClass;

std::vector<BusFaultRule> BusFaultRules(const fault_injection::FaultScenario& scenario, std::int64_t step_ns) {
  std::vector<BusFaultRule> rules;
  for (const fault_injection::Fault& f : scenario.faults) {
    const auto* b = std::get_if<fault_injection::BusFault>(&f.what);
    if (b == nullptr) continue;
    const fault_injection::StepWindow w = fault_injection::ToSteps(f, step_ns);
    BusFaultRule r;
    r.fault = *b;
    r.scenario_fault = static_cast<int>(&f - scenario.faults.data());
    if (f.bus_trigger) {  // waits for its FaultCommand
      r.duration_steps = w.end == emulator::kNeverStep ? w.end : w.end - w.start;
    }
    r.start_step = f.bus_trigger ? emulator::kNeverStep : w.start;
    r.end_step = f.bus_trigger ? emulator::kNeverStep : w.end;
    rules.push_back(r);
  }
  return rules;
}

BusFaultGate::BusFaultGate(std::vector<BusFaultRule> rules, std::uint64_t seed, std::int64_t step_ns)
    : rules_(std::move(rules)),
      burst_left_(rules_.size(), 0),
      error_frames_sent_(rules_.size(), 0),
      step_ns_(step_ns),
      rng_(seed) {}

bool BusFaultGate::Applies(const BusFaultRule& rule, MessageClass message) const {
  if (!(step_ >= rule.start_step && step_ < rule.end_step)) return false;
  switch (rule.fault.message) {
    case BusMessage::kAll: return true;
    case BusMessage::kSensors: return message == MessageClass::kSensors;
    case BusMessage::kStatus: return message == MessageClass::kStatus;
    case BusMessage::kCommand: return message == MessageClass::kCommand;
  }
  return false;
}

void BusFaultGate::BeginStep(std::int64_t k) {
  step_ = k;
  bus_off_ = false;
  active_ = false;
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    const BusFaultRule& rule = rules_[i];
    if (!(k >= rule.start_step && k < rule.end_step)) continue;
    active_ = true;
    if (rule.fault.mode == BusFaultMode::kBusOff) bus_off_ = true;
    if (rule.fault.mode == BusFaultMode::kErrorFrames) {
      // As many as the rate gives by the end of this step, counted from the window's start.
      const double elapsed_s = emulator::TimeOfStep(k - rule.start_step + 1, step_ns_);
      const auto target = static_cast<std::int64_t>(std::floor(rule.fault.rate_hz * elapsed_s + 1e-9));
      error_frames_due_ += static_cast<int>(target - error_frames_sent_[i]);
      error_frames_sent_[i] = target;
    }
  }
  if (bus_off_) {
    // Off the bus: what waited to be sent is lost with the node's queues.
    counts_.bus_off_dropped += pending_.size();
    pending_.clear();
    for (auto& held : held_) held.reset();
  }
}

void BusFaultGate::Trigger(int fault, bool start, std::int64_t k) {
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    BusFaultRule& rule = rules_[i];
    if (rule.scenario_fault != fault) continue;
    if (start) {
      rule.start_step = k;
      rule.end_step = rule.duration_steps == emulator::kNeverStep ? emulator::kNeverStep : k + rule.duration_steps;
      error_frames_sent_[i] = 0;
    } else {
      rule.end_step = std::min(rule.end_step, std::max(k, rule.start_step));
    }
  }
}

void BusFaultGate::Submit(MessageClass message, const Action& send, const Action& send_corrupted) {
  Flush();
  if (bus_off_) {
    ++counts_.bus_off_dropped;
    return;
  }
  bool corrupt = false, duplicate = false, reorder = false;
  std::int64_t delay_ns = 0;
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    const BusFaultRule& rule = rules_[i];
    if (!Applies(rule, message)) continue;
    switch (rule.fault.mode) {
      case BusFaultMode::kDrop:
        if (burst_left_[i] > 0 || emulator::UniformDouble(rng_) < rule.fault.probability) {
          burst_left_[i] = burst_left_[i] > 0 ? burst_left_[i] - 1 : rule.fault.burst - 1;
          ++counts_.dropped;
          return;
        }
        break;
      case BusFaultMode::kDelay:
        delay_ns += std::llround(rule.fault.delay_s * 1e9) +
                    static_cast<std::int64_t>(emulator::UniformDouble(rng_) *
                                              static_cast<double>(std::llround(rule.fault.jitter_s * 1e9)));
        break;
      case BusFaultMode::kDuplicate: duplicate |= emulator::UniformDouble(rng_) < rule.fault.probability; break;
      case BusFaultMode::kReorder: reorder |= emulator::UniformDouble(rng_) < rule.fault.probability; break;
      case BusFaultMode::kCorrupt: corrupt |= emulator::UniformDouble(rng_) < rule.fault.probability; break;
      case BusFaultMode::kErrorFrames:
      case BusFaultMode::kBusOff: break;
    }
  }
  const Action& action = corrupt ? send_corrupted : send;
  counts_.corrupted += corrupt;
  // Tick, Control and FaultCommand wait in the status slot.
  const std::size_t kind = message == MessageClass::kSensors ? 0 : message == MessageClass::kCommand ? 2 : 1;
  const auto later = [&](const Action& a, Clock::time_point due) {
    const Pending p{due, order_++, a};
    pending_.insert(std::upper_bound(pending_.begin(), pending_.end(), p,
                                     [](const Pending& x, const Pending& y) {
                                       return x.due < y.due || (x.due == y.due && x.order < y.order);
                                     }),
                    p);
  };
  const auto deliver = [&](const Action& a) {
    const auto due = Clock::now() + std::chrono::nanoseconds(delay_ns);
    const int copies = duplicate ? 2 : 1;  // a duplicate is the same bytes again: a repeated counter
    for (int c = 0; c < copies; ++c) {
      if (delay_ns > 0) {
        later(a, due);
      } else {
        a();
      }
    }
    counts_.delayed += delay_ns > 0;
    counts_.duplicated += duplicate;
  };
  if (reorder && !held_[kind]) {
    held_[kind] = action;  // goes out after the next message of its kind
    ++counts_.reordered;
    return;
  }
  deliver(action);
  if (held_[kind]) {
    const Action late = *held_[kind];
    held_[kind].reset();
    duplicate = false;
    deliver(late);
  }
}

void BusFaultGate::Flush() {
  const auto now = Clock::now();
  while (!pending_.empty() && pending_.front().due <= now) {
    const Action action = std::move(pending_.front().action);
    pending_.pop_front();
    action();
  }
}

std::optional<io_bridge::MessageGate::Clock::time_point> BusFaultGate::NextDue() const {
  if (pending_.empty()) return std::nullopt;
  return pending_.front().due;
}

int BusFaultGate::TakeErrorFramesDue() {
  const int n = error_frames_due_;
  error_frames_due_ = 0;
  counts_.error_frames += static_cast<std::uint64_t>(n);
  return n;
}

io_bridge::LinkCounters BusFaultGate::counters() const {
  return {{"fault_dropped", counts_.dropped},
          {"fault_delayed", counts_.delayed},
          {"fault_duplicated", counts_.duplicated},
          {"fault_reordered", counts_.reordered},
          {"fault_corrupted", counts_.corrupted},
          {"fault_error_frames", counts_.error_frames},
          {"fault_bus_off_dropped", counts_.bus_off_dropped}};
}

}  // namespace hehpa::hil
