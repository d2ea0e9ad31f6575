// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/protocol.h"

#include <string>

namespace hehpa::io_bridge {
namespace {

constexpr std::pair<const char*, double emulator::ValveInputs::*> kCommandSignals[] = {
    {"u_s", &emulator::ValveInputs::u_s},
    {"u_PC", &emulator::ValveInputs::u_PC},
};

constexpr std::pair<const char*, double emulator::SpoolSetpoints::*> kSetpointSignals[] = {
    {"chi_SVT", &emulator::SpoolSetpoints::chi_SVT},
    {"chi_PCT", &emulator::SpoolSetpoints::chi_PCT},
};

bool IsE2e(const SignalSpec& s) { return s.name == "E2E_CRC" || s.name == "E2E_Counter"; }

constexpr std::pair<const char*, double emulator::ReferenceSample::*> kReferenceSignals[] = {
    {"a_T", &emulator::ReferenceSample::a_T},
    {"v_T", &emulator::ReferenceSample::v_T},
    {"x_T", &emulator::ReferenceSample::x_T},
};

template <class T>
using MessageLayout = std::vector<std::pair<const MessageSpec*, std::vector<std::pair<int, double T::*>>>>;

// The plant's messages whose name starts with `prefix`, classic ones or (`fd`) the CAN FD ones that
// replace them, and, for each, which signal index carries which field of T. Throws ConfigError unless
// every field is carried exactly once and every signal but the E2E header is a field.
template <class T, class Fields>
MessageLayout<T> Layout(const BusSchema& schema, const std::string& prefix, const Fields& table, bool fd) {
  MessageLayout<T> layout;
  std::vector<int> carried(std::size(table), 0);
  for (const MessageSpec& m : schema.messages()) {
    if (m.sender != kPlantNode || m.name.rfind(prefix, 0) != 0 || m.fd != fd) continue;
    std::vector<std::pair<int, double T::*>> fields;
    for (std::size_t i = 0; i < m.signals.size(); ++i) {
      if (IsE2e(m.signals[i])) continue;
      bool found = false;
      std::size_t f = 0;
      for (const auto& entry : table) {
        if (m.signals[i].name == entry.first) {
          fields.emplace_back(static_cast<int>(i), entry.second);
          ++carried[f];
          found = true;
        }
        ++f;
      }
      if (!found) {
        throw emulator::ConfigError("bus schema: " + m.name + "." + m.signals[i].name + " is no " + prefix + " signal");
      }
    }
    layout.emplace_back(&m, std::move(fields));
  }
  std::size_t f = 0;
  for (const auto& entry : table) {
    if (carried[f] != 1) {
      throw emulator::ConfigError("bus schema: " + prefix + " signal " + entry.first + " is carried " +
                                  std::to_string(carried[f]) + " times (must be once)");
    }
    ++f;
  }
  return layout;
}

MessageLayout<emulator::PlantMeasurement> SensorLayout(const BusSchema& schema, bool fd) {
  std::vector<std::pair<std::string, double emulator::PlantMeasurement::*>> table;
  table.reserve(emulator::kSensorChannels.size());
  for (const emulator::SensorChannel& c : emulator::kSensorChannels) table.emplace_back(c.name, c.field);
  return Layout<emulator::PlantMeasurement>(schema, "Sensors", table, fd);
}

MessageLayout<emulator::ReferenceSample> ReferenceLayout(const BusSchema& schema, bool fd) {
  std::vector<std::pair<std::string, double emulator::ReferenceSample::*>> table(std::begin(kReferenceSignals),
                                                                                 std::end(kReferenceSignals));
  return Layout<emulator::ReferenceSample>(schema, "Reference", table, fd);
}

template <class T>
void SetStatusField(MessageSender& sender, CanFrame& frame, const char* name, T value) {
  sender.Set(frame, sender.spec().SignalIndex(name), static_cast<double>(value));
}

double Value(const MessageSpec& m, const CanFrame& frame, const char* name) {
  return DecodeSignal(m.Signal(name), frame.data.data());
}

}  // namespace

BusQuantizer::BusQuantizer(const BusSchema& schema) {
  // The classic messages' scaling; the CAN FD ones carry the same (BusSchema checks it).
  for (const auto& [message, fields] : SensorLayout(schema, false)) {
    for (const auto& [index, field] : fields)
      sensors_.emplace_back(&message->signals[static_cast<std::size_t>(index)], field);
  }
  for (const auto& [message, fields] : ReferenceLayout(schema, false)) {
    for (const auto& [index, field] : fields)
      reference_.emplace_back(&message->signals[static_cast<std::size_t>(index)], field);
  }
  const MessageSpec& command = schema.Message("ValveCommand");
  for (const auto& [name, field] : kCommandSignals) commands_.emplace_back(&command.Signal(name), field);
  const MessageSpec& setpoint = schema.Message("ValveSetpoint");
  for (const auto& [name, field] : kSetpointSignals) setpoints_.emplace_back(&setpoint.Signal(name), field);
}

emulator::SpoolSetpoints BusQuantizer::Setpoints(const emulator::SpoolSetpoints& s) const {
  emulator::SpoolSetpoints q = s;
  for (const auto& [signal, field] : setpoints_) q.*field = Quantize(*signal, s.*field);
  return q;
}

emulator::ReferenceSample BusQuantizer::Reference(const emulator::ReferenceSample& r) const {
  emulator::ReferenceSample q = r;
  for (const auto& [signal, field] : reference_) q.*field = Quantize(*signal, r.*field);
  return q;
}

emulator::PlantMeasurement BusQuantizer::Measurement(const emulator::PlantMeasurement& y) const {
  emulator::PlantMeasurement q = y;
  for (const auto& [signal, field] : sensors_) q.*field = Quantize(*signal, y.*field);
  return q;
}

emulator::ValveInputs BusQuantizer::Command(const emulator::ValveInputs& u) const {
  emulator::ValveInputs q = u;
  for (const auto& [signal, field] : commands_) q.*field = Quantize(*signal, u.*field);
  return q;
}

PlantBusEndpoint::PlantBusEndpoint(CanController& can, bool fd_packing, const BusSchema& schema)
    : can_(can),
      validator_(schema),
      status_(schema.Message("Status")),
      diagnostics_(schema.Message("Diagnostics")),
      command_(schema.Message("ValveCommand")),
      setpoint_(schema.Message("ValveSetpoint")),
      tick_(schema.Message("Tick")),
      control_(schema.Message("Control")),
      fault_command_(schema.Message("FaultCommand")) {
  validator_.AcceptOnlyFrom(kControllerNode);
  for (auto& [message, fields] : SensorLayout(schema, fd_packing)) {
    emulator::ChannelMask channels = 0;
    for (const auto& [index, field] : fields) {
      for (std::size_t c = 0; c < emulator::kSensorChannels.size(); ++c)
        channels |= emulator::kSensorChannels[c].field == field ? emulator::ChannelBit(c) : 0;
    }
    sensors_.push_back({MessageSender(*message), std::move(fields), channels});
  }
  for (auto& [message, fields] : ReferenceLayout(schema, fd_packing))
    references_.push_back({MessageSender(*message), std::move(fields)});
  can_.AddFrameHandler([this](const CanFrame& frame) { OnFrame(frame); });
}

void PlantBusEndpoint::Send(MessageSender& sender, CanFrame& frame) {
  sender.Finish(frame);
  if (can_.Send(frame) != SendStatus::kSent) ++send_drops_;
}

void PlantBusEndpoint::SendMeasurement(const emulator::PlantMeasurement& y, emulator::ChannelMask dropped) {
  for (SensorMessage& m : sensors_) {
    if (m.channels & dropped) {
      ++unsent_;  // a sensor dropout: the receiver sees the frame missing
      continue;
    }
    CanFrame frame = m.sender.Begin();
    bool encodable = true;
    for (const auto& [index, field] : m.fields)
      encodable &= m.sender.Set(frame, index, y.*field) != EncodeStatus::kNotFinite;
    if (!encodable) {
      ++unsent_;  // a NaN sensor value: the receiver sees the frame missing, never a made-up value
      continue;
    }
    Send(m.sender, frame);
  }
}

bool PlantBusEndpoint::SendReference(const emulator::ReferenceSample& r) {
  std::vector<CanFrame> frames;
  for (ReferenceMessage& m : references_) {
    CanFrame frame = m.sender.Begin();
    for (const auto& [index, field] : m.fields) {
      if (m.sender.Set(frame, index, r.*field) == EncodeStatus::kNotFinite) {
        unsent_ += references_.size();  // a NaN target: none of the reference goes out, never half of it
        return false;
      }
    }
    frames.push_back(frame);
  }
  for (std::size_t i = 0; i < frames.size(); ++i) Send(references_[i].sender, frames[i]);
  return true;
}

void PlantBusEndpoint::SendStatus(const PlantStatus& s) {
  CanFrame frame = status_.Begin();
  SetStatusField(status_, frame, "step", s.step);
  SetStatusField(status_, frame, "mode", static_cast<int>(s.mode));
  SetStatusField(status_, frame, "state", static_cast<int>(s.state));
  SetStatusField(status_, frame, "watchdog_tripped", s.watchdog_tripped);
  SetStatusField(status_, frame, "overrun", s.overrun);
  SetStatusField(status_, frame, "fault_active", s.fault_active);
  SetStatusField(status_, frame, "reference_sent", s.reference_sent);
  SetStatusField(status_, frame, "accuracy_warning", s.accuracy_warning);
  SetStatusField(status_, frame, "corner_crossed", s.corner_crossed);
  Send(status_, frame);
}

void PlantBusEndpoint::SendDiagnostics(std::uint64_t overruns) {
  CanFrame frame = diagnostics_.Begin();
  const RejectionCounts& r = rejections();
  // EncodeSignal saturates at the signals' 255.
  SetStatusField(diagnostics_, frame, "rejected_length", r[RejectReason::kWrongLength]);
  SetStatusField(diagnostics_, frame, "rejected_crc", r[RejectReason::kBadCrc]);
  SetStatusField(diagnostics_, frame, "rejected_counter", r[RejectReason::kBadCounter]);
  SetStatusField(diagnostics_, frame, "rejected_range", r[RejectReason::kOutOfRange]);
  SetStatusField(diagnostics_, frame, "rejected_unknown_id", r[RejectReason::kUnknownId]);
  SetStatusField(diagnostics_, frame, "overruns", overruns);
  Send(diagnostics_, frame);
}

void PlantBusEndpoint::OnFrame(const CanFrame& frame) {
  const FrameValidator::Result r = validator_.Check(frame);
  if (r.rejected || r.message == nullptr) return;
  if (r.message == &command_) {
    emulator::ValveInputs u;
    for (const auto& [name, field] : kCommandSignals) u.*field = Value(command_, frame, name);
    received_.command = u;
  } else if (r.message == &setpoint_) {
    emulator::SpoolSetpoints s;
    for (const auto& [name, field] : kSetpointSignals) s.*field = Value(setpoint_, frame, name);
    received_.setpoints = s;
  } else if (r.message == &tick_) {
    received_.ticks.push_back(static_cast<std::uint32_t>(Value(tick_, frame, "step")));
  } else if (r.message == &control_) {
    received_.controls.push_back(static_cast<ControlCommand>(static_cast<int>(Value(control_, frame, "command"))));
  } else if (r.message == &fault_command_) {
    received_.faults.push_back({static_cast<int>(Value(fault_command_, frame, "fault")),
                                static_cast<int>(Value(fault_command_, frame, "action")) == 1});
  }
}

PlantBusEndpoint::Received PlantBusEndpoint::Take() {
  Received out = std::move(received_);
  received_ = Received{};
  return out;
}

ControllerBusEndpoint::ControllerBusEndpoint(CanController& can, bool fd_packing, const BusSchema& schema)
    : can_(can),
      validator_(schema),
      status_(schema.Message("Status")),
      command_(schema.Message("ValveCommand")),
      setpoint_(schema.Message("ValveSetpoint")),
      tick_(schema.Message("Tick")),
      control_(schema.Message("Control")),
      fault_command_(schema.Message("FaultCommand")) {
  validator_.AcceptOnlyFrom(kPlantNode);
  for (auto& [message, fields] : SensorLayout(schema, fd_packing)) sensors_.push_back({message, std::move(fields)});
  for (auto& [message, fields] : ReferenceLayout(schema, fd_packing))
    references_.push_back({message, std::move(fields)});
  can_.AddFrameHandler([this](const CanFrame& frame) { OnFrame(frame); });
}

void ControllerBusEndpoint::Send(MessageSender& sender, CanFrame& frame) {
  sender.Finish(frame);
  if (can_.Send(frame) != SendStatus::kSent) ++send_drops_;
}

template <class T, class Table>
void ControllerBusEndpoint::SendValues(MessageSender& sender, const T& values, const Table& table) {
  CanFrame frame = sender.Begin();
  bool encodable = true;
  for (const auto& [name, field] : table) {
    encodable &= sender.Set(frame, sender.spec().SignalIndex(name), values.*field) != EncodeStatus::kNotFinite;
  }
  if (!encodable) {
    ++unsent_;
    return;
  }
  Send(sender, frame);
}

void ControllerBusEndpoint::SendCommand(const emulator::ValveInputs& u) { SendValues(command_, u, kCommandSignals); }

void ControllerBusEndpoint::SendSetpoints(const emulator::SpoolSetpoints& s) {
  SendValues(setpoint_, s, kSetpointSignals);
}

void ControllerBusEndpoint::SendTick(std::uint32_t step) {
  CanFrame frame = tick_.Begin();
  SetStatusField(tick_, frame, "step", step);
  Send(tick_, frame);
}

void ControllerBusEndpoint::SendFaultCommand(const FaultCommand& command) {
  CanFrame frame = fault_command_.Begin();
  SetStatusField(fault_command_, frame, "action", command.start ? 1 : 2);
  SetStatusField(fault_command_, frame, "fault", command.fault);
  Send(fault_command_, frame);
}

void ControllerBusEndpoint::SendControl(ControlCommand command) {
  CanFrame frame = control_.Begin();
  SetStatusField(control_, frame, "command", static_cast<int>(command));
  Send(control_, frame);
}

void ControllerBusEndpoint::OnFrame(const CanFrame& frame) {
  const FrameValidator::Result r = validator_.Check(frame);
  if (r.rejected || r.message == nullptr) return;
  if (r.message == &status_) {
    Sample sample;
    sample.status.step = static_cast<std::uint32_t>(Value(status_, frame, "step"));
    sample.status.mode = static_cast<RunMode>(static_cast<int>(Value(status_, frame, "mode")));
    sample.status.state = static_cast<PlantRunState>(static_cast<int>(Value(status_, frame, "state")));
    sample.status.watchdog_tripped = Value(status_, frame, "watchdog_tripped") != 0;
    sample.status.overrun = Value(status_, frame, "overrun") != 0;
    sample.status.fault_active = Value(status_, frame, "fault_active") != 0;
    sample.status.reference_sent = Value(status_, frame, "reference_sent") != 0;
    sample.status.accuracy_warning = Value(status_, frame, "accuracy_warning") != 0;
    sample.status.corner_crossed = Value(status_, frame, "corner_crossed") != 0;
    sample.measurement = current_;
    const bool reference_complete = reference_mask_ == (1U << references_.size()) - 1;
    if (sample.status.reference_sent && reference_complete) sample.reference = current_reference_;
    sample.complete =
        received_mask_ == (1U << sensors_.size()) - 1 && (!sample.status.reference_sent || reference_complete);
    received_mask_ = 0;
    reference_mask_ = 0;
    samples_.push_back(sample);
    return;
  }
  for (std::size_t m = 0; m < references_.size(); ++m) {
    if (r.message != references_[m].spec) continue;
    for (const auto& [index, field] : references_[m].fields) {
      current_reference_.*field =
          DecodeSignal(references_[m].spec->signals[static_cast<std::size_t>(index)], frame.data.data());
    }
    reference_mask_ |= 1U << m;
  }
  for (std::size_t m = 0; m < sensors_.size(); ++m) {
    if (r.message != sensors_[m].spec) continue;
    round_trip_.Arrived();
    for (const auto& [index, field] : sensors_[m].fields) {
      current_.*field = DecodeSignal(sensors_[m].spec->signals[static_cast<std::size_t>(index)], frame.data.data());
    }
    received_mask_ |= 1U << m;
  }
}

void ControllerBusEndpoint::ResetForNextRun() {
  validator_.ResetSequences();
  received_mask_ = 0;
  reference_mask_ = 0;
  current_ = {};
  current_reference_ = {};
  samples_.clear();
}

std::vector<ControllerBusEndpoint::Sample> ControllerBusEndpoint::TakeSamples() {
  std::vector<Sample> out = std::move(samples_);
  samples_.clear();
  return out;
}

}  // namespace hehpa::io_bridge
