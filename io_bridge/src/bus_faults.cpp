#include "hehpa/io_bridge/bus_faults.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::bus {

BusFaultGate::BusFaultGate(std::vector<BusFaultRule> rules, std::uint64_t seed, std::int64_t step_ns)
    : rules_(std::move(rules)),
      burst_left_(rules_.size(), 0),
      error_frames_sent_(rules_.size(), 0),
      step_ns_(step_ns),
      rng_(seed) {}

bool BusFaultGate::Applies(const BusFaultRule& rule, FaultedMessage message) const {
  return step_ >= rule.start_step && step_ < rule.end_step &&
         (rule.message == FaultedMessage::kAll || rule.message == message);
}

void BusFaultGate::BeginStep(std::int64_t k) {
  step_ = k;
  bus_off_ = false;
  active_ = false;
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    const BusFaultRule& rule = rules_[i];
    if (!(k >= rule.start_step && k < rule.end_step)) continue;
    active_ = true;
    if (rule.kind == BusFaultKind::kBusOff) bus_off_ = true;
    if (rule.kind == BusFaultKind::kErrorFrames) {
      // As many as the rate gives by the end of this step, counted from the window's start.
      const double elapsed_s = static_cast<double>(k - rule.start_step + 1) * static_cast<double>(step_ns_) * 1e-9;
      const auto target = static_cast<std::int64_t>(std::floor(rule.rate_hz * elapsed_s + 1e-9));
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
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  for (std::size_t i = 0; i < rules_.size(); ++i) {
    BusFaultRule& rule = rules_[i];
    if (rule.fault != fault) continue;
    if (start) {
      rule.start_step = k;
      rule.end_step = rule.duration_steps == kNever ? kNever : k + rule.duration_steps;
      error_frames_sent_[i] = 0;
    } else {
      rule.end_step = std::min(rule.end_step, std::max(k, rule.start_step));
    }
  }
}

void BusFaultGate::Submit(FaultedMessage message, const Action& send, const Action& send_corrupted) {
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
    switch (rule.kind) {
      case BusFaultKind::kDrop:
        if (burst_left_[i] > 0 || Uniform() < rule.probability) {
          burst_left_[i] = burst_left_[i] > 0 ? burst_left_[i] - 1 : rule.burst - 1;
          ++counts_.dropped;
          return;
        }
        break;
      case BusFaultKind::kDelay:
        delay_ns += rule.delay_ns + static_cast<std::int64_t>(Uniform() * static_cast<double>(rule.jitter_ns));
        break;
      case BusFaultKind::kDuplicate: duplicate |= Uniform() < rule.probability; break;
      case BusFaultKind::kReorder: reorder |= Uniform() < rule.probability; break;
      case BusFaultKind::kCorrupt: corrupt |= Uniform() < rule.probability; break;
      case BusFaultKind::kErrorFrames:
      case BusFaultKind::kBusOff: break;
    }
  }
  const Action& action = corrupt ? send_corrupted : send;
  counts_.corrupted += corrupt;
  const auto kind = static_cast<std::size_t>(message == FaultedMessage::kAll ? FaultedMessage::kStatus : message);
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

std::optional<BusFaultGate::Clock::time_point> BusFaultGate::NextDue() const {
  if (pending_.empty()) return std::nullopt;
  return pending_.front().due;
}

int BusFaultGate::TakeErrorFramesDue() {
  const int n = error_frames_due_;
  error_frames_due_ = 0;
  counts_.error_frames += static_cast<std::uint64_t>(n);
  return n;
}

LinkCounters BusFaultGate::counters() const {
  return {{"fault_dropped", counts_.dropped},       {"fault_delayed", counts_.delayed},
          {"fault_duplicated", counts_.duplicated}, {"fault_reordered", counts_.reordered},
          {"fault_corrupted", counts_.corrupted},   {"fault_error_frames", counts_.error_frames},
          {"fault_bus_off_dropped", counts_.bus_off_dropped}};
}

namespace {

// Which kind of message a frame id is, by the schema.
FaultedMessage KindOfFrame(std::uint32_t id) {
  static const std::map<std::uint32_t, FaultedMessage> kinds = [] {
    std::map<std::uint32_t, FaultedMessage> m;
    for (const MessageSpec& spec : BusSchema::Builtin().messages()) {
      FaultedMessage kind = FaultedMessage::kAll;
      if (spec.name.rfind("Sensor", 0) == 0) kind = FaultedMessage::kSensors;
      if (spec.name == "Status" || spec.name == "Diagnostics") kind = FaultedMessage::kStatus;
      if (spec.name == "ValveCommand") kind = FaultedMessage::kCommand;
      m[spec.id] = kind;
    }
    return m;
  }();
  const auto it = kinds.find(id);
  return it == kinds.end() ? FaultedMessage::kAll : it->second;
}

CanFrame Corrupted(CanFrame frame) {
  if (frame.length > 0) frame.data[0] ^= 0x10;  // a bit of the first byte: the CRC byte no longer matches
  return frame;
}

class FaultyCanController final : public CanController {
 public:
  FaultyCanController(std::unique_ptr<CanController> inner, BusFaultGate& gate)
      : inner_(std::move(inner)), gate_(gate) {
    inner_->AddFrameHandler([this](const CanFrame& frame) {
      const auto deliver = [this](const CanFrame& f) {
        for (const FrameHandler& h : handlers_) h(f);
      };
      if (frame.error) return deliver(frame);
      gate_.Submit(KindOfFrame(frame.id), [deliver, frame] { deliver(frame); },
                   [deliver, frame] { deliver(Corrupted(frame)); });
    });
  }
  void Start() override { inner_->Start(); }
  void Stop() override { inner_->Stop(); }
  SendStatus Send(const CanFrame& frame) override {
    SendErrorFrames();
    // The frame may go later or not at all: the inner controller counts what it really sends.
    gate_.Submit(KindOfFrame(frame.id), [this, frame] { inner_->Send(frame); },
                 [this, frame] { inner_->Send(Corrupted(frame)); });
    return SendStatus::kSent;
  }
  void AddFrameHandler(FrameHandler handler) override { handlers_.push_back(std::move(handler)); }
  int Poll(std::chrono::microseconds timeout) override {
    SendErrorFrames();
    gate_.Flush();
    if (const auto due = gate_.NextDue()) {
      const auto until = std::chrono::duration_cast<std::chrono::microseconds>(*due - BusFaultGate::Clock::now());
      timeout = std::clamp(until, std::chrono::microseconds(0), timeout);
    }
    const int n = inner_->Poll(timeout);
    gate_.Flush();
    return n;
  }
  TransportStatistics statistics() const override { return inner_->statistics(); }
  std::string name() const override { return inner_->name(); }

 private:
  // CAN error frames on the bus: an error-passive node's view of a disturbed bus (CAN_ERR_PROT).
  void SendErrorFrames() {
    for (int i = gate_.TakeErrorFramesDue(); i > 0; --i) {
      CanFrame error;
      error.error = true;
      error.id = 0x008;  // CAN_ERR_PROT: protocol violation
      error.length = 8;
      error.data[2] = 0x04;  // CAN_ERR_PROT_BIT0: unable to send a dominant bit
      inner_->Send(error);
    }
  }

  std::unique_ptr<CanController> inner_;
  BusFaultGate& gate_;
  std::vector<FrameHandler> handlers_;
};

}  // namespace

std::unique_ptr<CanController> WithBusFaults(std::unique_ptr<CanController> inner, BusFaultGate& gate) {
  return std::make_unique<FaultyCanController>(std::move(inner), gate);
}

}  // namespace hehpa::bus
