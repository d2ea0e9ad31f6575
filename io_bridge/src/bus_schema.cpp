// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/bus_schema.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"

namespace hehpa::io_bridge {
namespace embedded {
std::string_view BusSchemaJson();  // generated from io_bridge/bus_schema.json
}  // namespace embedded

namespace {

using json = nlohmann::ordered_json;

std::int64_t RawLimit(bool is_signed, int length, bool upper) {
  if (length >= 64) {
    return upper ? std::numeric_limits<std::int64_t>::max()
                 : (is_signed ? std::numeric_limits<std::int64_t>::min() : 0);
  }
  if (!is_signed) return upper ? (std::int64_t{1} << length) - 1 : 0;
  return upper ? (std::int64_t{1} << (length - 1)) - 1 : -(std::int64_t{1} << (length - 1));
}

void Require(bool ok, const std::string& where, const std::string& what) {
  if (!ok) throw emulator::ConfigError("bus schema: " + where + ": " + what);
}

SignalSpec ParseSignal(const json& j, const std::string& where_message) {
  SignalSpec s;
  s.name = j.at("name").get<std::string>();
  const std::string where = where_message + " signal " + s.name;
  s.start_bit = j.at("start_bit").get<int>();
  s.length = j.at("length").get<int>();
  const std::string order = j.at("byte_order").get<std::string>();
  Require(order == "little_endian", where, "byte_order '" + order + "' (only little_endian is used)");
  s.little_endian = true;
  s.is_signed = j.at("signed").get<bool>();
  s.factor = j.at("factor").get<double>();
  s.offset = j.at("offset").get<double>();
  s.min = j.at("min").get<double>();
  s.max = j.at("max").get<double>();
  s.unit = j.at("unit").get<std::string>();
  s.comment = j.value("comment", "");
  if (j.contains("values")) {
    for (const auto& [raw, label] : j.at("values").items())
      s.values.emplace_back(std::stoll(raw), label.get<std::string>());
  }
  Require(s.length >= 1 && s.length <= 64, where, "length " + std::to_string(s.length) + " outside 1..64");
  Require(s.factor > 0 && std::isfinite(s.factor), where, "factor must be positive and finite");
  Require(s.min <= s.max, where, "min above max");
  // The raw values inside [min, max], rounded inwards, must be representable in `length` bits. The
  // arithmetic is the encoder's (double), with a slop for factors like 1e-8 that are not exact in
  // binary: -20 / 1e-8 is -1999999999.9999998, and -20 m must still encode as -2e9 unsaturated.
  const double lo = std::ceil((s.min - s.offset) / s.factor - 1e-6);
  const double hi = std::floor((s.max - s.offset) / s.factor + 1e-6);
  Require(lo >= static_cast<double>(RawLimit(s.is_signed, s.length, false)) &&
              hi <= static_cast<double>(RawLimit(s.is_signed, s.length, true)),
          where,
          "min..max does not fit in " + std::to_string(s.length) + " bits at factor " + std::to_string(s.factor));
  s.raw_min = static_cast<std::int64_t>(lo);
  s.raw_max = static_cast<std::int64_t>(hi);
  return s;
}

}  // namespace

const SignalSpec& MessageSpec::Signal(std::string_view signal_name) const {
  for (const auto& s : signals) {
    if (s.name == signal_name) return s;
  }
  throw std::out_of_range("message " + name + " has no signal " + std::string(signal_name));
}

int MessageSpec::SignalIndex(std::string_view signal_name) const {
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].name == signal_name) return static_cast<int>(i);
  }
  return -1;
}

