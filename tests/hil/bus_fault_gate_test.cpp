// SPDX-License-Identifier: Apache-2.0
// The bus fault gate on its own: what each rule does to a stream of messages, only inside its window.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <thread>
#include <vector>

#include "hehpa/hil/bus_fault_gate.h"
#include "test_support.h"

namespace hehpa::hil {
namespace {

using fault_injection::BusFaultMode;
using fault_injection::BusMessage;
using io_bridge::MessageClass;

BusFaultRule Rule(BusMessage message, BusFaultMode mode, std::int64_t start, std::int64_t end, double probability = 1,
                  int burst = 1) {
  BusFaultRule r;
  r.fault.message = message;
  r.fault.mode = mode;
  r.fault.probability = probability;
  r.fault.burst = burst;
  r.start_step = start;
  r.end_step = end;
  return r;
}

// Sends messages 0, 1, 2, ... through the gate, one per step, and records what arrives ('c' marks a
// corrupted copy).
struct Stream {
  explicit Stream(std::vector<BusFaultRule> rules) : gate(std::move(rules), 7, 100'000) {}
  void Step(std::int64_t k, MessageClass kind = MessageClass::kSensors) {
    gate.BeginStep(k);
    gate.Submit(
        kind, [this, k] { arrived.push_back(std::to_string(k)); },
        [this, k] { arrived.push_back(std::to_string(k) + "c"); });
  }
  std::map<std::string, std::uint64_t> Counters() const {
    std::map<std::string, std::uint64_t> m;
    for (const auto& [k, v] : gate.counters()) m[k] = v;
    return m;
  }
  BusFaultGate gate;
  std::vector<std::string> arrived;
};

using Arrived = std::vector<std::string>;

TEST(BusFaultGateTest, DropLosesBurstsOnlyInsideTheWindow) {
  BusFaultRule drop = Rule(BusMessage::kSensors, BusFaultMode::kDrop, 2, 5);
  Stream s({drop});
  for (int k = 0; k < 7; ++k) s.Step(k);
  EXPECT_EQ(s.arrived, (Arrived{"0", "1", "5", "6"}));
  // Bursts: each drop takes the next two with it (a burst ends with the window).
  BusFaultRule burst = Rule(BusMessage::kSensors, BusFaultMode::kDrop, 0, 1000, 0.05, 3);
  Stream b({burst});
  for (int k = 0; k < 1100; ++k) b.Step(k);
  std::vector<bool> lost(1100, true);
  for (const std::string& m : b.arrived) lost[static_cast<std::size_t>(std::stoi(m))] = false;
  int run = 0, runs = 0;
  for (int k = 0; k < 1000; ++k) {
    if (lost[static_cast<std::size_t>(k)]) {
      ++run;
    } else if (run > 0) {
      EXPECT_EQ(run % 3, 0) << "a burst of " << run << " ending at " << k;
      ++runs;
      run = 0;
    }
  }
  EXPECT_GT(runs, 20);
  for (int k = 1000; k < 1100; ++k) EXPECT_FALSE(lost[static_cast<std::size_t>(k)]) << k;
}

TEST(BusFaultGateTest, RulesHitOnlyTheirMessage) {
  Stream s({Rule(BusMessage::kCommand, BusFaultMode::kDrop, 0, 10)});
  s.Step(0, MessageClass::kSensors);
  s.Step(1, MessageClass::kCommand);
  s.Step(2, MessageClass::kStatus);
  EXPECT_EQ(s.arrived, (Arrived{"0", "2"}));
}

TEST(BusFaultGateTest, DuplicateRepeatsReorderSwapsAndCorruptMarksOnlyInsideTheWindow) {
  Stream dup({Rule(BusMessage::kAll, BusFaultMode::kDuplicate, 1, 2)});
  for (int k = 0; k < 3; ++k) dup.Step(k);
  EXPECT_EQ(dup.arrived, (Arrived{"0", "1", "1", "2"}));
  Stream reorder({Rule(BusMessage::kAll, BusFaultMode::kReorder, 1, 2)});
  for (int k = 0; k < 4; ++k) reorder.Step(k);
  EXPECT_EQ(reorder.arrived, (Arrived{"0", "2", "1", "3"}));
  Stream corrupt({Rule(BusMessage::kAll, BusFaultMode::kCorrupt, 1, 3)});
  for (int k = 0; k < 4; ++k) corrupt.Step(k);
  EXPECT_EQ(corrupt.arrived, (Arrived{"0", "1c", "2c", "3"}));
  EXPECT_EQ(corrupt.Counters()["fault_corrupted"], 2u);
}

TEST(BusFaultGateTest, DelayReleasesInOrderWhenDue) {
  BusFaultRule delay = Rule(BusMessage::kAll, BusFaultMode::kDelay, 0, 1);
  delay.fault.delay_s = 20e-3;
  Stream s({delay});
  s.Step(0);
  s.Step(1);  // not delayed: overtakes message 0
  EXPECT_EQ(s.arrived, (Arrived{"1"}));
  ASSERT_TRUE(s.gate.NextDue());
  std::this_thread::sleep_until(*s.gate.NextDue());
  s.gate.Flush();
  EXPECT_EQ(s.arrived, (Arrived{"1", "0"}));
  EXPECT_FALSE(s.gate.NextDue());
}

TEST(BusFaultGateTest, ProbabilityFollowsTheSeed) {
  BusFaultRule drop = Rule(BusMessage::kAll, BusFaultMode::kDrop, 0, 10'000, 0.25);
  Stream a({drop}), b({drop});
  for (int k = 0; k < 10'000; ++k) {
    a.Step(k);
    b.Step(k);
  }
  EXPECT_EQ(a.arrived, b.arrived);
  EXPECT_NEAR(static_cast<double>(a.arrived.size()), 7500, 200);
}

TEST(BusFaultGateTest, BusOffSilencesAndDiscardsTheQueue) {
  BusFaultRule delay = Rule(BusMessage::kAll, BusFaultMode::kDelay, 0, 2);
  delay.fault.delay_s = 1;
  Stream s({delay, Rule(BusMessage::kAll, BusFaultMode::kBusOff, 2, 4)});
  for (int k = 0; k < 6; ++k) s.Step(k);
  s.gate.Flush();
  EXPECT_EQ(s.arrived, (Arrived{"4", "5"}));  // 0 and 1 were queued when the node went off the bus
  EXPECT_EQ(s.Counters()["fault_bus_off_dropped"], 4u);
  EXPECT_FALSE(s.gate.NextDue());
}

TEST(BusFaultGateTest, ErrorFramesComeAtTheirRate) {
  BusFaultRule errors = Rule(BusMessage::kAll, BusFaultMode::kErrorFrames, 10, 110);
  errors.fault.rate_hz = 2000;  // one every 5 steps of 100 us
  BusFaultGate gate({errors}, 1, 100'000);
  int total = 0;
  for (int k = 0; k < 200; ++k) {
    gate.BeginStep(k);
    total += gate.TakeErrorFramesDue();
  }
  EXPECT_EQ(total, 20);
}

}  // namespace
}  // namespace hehpa::hil
