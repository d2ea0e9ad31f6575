// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/dds_links.h"

#include <dds/dds.h>

#include <array>
#include <cmath>
#include <deque>
#include <map>
#include <mutex>
#include <tuple>

#include "hehpa.h"  // idlc's C types for io_bridge/hehpa.idl
#include "hehpa/emulator/step_clock.h"
#include "hehpa/io_bridge/message_gate.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::io_bridge {
namespace {

using Clock = std::chrono::steady_clock;

[[noreturn]] void Fail(const std::string& what, dds_return_t rc) {
  throw TransportError("DDS: " + what + ": " + dds_strretcode(rc));
}

dds_entity_t Check(dds_entity_t entity, const std::string& what) {
  if (entity < 0) Fail(what, entity);
  return entity;
}

void CheckRc(dds_return_t rc, const std::string& what) {
  if (rc < 0) Fail(what, rc);
}

dds_duration_t Nanoseconds(double seconds) { return static_cast<dds_duration_t>(std::llround(seconds * 1e9)); }

// One Cyclone domain per id in a process, shared by the links that use it (a plant and a controller
// in one test, say); a second configuration for the same id is an error, not silently ignored.
class DomainRegistry {
 public:
  void Acquire(const DdsOptions& options) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = domains_.find(options.domain_id);
    if (it != domains_.end()) {
      if (it->second.config != options.config) {
        throw TransportError("DDS: domain " + std::to_string(options.domain_id) +
                             " is already open in this process with another configuration than " +
                             options.config_source);
      }
      ++it->second.users;
      return;
    }
    Entry entry;
    entry.config = options.config;
    if (!options.config.empty()) {
      entry.domain = dds_create_domain(options.domain_id, options.config.c_str());
      if (entry.domain < 0) {
        throw TransportError("DDS: cannot create domain " + std::to_string(options.domain_id) + " from the " +
                             options.config_source + ": " + dds_strretcode(entry.domain) +
                             " (Cyclone's message above names the element)");
      }
    }
    domains_.emplace(options.domain_id, std::move(entry));
  }

  void Release(std::uint32_t domain_id) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = domains_.find(domain_id);
    if (it == domains_.end() || --it->second.users > 0) return;
    if (it->second.domain > 0) dds_delete(it->second.domain);
    domains_.erase(it);
  }

 private:
  struct Entry {
    dds_entity_t domain = 0;
    std::string config;
    int users = 1;
  };
  std::mutex mutex_;
  std::map<std::uint32_t, Entry> domains_;
};

DomainRegistry& Domains() {
  static DomainRegistry registry;
  return registry;
}

class Qos {
 public:
  Qos(bool reliable, std::int32_t depth) : qos_(dds_create_qos()) {
    dds_qset_reliability(qos_, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_MSECS(10));
    dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
    dds_qset_durability(qos_, DDS_DURABILITY_VOLATILE);
  }
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos& Deadline(double seconds) {
    dds_qset_deadline(qos_, Nanoseconds(seconds));
    return *this;
  }
  Qos& Lease(double seconds) {
    dds_qset_liveliness(qos_, DDS_LIVELINESS_AUTOMATIC, Nanoseconds(seconds));
    return *this;
  }
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

bool InRange(const SignalSpec& signal, double value) {
  return std::isfinite(value) && value >= signal.min && value <= signal.max;
}

// The receive-side counter rule: a repeated counter is rejected; a skip (a sample lost or replaced
// in a keep-last history) is counted, not rejected.
bool CounterAccepted(std::optional<std::uint32_t>& last, std::uint32_t counter, std::uint64_t& skipped) {
  if (last && *last == counter) return false;
  if (last && counter != *last + 1) ++skipped;
  last = counter;
  return true;
}

void Reject(RejectionCounts& counts, RejectReason reason) { ++counts.by_reason[static_cast<std::size_t>(reason)]; }

}  // namespace

// The participant and its entities, one per link.
class DdsEntities {
 public:
  explicit DdsEntities(const DdsOptions& options) : options_(options) {
    Domains().Acquire(options);
    participant = dds_create_participant(options.domain_id, nullptr, nullptr);
    if (participant < 0) {
      Domains().Release(options.domain_id);
      Fail("cannot create a participant in domain " + std::to_string(options.domain_id), participant);
    }
    waitset = Check(dds_create_waitset(participant), "dds_create_waitset");
  }
  ~DdsEntities() {
    // Readers and writers first, then the waitset, then the participant. Deleting the participant
    // alone could free the waitset before a reader whose deadline event was firing signalled it:
    // Cyclone's event thread then called into freed memory (a SIGSEGV under ASan, about 1 run in 250
    // of a controller falling silent). Deleting a reader waits for its running event.
    for (const dds_entity_t entity : {sensors, reference, status, diagnostics, command, tick, control, fault_command}) {
      if (entity > 0) dds_delete(entity);
    }
    if (waitset > 0) dds_delete(waitset);
    dds_delete(participant);  // and the topics under it
    Domains().Release(options_.domain_id);
  }
  DdsEntities(const DdsEntities&) = delete;
  DdsEntities& operator=(const DdsEntities&) = delete;

