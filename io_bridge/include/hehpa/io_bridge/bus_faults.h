#pragma once
// Bus faults in the transport layer, the same for CAN frames and DDS samples: a gate every message
// of the plant passes (what it sends, and the commands it receives) decides, by the fault rules of
// the current step and one seeded random stream, whether the message goes now, later, twice, after
// the next one, corrupted, or not at all. The transport supplies the two ways to send it (intact and
// corrupted: a CAN frame with a flipped payload bit, whose CRC-8 then fails; a DDS sample with a
// broken counter, which the receiver's counter check rejects) and calls Flush() to release what is
// due. CAN alone also gets error frames; bus-off silences the node both ways on either transport.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include "hehpa/emulator/random.h"
#include "hehpa/io_bridge/links.h"

namespace hehpa::bus {

enum class FaultedMessage { kSensors, kStatus, kCommand, kAll };
enum class BusFaultKind { kDrop, kDelay, kDuplicate, kReorder, kCorrupt, kErrorFrames, kBusOff };

struct BusFaultRule {
  FaultedMessage message = FaultedMessage::kAll;
  BusFaultKind kind = BusFaultKind::kDrop;
  std::int64_t start_step = 0, end_step = 0;  ///< acts at steps start <= k < end
  double probability = 1;                     ///< per message (drop, duplicate, reorder, corrupt)
  int burst = 1;                              ///< drop: messages lost in a row once a drop starts (ends with the window)
  std::int64_t delay_ns = 0, jitter_ns = 0;   ///< delay: fixed + uniform [0, jitter]
  double rate_hz = 0;                         ///< error frames
  int fault = -1;                             ///< the scenario fault it belongs to (for FaultCommand)
  std::int64_t duration_steps = 0;            ///< a bus-triggered rule's length once started (INT64_MAX: until stopped)
};

class BusFaultGate {
 public:
  using Action = std::function<void()>;
  using Clock = std::chrono::steady_clock;

  BusFaultGate(std::vector<BusFaultRule> rules, std::uint64_t seed, std::int64_t step_ns);

  /// The rules of step k apply from now on.
  void BeginStep(std::int64_t k);
  /// A FaultCommand: the rules of scenario fault `fault` start (for their duration) or stop at step k.
  void Trigger(int fault, bool start, std::int64_t k);
  /// One message: `send` delivers it intact, `send_corrupted` damaged.
  void Submit(FaultedMessage message, const Action& send, const Action& send_corrupted);
  /// Releases the delayed messages that are due (call from every send and poll of the transport).
  void Flush();
  /// When the next delayed message is due, if any (a poll waits no longer than this).
  std::optional<Clock::time_point> NextDue() const;
  /// Error frames due since the last call (the CAN transport sends them).
  int TakeErrorFramesDue();
  bool bus_off() const { return bus_off_; }
  bool active() const { return active_; }  ///< some rule acts at this step
  LinkCounters counters() const;

 private:
  struct Pending {
    Clock::time_point due;
    std::uint64_t order;
    Action action;
  };
  double Uniform() { return UniformDouble(rng_); }
  bool Applies(const BusFaultRule& rule, FaultedMessage message) const;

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
  std::optional<Action> held_[3];  // reorder: one message per kind waits for the next
  struct Counts {
    std::uint64_t dropped = 0, delayed = 0, duplicated = 0, reordered = 0, corrupted = 0, error_frames = 0,
                  bus_off_dropped = 0;
  } counts_;
};

/// A CAN controller behind a fault gate: the plant's frames pass it on the way out, the commands on
/// the way in (by the schema's ids: sensor frames, Status and Diagnostics, ValveCommand; Tick and
/// Control count as `all`). The gate must outlive it.
std::unique_ptr<CanController> WithBusFaults(std::unique_ptr<CanController> inner, BusFaultGate& gate);

}  // namespace hehpa::bus
