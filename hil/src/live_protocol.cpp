// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/live_protocol.h"

#include <limits>

#include <nlohmann/json.hpp>

namespace hehpa::hil::live_protocol {
namespace {

using json = nlohmann::json;

// A whole number in [0, 2^32): subscription and client channel ids.
bool ReadId(const json& object, const char* key, std::uint32_t& out) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_number_unsigned() ||
      it->get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max()) {
    return false;
  }
  out = static_cast<std::uint32_t>(it->get<std::uint64_t>());
  return true;
}

}  // namespace

ClientText ParseClientText(const std::string& payload) {
  ClientText out;
  const json m = json::parse(payload, nullptr, /*allow_exceptions=*/false);
  if (!m.is_object() || !m.contains("op") || !m["op"].is_string() || m["op"].get<std::string>().empty()) {
    out.error = "a text message must be a JSON object with a string \"op\"";
    return out;
  }
  const std::string op = m["op"].get<std::string>();
  const auto list = [&](const char* key) -> const json* {
    const auto it = m.find(key);
    if (it == m.end() || !it->is_array()) {
      out.error = op + ": \"" + key + "\" must be a list";
      return nullptr;
    }
    return &*it;
  };
  if (op == "subscribe") {
    const json* subs = list("subscriptions");
    if (subs == nullptr) return out;
    for (const json& s : *subs) {
      Subscription sub;
      if (!s.is_object() || !ReadId(s, "id", sub.id) || !s.contains("channelId") ||
          !s["channelId"].is_number_integer()) {
        out.error = "subscribe: each subscription needs a whole \"id\" and \"channelId\"";
        return out;
      }
      sub.channel = s["channelId"].get<std::int64_t>();
      out.subscribe.push_back(sub);
    }
  } else if (op == "unsubscribe" || op == "unadvertise") {
    const json* ids = list(op == "unsubscribe" ? "subscriptionIds" : "channelIds");
    if (ids == nullptr) return out;
    for (const json& id : *ids) {
      if (!id.is_number_unsigned() || id.get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max()) {
        out.error = op + ": ids are whole numbers below 2^32";
        return out;
      }
      out.ids.push_back(static_cast<std::uint32_t>(id.get<std::uint64_t>()));
    }
  } else if (op == "advertise") {
    const json* channels = list("channels");
    if (channels == nullptr) return out;
    for (const json& c : *channels) {
      ClientChannel channel;
      if (!c.is_object() || !ReadId(c, "id", channel.id) || !c.contains("topic") || !c["topic"].is_string()) {
        out.error = "advertise: each channel needs a whole \"id\" and a string \"topic\"";
        return out;
      }
      channel.topic = c["topic"].get<std::string>();
      if (c.contains("encoding") && c["encoding"].is_string()) channel.encoding = c["encoding"].get<std::string>();
      out.advertise.push_back(channel);
    }
  }
  out.op = op;  // another op: the caller says it is not supported
  return out;
}

ClientData ParseClientBinary(const std::string& message) {
  ClientData out;
  if (message.size() < 5 || message[0] != 0x01) {
    out.error = "binary message: only Client Message Data (opcode 0x01, then a 4-byte channel id) is taken";
    return out;
  }
  for (std::size_t i = 0; i < 4; ++i) {
    out.channel |= static_cast<std::uint32_t>(static_cast<unsigned char>(message[1 + i])) << (8 * i);
  }
  out.payload = message.substr(5);
  return out;
}

FaultRequest ParseFaultRequest(const std::string& payload) {
  FaultRequest out;
  const json m = json::parse(payload, nullptr, /*allow_exceptions=*/false);
  if (!m.is_object() || !m.contains("fault") || !m["fault"].is_number_integer() ||
      (m.contains("start") && !m["start"].is_boolean()) || (m.contains("token") && !m["token"].is_string())) {
    out.error = "expected {\"fault\": index, \"start\": true|false, \"token\": \"...\"}";
    return out;
  }
  out.fault = m["fault"].get<std::int64_t>();
  out.start = m.value("start", true);
  if (m.contains("token")) out.token = m["token"].get<std::string>();
  return out;
}

}  // namespace hehpa::hil::live_protocol