  dds_entity_t Topic(const dds_topic_descriptor_t& generated, const std::string& struct_name) {
    // The generated descriptor under the configured type name (Cyclone copies the name).
    descriptors_.push_back(generated);
    type_names_.push_back(DdsTypeName(struct_name, options_.ros2_names));
    descriptors_.back().m_typename = type_names_.back().c_str();
    const std::string topic = DdsTopicName(struct_name, options_.ros2_names);
    return Check(dds_create_topic(participant, &descriptors_.back(), topic.c_str(), nullptr, nullptr),
                 "dds_create_topic(" + topic + ")");
  }

  dds_entity_t Writer(dds_entity_t topic, const Qos& qos, const char* what) {
    return Check(dds_create_writer(participant, topic, qos.get(), nullptr), std::string("writer of ") + what);
  }

  dds_entity_t Reader(dds_entity_t topic, const Qos& qos, std::uint32_t status_mask, const char* what) {
    const dds_entity_t reader =
        Check(dds_create_reader(participant, topic, qos.get(), nullptr), std::string("reader of ") + what);
    CheckRc(dds_set_status_mask(reader, status_mask), std::string("dds_set_status_mask(") + what + ")");
    CheckRc(dds_waitset_attach(waitset, reader, reader), std::string("dds_waitset_attach(") + what + ")");
    return reader;
  }

  void Wait(std::chrono::microseconds timeout) {
    if (timeout.count() <= 0) return;
    CheckRc(dds_waitset_wait(waitset, nullptr, 0, DDS_USECS(timeout.count())), "dds_waitset_wait");
  }

  template <class T>
  bool Write(dds_entity_t writer, const T& sample) {
    if (dds_write(writer, &sample) < 0) {
      ++write_failures;
      return false;
    }
    ++written;
    return true;
  }

  /// Takes every sample waiting in `reader`, calling on_sample for each valid one.
  template <class T, class F>
  void TakeAll(dds_entity_t reader, F&& on_sample) {
    constexpr int kBatch = 16;
    std::array<T, kBatch> samples{};
    std::array<void*, kBatch> buffers{};
    std::array<dds_sample_info_t, kBatch> infos{};
    for (int i = 0; i < kBatch; ++i) buffers[static_cast<std::size_t>(i)] = &samples[static_cast<std::size_t>(i)];
    while (true) {
      const dds_return_t n = dds_take(reader, buffers.data(), infos.data(), kBatch, kBatch);
      if (n < 0) Fail("dds_take", n);
      for (int i = 0; i < n; ++i) {
        if (infos[static_cast<std::size_t>(i)].valid_data) on_sample(samples[static_cast<std::size_t>(i)]);
      }
      if (n < kBatch) return;
    }
  }

  static bool Matched(dds_entity_t writer_or_reader, bool is_writer) {
    if (writer_or_reader <= 0) return false;
    if (is_writer) {
      dds_publication_matched_status_t status;
      return dds_get_publication_matched_status(writer_or_reader, &status) == DDS_RETCODE_OK &&
             status.current_count > 0;
    }
    dds_subscription_matched_status_t status;
    return dds_get_subscription_matched_status(writer_or_reader, &status) == DDS_RETCODE_OK && status.current_count > 0;
  }

  dds_entity_t participant = 0, waitset = 0;
  dds_entity_t sensors_topic = 0, reference_topic = 0, status_topic = 0, diagnostics_topic = 0, command_topic = 0,
               tick_topic = 0, control_topic = 0, fault_command_topic = 0;
  dds_entity_t sensors = 0, reference = 0, status = 0, diagnostics = 0, command = 0, tick = 0, control = 0,
               fault_command = 0;
  std::uint64_t written = 0, write_failures = 0;

 private:
  DdsOptions options_;
  std::deque<dds_topic_descriptor_t> descriptors_;  // stable addresses
  std::deque<std::string> type_names_;
};