BusSchema BusSchema::Parse(std::string_view json_text) {
  json document;
  try {
    document = json::parse(json_text);
  } catch (const json::exception& e) {
    throw emulator::ConfigError(std::string("bus schema: not valid JSON: ") + e.what());
  }
  BusSchema schema;
  try {
    schema.name_ = document.at("bus").at("name").get<std::string>();
    schema.nodes_ = document.at("bus").at("nodes").get<std::vector<std::string>>();
    schema.io_cycle_us_ = document.at("bus").at("io_cycle_us").get<int>();
    Require(schema.io_cycle_us_ > 0, "bus", "io_cycle_us must be positive");
    for (const auto& m : document.at("messages")) {
      MessageSpec message;
      message.name = m.at("name").get<std::string>();
      const std::string where = "message " + message.name;
      message.id = m.at("id").get<std::uint32_t>();
      message.length = m.at("length").get<int>();
      message.cycle_time_us = m.at("cycle_time_us").get<int>();
      message.sender = m.at("sender").get<std::string>();
      message.data_id = m.at("data_id").get<std::uint16_t>();
      message.comment = m.value("comment", "");
      message.fd = m.value("fd", false);
      if (m.contains("replaces")) message.replaces = m.at("replaces").get<std::vector<std::string>>();
      Require(message.id <= 0x7FF, where, "id above the 11-bit range");
      if (message.fd) {
        constexpr int kFdLengths[] = {8, 12, 16, 20, 24, 32, 48, 64};
        Require(
            std::find(std::begin(kFdLengths), std::end(kFdLengths), message.length) != std::end(kFdLengths), where,
            "length " + std::to_string(message.length) + " is no CAN FD frame size (8, 12, 16, 20, 24, 32, 48, 64)");
      } else {
        Require(message.length >= 1 && message.length <= 8, where, "length outside 1..8 (classic CAN)");
        Require(message.replaces.empty(), where, "only a CAN FD message replaces others");
      }
      Require(std::find(schema.nodes_.begin(), schema.nodes_.end(), message.sender) != schema.nodes_.end(), where,
              "sender '" + message.sender + "' is not a node");
      for (const auto& s : m.at("signals")) message.signals.push_back(ParseSignal(s, where));
      // The E2E header, and no two signals sharing a bit.
      const auto& crc = message.Signal("E2E_CRC");
      const auto& counter = message.Signal("E2E_Counter");
      Require(crc.start_bit == kCrcByte * 8 && crc.length == 8, where, "E2E_CRC must be byte 0");
      Require(counter.start_bit == kCounterStartBit && counter.length == 4, where, "E2E_Counter must be bits 8..11");
      std::vector<bool> used(static_cast<std::size_t>(message.length) * 8, false);
      for (const auto& s : message.signals) {
        Require(s.start_bit >= 0 && s.start_bit + s.length <= message.length * 8, where,
                "signal " + s.name + " does not fit in " + std::to_string(message.length) + " bytes");
        for (int b = s.start_bit; b < s.start_bit + s.length; ++b) {
          Require(!used[static_cast<std::size_t>(b)], where,
                  "signal " + s.name + " overlaps another at bit " + std::to_string(b));
          used[static_cast<std::size_t>(b)] = true;
        }
      }
      for (const auto& other : schema.messages_) {
        Require(other.id != message.id, where, "id " + std::to_string(message.id) + " also used by " + other.name);
        Require(other.name != message.name, where, "name used twice");
      }
      // What it replaces: classic messages defined before it, of its sender, whose every signal it
      // carries with the same length and scaling (so a run quantizes the same either way).
      for (const std::string& replaced_name : message.replaces) {
        const MessageSpec* replaced = nullptr;
        for (const auto& other : schema.messages_) {
          if (other.name == replaced_name) replaced = &other;
        }
        Require(replaced != nullptr && !replaced->fd && replaced->sender == message.sender, where,
                "replaces '" + replaced_name + "', which is no classic message of " + message.sender + " before it");
        for (std::size_t i = 2; i < replaced->signals.size(); ++i) {
          const SignalSpec& r = replaced->signals[i];
          const int j = message.SignalIndex(r.name);
          Require(j >= 0, where, "does not carry " + replaced_name + "." + r.name);
          const SignalSpec& s = message.signals[static_cast<std::size_t>(j)];
          Require(s.length == r.length && s.is_signed == r.is_signed && s.factor == r.factor && s.offset == r.offset &&
                      s.min == r.min && s.max == r.max,
                  where, "carries " + r.name + " with another length or scaling than " + replaced_name);
        }
      }
      schema.messages_.push_back(std::move(message));
    }
  } catch (const json::exception& e) {
    throw emulator::ConfigError(std::string("bus schema: ") + e.what());
  } catch (const std::out_of_range& e) {
    throw emulator::ConfigError(std::string("bus schema: ") + e.what());
  }
  return schema;
}

const BusSchema& BusSchema::Builtin() {
  static const BusSchema schema = Parse(embedded::BusSchemaJson());
  return schema;
}

const MessageSpec* BusSchema::FindById(std::uint32_t id) const {
  for (const auto& m : messages_) {
    if (m.id == id) return &m;
  }
  return nullptr;
}

const MessageSpec& BusSchema::Message(std::string_view message_name) const {
  for (const auto& m : messages_) {
    if (m.name == message_name) return m;
  }
  throw std::out_of_range("bus schema has no message " + std::string(message_name));
}

}  // namespace hehpa::io_bridge