namespace {

// The command's topic: voltages, or the spool setpoints of valves with their own electronics.
const char* CommandTopicName(bool valve_electronics) { return valve_electronics ? "ValveSetpoint_" : "ValveCommand_"; }

void CreateTopics(DdsEntities& dds, bool valve_electronics) {
  dds.sensors_topic = dds.Topic(hehpa_msg_dds__Sensors__desc, "Sensors_");
  dds.reference_topic = dds.Topic(hehpa_msg_dds__Reference__desc, "Reference_");
  dds.status_topic = dds.Topic(hehpa_msg_dds__Status__desc, "Status_");
  dds.diagnostics_topic = dds.Topic(hehpa_msg_dds__Diagnostics__desc, "Diagnostics_");
  dds.command_topic = valve_electronics ? dds.Topic(hehpa_msg_dds__ValveSetpoint__desc, "ValveSetpoint_")
                                        : dds.Topic(hehpa_msg_dds__ValveCommand__desc, "ValveCommand_");
  dds.tick_topic = dds.Topic(hehpa_msg_dds__Tick__desc, "Tick_");
  dds.control_topic = dds.Topic(hehpa_msg_dds__Control__desc, "Control_");
  dds.fault_command_topic = dds.Topic(hehpa_msg_dds__FaultCommand__desc, "FaultCommand_");
}

constexpr std::int32_t kEventDepth = 16;
constexpr std::uint32_t kDataAvailable = DDS_DATA_AVAILABLE_STATUS;

std::string PolicyName(dds_qos_policy_id_t policy) {
  switch (policy) {
    case DDS_DEADLINE_QOS_POLICY_ID: return "deadline";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "liveliness";
    case DDS_RELIABILITY_QOS_POLICY_ID: return "reliability";
    case DDS_DURABILITY_QOS_POLICY_ID: return "durability";
    default: return "policy " + std::to_string(static_cast<int>(policy));
  }
}

// Which member of an IDL struct S carries which field of V, and the schema signal that gives its range.
template <class S, class V>
struct DdsField {
  double S::*sample;
  double V::*value;
  const SignalSpec* signal;
};
using SensorField = DdsField<hehpa_msg_dds__Sensors_, emulator::PlantMeasurement>;
using ReferenceField = DdsField<hehpa_msg_dds__Reference_, emulator::ReferenceSample>;

// The signal `name` of the schema's messages starting with `prefix`; throws ConfigError if none.
const SignalSpec& GroupSignal(const char* prefix, const std::string& name) {
  for (const MessageSpec& m : BusSchema::Builtin().messages()) {
    if (m.name.rfind(prefix, 0) == 0 && m.SignalIndex(name) >= 0) return m.Signal(name);
  }
  throw emulator::ConfigError(std::string("bus schema: no ") + prefix + " signal " + name);
}

// Each channel of the table with the member of the IDL's Sensors_ that carries it, and its signal.
const std::vector<SensorField>& SensorFields() {
  static const std::vector<SensorField> fields = [] {
    using S = hehpa_msg_dds__Sensors_;
    const std::pair<const char*, double S::*> members[] = {
        {"a_P", &S::a_p},   {"v_P", &S::v_p},     {"x_P", &S::x_p},   {"p_B", &S::p_b},    {"p_S", &S::p_s},
        {"x_SV", &S::x_sv}, {"dx_SV", &S::dx_sv}, {"x_PC", &S::x_pc}, {"dx_PC", &S::dx_pc}};
    static_assert(std::size(members) == emulator::kSensorChannelCount);
    std::vector<SensorField> out;
    for (const emulator::SensorChannel& channel : emulator::kSensorChannels) {
      double S::*sample = nullptr;
      for (const auto& [name, member] : members) {
        if (std::string_view(name) == channel.name) sample = member;
      }
      if (sample == nullptr) throw emulator::ConfigError(std::string("Sensors_ has no member ") + channel.name);
      out.push_back({sample, channel.field, &GroupSignal("Sensors", channel.name)});
    }
    return out;
  }();
  return fields;
}

const std::vector<ReferenceField>& ReferenceFields() {
  static const std::vector<ReferenceField> fields = [] {
    using S = hehpa_msg_dds__Reference_;
    using R = emulator::ReferenceSample;
    const std::tuple<const char*, double S::*, double R::*> members[] = {
        {"a_T", &S::a_t, &R::a_T}, {"v_T", &S::v_t, &R::v_T}, {"x_T", &S::x_t, &R::x_T}};
    std::vector<ReferenceField> out;
    for (const auto& [name, sample, reference] : members)
      out.push_back({sample, reference, &GroupSignal("Reference", name)});
    return out;
  }();
  return fields;
}

// Writes the (quantized) values into the sample; false, with nothing to send, if one is not finite:
// the receiver sees the sample missing, never a made-up value.
template <class S, class V>
bool FillSample(const std::vector<DdsField<S, V>>& fields, const V& values, S& sample) {
  for (const DdsField<S, V>& f : fields) {
    if (!std::isfinite(values.*f.value)) return false;
    sample.*f.sample = values.*f.value;
  }
  return true;
}

// Reads a received sample; false if a value is not finite or outside its signal's range.
template <class S, class V>
bool ReadSample(const std::vector<DdsField<S, V>>& fields, const S& sample, V& values) {
  for (const DdsField<S, V>& f : fields) {
    if (!InRange(*f.signal, sample.*f.sample)) return false;
    values.*f.value = sample.*f.sample;
  }
  return true;
}

}  // namespace

// ----- the plant's end -----

DdsPlantLink::DdsPlantLink(const DdsOptions& options, RunMode mode, double command_deadline_s)
    : options_(options), mode_(mode), dds_(std::make_unique<DdsEntities>(options)) {
  if (!(options.lease_s > 0))
    throw emulator::ConfigError("DDS lease " + emulator::FormatNumber(options.lease_s) + " s must be positive");
  DdsEntities& d = *dds_;
  CreateTopics(d, options.valve_electronics);
  const bool lockstep = mode == RunMode::kLockstep;
  const std::int32_t depth = lockstep ? kLockstepDepth : 1;
  d.sensors = d.Writer(d.sensors_topic, Qos(lockstep, depth), "Sensors_");
  d.reference = d.Writer(d.reference_topic, Qos(lockstep, depth), "Reference_");
  d.status = d.Writer(d.status_topic, Qos(true, depth).Lease(options.lease_s / 2), "Status_");
  d.diagnostics = d.Writer(d.diagnostics_topic, Qos(true, 1), "Diagnostics_");
  Qos command_qos(true, 1);
  command_qos.Lease(options.lease_s);
  if (mode == RunMode::kRealtime) command_qos.Deadline(command_deadline_s);
  d.command = d.Reader(d.command_topic, command_qos,
                       kDataAvailable | DDS_LIVELINESS_CHANGED_STATUS | DDS_REQUESTED_DEADLINE_MISSED_STATUS |
                           DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS,
                       CommandTopicName(options.valve_electronics));
  d.tick = d.Reader(d.tick_topic, Qos(true, kEventDepth), kDataAvailable, "Tick_");
  d.control = d.Reader(d.control_topic, Qos(true, kEventDepth), kDataAvailable, "Control_");
  d.fault_command = d.Reader(d.fault_command_topic, Qos(true, kEventDepth), kDataAvailable, "FaultCommand_");
}

DdsPlantLink::~DdsPlantLink() = default;

std::string DdsPlantLink::name() const { return "dds:" + std::to_string(options_.domain_id); }

// A sample through the fault gate, if there is one. DDS samples carry no CRC (RTPS checks its own
// integrity), so a corrupted sample is one whose value check fails at the receiver: a NaN reading,
// an unknown mode, a NaN command.
namespace {
void Corrupt(hehpa_msg_dds__Sensors_& s) { s.x_p = std::nan(""); }
void Corrupt(hehpa_msg_dds__Reference_& s) { s.a_t = std::nan(""); }
void Corrupt(hehpa_msg_dds__Status_& s) { s.mode = 0xFF; }
void Corrupt(hehpa_msg_dds__Diagnostics_& s) { s.counter = s.counter - 1; }
void Corrupt(hehpa_msg_dds__ValveCommand_& s) { s.u_s = std::nan(""); }
void Corrupt(hehpa_msg_dds__ValveSetpoint_& s) { s.chi_svt = std::nan(""); }
}  // namespace

template <class T>
void DdsPlantLink::Emit(MessageClass kind, std::int32_t writer, const T& sample) {
  if (gate_ == nullptr) {
    dds_->Write(writer, sample);
    return;
  }
  gate_->Submit(
      kind, [this, writer, sample] { dds_->Write(writer, sample); },
      [this, writer, sample] {
        T damaged = sample;
        Corrupt(damaged);
        dds_->Write(writer, damaged);
      });
}

void DdsPlantLink::SendMeasurement(std::uint32_t step, const emulator::PlantMeasurement& y,
                                   emulator::ChannelMask dropped) {
  if (dropped != 0) {
    ++counts_.unsent_not_finite;  // a sensor dropout: one sample carries every channel, so none goes out
    return;
  }
  const emulator::PlantMeasurement q = quantizer_.Measurement(y);
  hehpa_msg_dds__Sensors_ s{};
  s.step = step;
  if (!FillSample(SensorFields(), q, s)) {
    ++counts_.unsent_not_finite;
    return;
  }
  s.counter = sensors_counter_++;
  Emit(MessageClass::kSensors, dds_->sensors, s);
}

bool DdsPlantLink::SendReference(std::uint32_t step, const emulator::ReferenceSample& r) {
  const emulator::ReferenceSample q = quantizer_.Reference(r);
  hehpa_msg_dds__Reference_ s{};
  s.step = step;
  if (!FillSample(ReferenceFields(), q, s)) {
    ++counts_.unsent_not_finite;
    return false;
  }
  s.counter = reference_counter_++;
  Emit(MessageClass::kOther, dds_->reference, s);
  return true;
}

void DdsPlantLink::SendStatus(const PlantStatus& status) {
  hehpa_msg_dds__Status_ s{};
  s.counter = status_counter_++;
  s.step = status.step;
  s.mode = static_cast<std::uint8_t>(status.mode);
  s.state = static_cast<std::uint8_t>(status.state);
  s.watchdog_tripped = status.watchdog_tripped;
  s.overrun = status.overrun;
  s.fault_active = status.fault_active;
  s.reference_sent = status.reference_sent;
  s.accuracy_warning = status.accuracy_warning;
  s.corner_crossed = status.corner_crossed;
  Emit(MessageClass::kStatus, dds_->status, s);
}

void DdsPlantLink::SendDiagnostics(std::uint64_t overruns) {
  const auto saturate = [](std::uint64_t v) { return static_cast<std::uint8_t>(v > 255 ? 255 : v); };
  hehpa_msg_dds__Diagnostics_ s{};
  s.counter = diagnostics_counter_++;
  s.rejected_length = saturate(rejections_[RejectReason::kWrongLength]);
  s.rejected_crc = saturate(rejections_[RejectReason::kBadCrc]);
  s.rejected_counter = saturate(rejections_[RejectReason::kBadCounter]);
  s.rejected_range = saturate(rejections_[RejectReason::kOutOfRange]);
  s.rejected_unknown_id = saturate(rejections_[RejectReason::kUnknownId]);
  s.overruns = saturate(overruns);
  Emit(MessageClass::kStatus, dds_->diagnostics, s);
}

void DdsPlantLink::Take(PlantInbox& inbox) {
  const BusSchema& schema = BusSchema::Builtin();
  static const SignalSpec& u_s = schema.Message("ValveCommand").Signal("u_s");
  static const SignalSpec& u_PC = schema.Message("ValveCommand").Signal("u_PC");
  static const SignalSpec& control = schema.Message("Control").Signal("command");
  DdsEntities& d = *dds_;
  const auto now = Clock::now();

  static const SignalSpec& chi_SVT = schema.Message("ValveSetpoint").Signal("chi_SVT");
  static const SignalSpec& chi_PCT = schema.Message("ValveSetpoint").Signal("chi_PCT");
  const auto accept_command = [this](const hehpa_msg_dds__ValveCommand_& s) {
    if (!CounterAccepted(last_command_counter_, s.counter, counts_.skipped_counters)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    if (!InRange(u_s, s.u_s) || !InRange(u_PC, s.u_pc)) return Reject(rejections_, RejectReason::kOutOfRange);
    gated_command_ = emulator::ValveInputs{s.u_s, s.u_pc};
    fresh_command_ = true;
  };
  const auto accept_setpoints = [this](const hehpa_msg_dds__ValveSetpoint_& s) {
    if (!CounterAccepted(last_command_counter_, s.counter, counts_.skipped_counters)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    if (!InRange(chi_SVT, s.chi_svt) || !InRange(chi_PCT, s.chi_pct)) {
      return Reject(rejections_, RejectReason::kOutOfRange);
    }
    gated_setpoints_ = emulator::SpoolSetpoints{s.chi_svt, s.chi_pct};
    fresh_command_ = true;
  };
  // Either contract's command through the fault gate, as the plant receives it.
  const auto take_commands = [&]<class Sample>(const auto& accept) {
    d.TakeAll<Sample>(d.command, [&](const Sample& s) {
      ++counts_.received;
      if (gate_ == nullptr) return accept(s);
      gate_->Submit(
          MessageClass::kCommand, [accept, s] { accept(s); },
          [accept, s] {
            Sample damaged = s;
            Corrupt(damaged);
            accept(damaged);
          });
    });
  };
  if (gate_ != nullptr) gate_->Flush();
  if (options_.valve_electronics) {
    take_commands.operator()<hehpa_msg_dds__ValveSetpoint_>(accept_setpoints);
  } else {
    take_commands.operator()<hehpa_msg_dds__ValveCommand_>(accept_command);
  }
  if (gated_command_) {
    inbox.command = gated_command_;
    gated_command_.reset();
  }
  if (gated_setpoints_) {
    inbox.setpoints = gated_setpoints_;
    gated_setpoints_.reset();
  }
  d.TakeAll<hehpa_msg_dds__Control_>(d.control, [&](const hehpa_msg_dds__Control_& s) {
    ++counts_.received;
    if (!CounterAccepted(last_control_counter_, s.counter, counts_.skipped_counters)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    if (!InRange(control, s.command)) return Reject(rejections_, RejectReason::kOutOfRange);
    inbox.controls.push_back(static_cast<ControlCommand>(s.command));
  });
  static const SignalSpec& fault_action = schema.Message("FaultCommand").Signal("action");
  static const SignalSpec& fault_index = schema.Message("FaultCommand").Signal("fault");
  d.TakeAll<hehpa_msg_dds__FaultCommand_>(d.fault_command, [&](const hehpa_msg_dds__FaultCommand_& s) {
    ++counts_.received;
    if (!CounterAccepted(last_fault_command_counter_, s.counter, counts_.skipped_counters)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    if (!InRange(fault_action, s.action) || !InRange(fault_index, s.fault)) {
      return Reject(rejections_, RejectReason::kOutOfRange);
    }
    inbox.faults.push_back({s.fault, s.action == 1});
  });
  d.TakeAll<hehpa_msg_dds__Tick_>(d.tick, [&](const hehpa_msg_dds__Tick_& s) {
    ++counts_.received;
    if (!CounterAccepted(last_tick_counter_, s.counter, counts_.skipped_counters)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    held_ticks_.emplace_back(s.step, now);
  });
  // A tick releases the step only after the command the controller sent before it (lockstep), or
  // after kTickHoldMs if none comes (a controller that does not command every sample). The first
  // sample's command follows the endpoints' matching and can take longer: kFirstTickHoldMs.
  std::size_t released = 0;
  for (; released < held_ticks_.size(); ++released) {
    if (mode_ == RunMode::kLockstep && !fresh_command_) {
      const int hold_ms = held_ticks_[released].first == 0 ? kFirstTickHoldMs : kTickHoldMs;
      if (now - held_ticks_[released].second < std::chrono::milliseconds(hold_ms)) break;
      ++counts_.ticks_held;
    }
    inbox.ticks.push_back(held_ticks_[released].first);
    fresh_command_ = false;
  }
  held_ticks_.erase(held_ticks_.begin(), held_ticks_.begin() + static_cast<std::ptrdiff_t>(released));

  if (mode_ == RunMode::kRealtime) {
    dds_requested_deadline_missed_status_t missed;
    if (dds_get_requested_deadline_missed_status(d.command, &missed) == DDS_RETCODE_OK &&
        missed.total_count_change > 0) {
      inbox.deadline_missed = missed.total_count_change;
      counts_.deadline_missed += missed.total_count_change;
    }
  }
  dds_liveliness_changed_status_t liveliness;
  if (dds_get_liveliness_changed_status(d.command, &liveliness) == DDS_RETCODE_OK) {
    if (liveliness.alive_count > 0) {
      controller_alive_ = true;
    } else if (controller_alive_) {
      controller_alive_ = false;
      inbox.controller_lost = true;
      ++counts_.liveliness_lost;
    }
  }
  dds_requested_incompatible_qos_status_t incompatible;
  if (dds_get_requested_incompatible_qos_status(d.command, &incompatible) == DDS_RETCODE_OK &&
      incompatible.total_count_change > 0) {
    counts_.incompatible_qos += incompatible.total_count_change;
    incompatible_policy_ = PolicyName(static_cast<dds_qos_policy_id_t>(incompatible.last_policy_id));
  }
}

PlantInbox DdsPlantLink::Poll(std::chrono::microseconds timeout) {
  const auto end = Clock::now() + timeout;
  PlantInbox inbox;
  while (true) {
    Take(inbox);
    const bool anything = inbox.command || !inbox.ticks.empty() || !inbox.controls.empty() || !inbox.faults.empty() ||
                          inbox.controller_lost || inbox.deadline_missed > 0;
    const auto now = Clock::now();
    if (anything || now >= end) return inbox;
    auto wait = std::chrono::duration_cast<std::chrono::microseconds>(end - now);
    if (!held_ticks_.empty()) wait = std::min(wait, std::chrono::microseconds(1000));
    if (gate_ != nullptr) {
      if (const auto due = gate_->NextDue()) {
        wait = std::clamp(std::chrono::duration_cast<std::chrono::microseconds>(*due - now),
                          std::chrono::microseconds(0), wait);
      }
    }
    dds_->Wait(wait);
  }
}

bool DdsPlantLink::ReadyToStart() {
  const DdsEntities& d = *dds_;
  const bool core = DdsEntities::Matched(d.sensors, true) && DdsEntities::Matched(d.status, true) &&
                    DdsEntities::Matched(d.command, false) && DdsEntities::Matched(d.control, false) &&
                    (mode_ != RunMode::kLockstep || DdsEntities::Matched(d.tick, false));
  if (!core) {
    core_matched_since_.reset();
    return false;
  }
  // Reference_ is optional for a controller: its reader, if it has one, is discovered with the rest
  // (the first samples' references would be lost otherwise); one that has none starts kReferenceGraceMs
  // later.
  if (DdsEntities::Matched(d.reference, true)) return true;
  const auto now = Clock::now();
  if (!core_matched_since_) core_matched_since_ = now;
  return now - *core_matched_since_ >= std::chrono::milliseconds(kReferenceGraceMs);
}

std::string DdsPlantLink::Problems() const {
  if (counts_.incompatible_qos == 0) {
    // The controller is there (its Control_ came) but its command is not: most likely the other contract.
    if (DdsEntities::Matched(dds_->control, false) && !DdsEntities::Matched(dds_->command, false)) {
      return options_.valve_electronics
                 ? "no ValveSetpoint_ writer matched: the plant's valves take spool setpoints (--valve-electronics "
                   "on); "
                   "a controller that writes voltages (ValveCommand_) never connects"
                 : "no ValveCommand_ writer matched: the plant's valves take voltages; a controller that writes spool "
                   "setpoints (ValveSetpoint_) needs the plant's --valve-electronics on";
    }
    return {};
  }
  return std::string("a ") + CommandTopicName(options_.valve_electronics) +
         " writer offers QoS incompatible with the plant's reader (" + incompatible_policy_ +
         (incompatible_policy_ == "deadline" ? ": the controller's sample period is longer than the watchdog" : "") +
         ")";
}

LinkCounters DdsPlantLink::counters() const {
  return {{"written", dds_->written},
          {"write_failures", dds_->write_failures},
          {"unsent_not_finite", counts_.unsent_not_finite},
          {"received", counts_.received},
          {"skipped_counters", counts_.skipped_counters},
          {"deadline_missed", counts_.deadline_missed},
          {"liveliness_lost", counts_.liveliness_lost},
          {"incompatible_qos", counts_.incompatible_qos},
          {"ticks_released_without_command", counts_.ticks_held}};
}

// ----- the controller's end -----

DdsControllerLink::DdsControllerLink(const DdsOptions& options, std::int64_t step_ns)
    : options_(options), step_ns_(step_ns), dds_(std::make_unique<DdsEntities>(options)) {
  if (!(options.lease_s > 0))
    throw emulator::ConfigError("DDS lease " + emulator::FormatNumber(options.lease_s) + " s must be positive");
  DdsEntities& d = *dds_;
  CreateTopics(d, options.valve_electronics);
  // Deep enough for lockstep (see dds_links.h); in realtime only the newest running sample is kept.
  d.status = d.Reader(d.status_topic, Qos(true, kLockstepDepth).Lease(options.lease_s),
                      kDataAvailable | DDS_LIVELINESS_CHANGED_STATUS, "Status_");
  d.tick = d.Writer(d.tick_topic, Qos(true, kEventDepth), "Tick_");
  d.control = d.Writer(d.control_topic, Qos(true, kEventDepth), "Control_");
  d.fault_command = d.Writer(d.fault_command_topic, Qos(true, kEventDepth), "FaultCommand_");
}

DdsControllerLink::~DdsControllerLink() = default;

std::string DdsControllerLink::name() const { return "dds:" + std::to_string(options_.domain_id); }

// The QoS of the sensor reader and the command writer follow the plant's mode, which the first
// Status tells.
void DdsControllerLink::CreateModeEntities(RunMode mode) {
  DdsEntities& d = *dds_;
  mode_ = mode;
  const bool lockstep = mode == RunMode::kLockstep;
  d.sensors = d.Reader(d.sensors_topic, Qos(lockstep, lockstep ? kLockstepDepth : 1), kDataAvailable, "Sensors_");
  d.reference = d.Reader(d.reference_topic, Qos(lockstep, lockstep ? kLockstepDepth : 1), kDataAvailable, "Reference_");
  Qos command_qos(true, 1);
  command_qos.Lease(options_.lease_s / 2);
  if (mode == RunMode::kRealtime) command_qos.Deadline(emulator::StepSeconds(step_ns_));
  d.command = d.Writer(d.command_topic, command_qos, CommandTopicName(options_.valve_electronics));
}

bool DdsControllerLink::Ready() {
  const DdsEntities& d = *dds_;
  return mode_ && DdsEntities::Matched(d.command, true) && DdsEntities::Matched(d.control, true) &&
         DdsEntities::Matched(d.tick, true) && DdsEntities::Matched(d.sensors, false) &&
         DdsEntities::Matched(d.reference, false) && DdsEntities::Matched(d.status, false);
}

void DdsControllerLink::SendSetpoints(const emulator::SpoolSetpoints& setpoints) {
  if (!options_.valve_electronics) {
    throw TransportError(
        "this DDS link carries voltages (ValveCommand_): open it with valve electronics for setpoints");
  }
  const emulator::SpoolSetpoints q = quantizer_.Setpoints(setpoints);
  if (dds_->command <= 0 || !std::isfinite(q.chi_SVT) || !std::isfinite(q.chi_PCT)) {
    ++unsent_not_finite_;
    return;
  }
  hehpa_msg_dds__ValveSetpoint_ s{};
  s.counter = command_counter_++;
  s.chi_svt = q.chi_SVT;
  s.chi_pct = q.chi_PCT;
  dds_->Write(dds_->command, s);
}

void DdsControllerLink::SendCommand(const emulator::ValveInputs& u) {
  if (options_.valve_electronics) {
    throw TransportError("this DDS link carries spool setpoints (ValveSetpoint_): open it without valve electronics");
  }
  const emulator::ValveInputs q = quantizer_.Command(u);
  if (dds_->command <= 0 || !std::isfinite(q.u_s) || !std::isfinite(q.u_PC)) {
    ++unsent_not_finite_;
    return;
  }
  hehpa_msg_dds__ValveCommand_ s{};
  s.counter = command_counter_++;
  s.u_s = q.u_s;
  s.u_pc = q.u_PC;
  dds_->Write(dds_->command, s);
}

void DdsControllerLink::SendTick(std::uint32_t step) {
  hehpa_msg_dds__Tick_ s{};
  s.counter = tick_counter_++;
  s.step = step;
  dds_->Write(dds_->tick, s);
}

void DdsControllerLink::SendControl(ControlCommand command) {
  hehpa_msg_dds__Control_ s{};
  s.counter = control_counter_++;
  s.command = static_cast<std::uint8_t>(command);
  dds_->Write(dds_->control, s);
}

void DdsControllerLink::SendFaultCommand(const FaultCommand& command) {
  hehpa_msg_dds__FaultCommand_ s{};
  s.counter = fault_command_counter_++;
  s.action = command.start ? 1 : 2;
  s.fault = static_cast<std::uint8_t>(command.fault);
  dds_->Write(dds_->fault_command, s);
}

void DdsControllerLink::Take() {
  const BusSchema& schema = BusSchema::Builtin();
  static const SignalSpec& mode_spec = schema.Message("Status").Signal("mode");
  static const SignalSpec& state_spec = schema.Message("Status").Signal("state");
  DdsEntities& d = *dds_;
  const auto now = Clock::now();
  d.TakeAll<hehpa_msg_dds__Status_>(d.status, [&](const hehpa_msg_dds__Status_& s) {
    if (!CounterAccepted(last_status_counter_, s.counter, skipped_counters_)) {
      return Reject(rejections_, RejectReason::kBadCounter);
    }
    if (!InRange(mode_spec, s.mode) || !InRange(state_spec, s.state) || (mode_ && static_cast<int>(*mode_) != s.mode)) {
      return Reject(rejections_, RejectReason::kOutOfRange);  // a mode change needs a new controller link
    }
    PlantStatus status;
    status.step = s.step;
    status.mode = static_cast<RunMode>(s.mode);
    status.state = static_cast<PlantRunState>(s.state);
    status.watchdog_tripped = s.watchdog_tripped;
    status.overrun = s.overrun;
    status.fault_active = s.fault_active;
    status.reference_sent = s.reference_sent;
    status.accuracy_warning = s.accuracy_warning;
    status.corner_crossed = s.corner_crossed;
    if (!mode_) CreateModeEntities(status.mode);
    const bool running = status.state == PlantRunState::kRunning || status.state == PlantRunState::kSafe;
    if (running && status.mode == RunMode::kRealtime) {
      // A controller that fell behind acts on the newest sample, as with a keep-last-1 history.
      std::erase_if(pending_, [](const PendingStatus& p) {
        return p.status.state == PlantRunState::kRunning || p.status.state == PlantRunState::kSafe;
      });
    }
    pending_.push_back({status, now});
  });
  if (d.sensors > 0) {
    d.TakeAll<hehpa_msg_dds__Sensors_>(d.sensors, [&](const hehpa_msg_dds__Sensors_& s) {
      if (!CounterAccepted(last_sensors_counter_, s.counter, skipped_counters_)) {
        return Reject(rejections_, RejectReason::kBadCounter);
      }
      emulator::PlantMeasurement y;
      if (!ReadSample(SensorFields(), s, y)) return Reject(rejections_, RejectReason::kOutOfRange);
      readings_[s.step] = y;
      last_reading_ = y;
      while (readings_.size() > static_cast<std::size_t>(kLockstepDepth)) readings_.erase(readings_.begin());
      round_trip_.Arrived();
    });
    d.TakeAll<hehpa_msg_dds__Reference_>(d.reference, [&](const hehpa_msg_dds__Reference_& s) {
      if (!CounterAccepted(last_reference_counter_, s.counter, skipped_counters_)) {
        return Reject(rejections_, RejectReason::kBadCounter);
      }
      emulator::ReferenceSample r;
      if (!ReadSample(ReferenceFields(), s, r)) return Reject(rejections_, RejectReason::kOutOfRange);
      references_[s.step] = r;
      while (references_.size() > static_cast<std::size_t>(kLockstepDepth)) references_.erase(references_.begin());
    });
  }
  dds_liveliness_changed_status_t liveliness;
  if (dds_get_liveliness_changed_status(d.status, &liveliness) == DDS_RETCODE_OK) {
    if (liveliness.alive_count > 0) {
      plant_alive_ = true;
    } else if (plant_alive_) {
      plant_lost_ = true;
    }
  }
}

void DdsControllerLink::Emit(std::vector<ControllerSample>& out) {
  const auto now = Clock::now();
  std::size_t done = 0;
  for (; done < pending_.size(); ++done) {
    const PendingStatus& p = pending_[done];
    ControllerSample sample;
    sample.status = p.status;
    const auto reading = readings_.find(p.status.step);
    sample.measurement = reading != readings_.end() ? reading->second : last_reading_;
    if (p.status.state == PlantRunState::kWaiting) {
      // Answered (with a start) only once both directions have matched: a start sent earlier could
      // begin a run whose first samples nobody receives. The plant announces again in 100 ms.
      if (Ready()) out.push_back(sample);
      continue;
    }
    if (p.status.state == PlantRunState::kStopped) {
      out.push_back(sample);
      continue;
    }
    const auto reference = references_.find(p.status.step);
    if (p.status.reference_sent && reference != references_.end()) sample.reference = reference->second;
    const bool paired = reading != readings_.end() && (!p.status.reference_sent || reference != references_.end());
    const int hold_ms = p.status.mode == RunMode::kLockstep ? kLockstepStatusHoldMs : kStatusHoldMs;
    const bool given_up = (!readings_.empty() && readings_.rbegin()->first > p.status.step) ||
                          done + 1 < pending_.size() || now - p.since >= std::chrono::milliseconds(hold_ms);
    if (!paired && !given_up) break;  // its Sensors_ sample may still be on the way
    sample.complete = paired;
    out.push_back(sample);
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(done));
}

std::vector<ControllerSample> DdsControllerLink::Poll(std::chrono::microseconds timeout) {
  const auto end = Clock::now() + timeout;
  std::vector<ControllerSample> out;
  while (true) {
    Take();
    Emit(out);
    const auto now = Clock::now();
    if (!out.empty() || plant_lost_ || now >= end) return out;
    auto wait = std::chrono::duration_cast<std::chrono::microseconds>(end - now);
    if (!pending_.empty()) wait = std::min(wait, std::chrono::microseconds(500));
    dds_->Wait(wait);
  }
}

// ----- raw writer -----

DdsRawControllerWriter::DdsRawControllerWriter(const DdsOptions& options)
    : dds_(std::make_unique<DdsEntities>(options)) {
  DdsEntities& d = *dds_;
  CreateTopics(d, /*valve_electronics=*/false);
  d.command = d.Writer(d.command_topic, Qos(true, 1).Lease(options.lease_s / 2), "ValveCommand_");
  d.tick = d.Writer(d.tick_topic, Qos(true, kEventDepth), "Tick_");
  d.control = d.Writer(d.control_topic, Qos(true, kEventDepth), "Control_");
}

DdsRawControllerWriter::~DdsRawControllerWriter() = default;

bool DdsRawControllerWriter::Matched() const {
  return DdsEntities::Matched(dds_->command, true) && DdsEntities::Matched(dds_->tick, true) &&
         DdsEntities::Matched(dds_->control, true);
}

void DdsRawControllerWriter::WriteCommand(std::uint32_t counter, double u_s, double u_PC) {
  hehpa_msg_dds__ValveCommand_ s{};
  s.counter = counter;
  s.u_s = u_s;
  s.u_pc = u_PC;
  dds_->Write(dds_->command, s);
}

void DdsRawControllerWriter::WriteTick(std::uint32_t counter, std::uint32_t step) {
  hehpa_msg_dds__Tick_ s{};
  s.counter = counter;
  s.step = step;
  dds_->Write(dds_->tick, s);
}

void DdsRawControllerWriter::WriteControl(std::uint32_t counter, std::uint8_t command) {
  hehpa_msg_dds__Control_ s{};
  s.counter = counter;
  s.command = command;
  dds_->Write(dds_->control, s);
}

void RegisterDdsTransport() {
  DdsTransport& transport = RegisteredDdsTransport();
  transport.make_plant_link = [](const DdsOptions& options, RunMode mode,
                                 double deadline_s) -> std::unique_ptr<PlantLink> {
    return std::make_unique<DdsPlantLink>(options, mode, deadline_s);
  };
  transport.make_controller_link = [](const DdsOptions& options,
                                      std::int64_t step_ns) -> std::unique_ptr<ControllerLink> {
    return std::make_unique<DdsControllerLink>(options, step_ns);
  };
}

LinkCounters DdsControllerLink::counters() const {
  return {{"written", dds_->written},
          {"write_failures", dds_->write_failures},
          {"unsent_not_finite", unsent_not_finite_},
          {"skipped_counters", skipped_counters_}};
}

}  // namespace hehpa::io_bridge
