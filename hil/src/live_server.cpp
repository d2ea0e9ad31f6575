// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/live_server.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/channels.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/live.h"
#include "hehpa/hil/live_protocol.h"
#include "hehpa/hil/trace_file.h"
#include "websocket_server.h"

namespace hehpa::hil {

namespace embedded {
std::string_view LivePanelHtml();
std::string_view LivePanelScript();
std::string_view UplotScript();
std::string_view UplotStyle();
}  // namespace embedded

namespace {

using json = nlohmann::ordered_json;
using websocket::ClientId;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr const char* kFaultTopic = "/fault_command";
constexpr std::size_t kRingSamples = 1024;          // 20 s of samples at 50 Hz
constexpr std::size_t kCommandSlots = 64;           // fault commands waiting for the plant
constexpr std::size_t kMaxUnsentBytes = 256 << 10;  // a client further behind misses messages
constexpr long kPumpMs = 10;

// A fixed-size single-producer single-consumer ring: Push and Pop never block or allocate.
template <class T>
class Ring {
 public:
  explicit Ring(std::size_t capacity) : slots_(capacity + 1) {}
  bool Push(const T& value) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = (head + 1) % slots_.size();
    if (next == tail_.load(std::memory_order_acquire)) return false;
    slots_[head] = value;
    head_.store(next, std::memory_order_release);
    return true;
  }
  bool Pop(T& value) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    value = slots_[tail];
    tail_.store((tail + 1) % slots_.size(), std::memory_order_release);
    return true;
  }

 private:
  std::vector<T> slots_;
  std::atomic<std::size_t> head_{0}, tail_{0};
};

// A number a channel carries: its name, unit, description and where it comes from.
struct NumberField {
  std::string name, unit, description;
  std::function<double(const LiveSample&)> value;
};

struct Channel {
  int id = 0;
  std::string topic, schema_name, description;
  std::vector<NumberField> numbers;
  json other_properties = json::object();                   // fields that are no numbers, with their schema
  std::function<void(const LiveSample&, json&)> add_other;  // fills them
};

json NumberSchema(const std::string& description, const std::string& unit, bool nullable = false) {
  json s = {{"type", nullable ? json::array({"number", "null"}) : json("number")}};
  s["description"] = unit.empty() || unit == "-" ? description : description + " [" + unit + "]";
  return s;
}

json ChannelSchema(const Channel& c) {
  json properties = {{"t", NumberSchema("the run's time", "s")},
                     {"k", {{"type", "integer"}, {"description", "the plant step"}}}};
  for (const NumberField& f : c.numbers) properties[f.name] = NumberSchema(f.description, f.unit, true);
  for (const auto& [name, schema] : c.other_properties.items()) properties[name] = schema;
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"title", c.schema_name},
          {"description", c.description},
          {"type", "object"},
          {"properties", properties}};
}

const TraceColumn& Column(const std::string& name) {
  for (const TraceColumn& c : TraceColumns()) {
    if (c.name == name) return c;
  }
  throw emulator::SetupError("live view: no trace column " + name);  // a list below names a column that is gone
}

// Trace columns, by name: the values the trace holds for the same row.
std::vector<NumberField> FromTrace(std::initializer_list<const char*> names) {
  std::vector<NumberField> fields;
  for (const char* name : names) {
    const TraceColumn& c = Column(name);
    fields.push_back({c.name, c.unit, c.description, [&c](const LiveSample& s) { return c.value(s.row); }});
  }
  return fields;
}

std::string StateName(const LiveSample& s) { return s.safe_state ? "safe_state" : "running"; }

std::vector<Channel> MakeChannels(const LiveOptions& options) {
  std::vector<Channel> channels;
  const auto add = [&](std::string topic, std::string schema, std::string description) -> Channel& {
    Channel& c = channels.emplace_back();
    c.id = static_cast<int>(channels.size());
    c.topic = std::move(topic);
    c.schema_name = std::move(schema);
    c.description = std::move(description);
    return c;
  };
  Channel& sensors = add("/sensors", "hehpa.Sensors", "what the sensors deliver to the controller");
  for (std::size_t i = 0; i < emulator::kSensorChannelCount; ++i) {
    const emulator::SensorChannel& ch = emulator::kSensorChannels[i];
    sensors.numbers.push_back({ch.name, ch.unit, ReadingDescription(ch), [i](const LiveSample& s) {
                                 return s.row.measurement.*emulator::kSensorChannels[i].field;
                               }});
  }
  sensors.other_properties["dropped"] = {
      {"type", "array"}, {"items", {{"type", "string"}}}, {"description", "channels that delivered nothing"}};
  sensors.add_other = [](const LiveSample& s, json& m) {
    json dropped = json::array();
    for (std::size_t i = 0; i < emulator::kSensorChannelCount; ++i) {
      if ((s.dropped & emulator::ChannelBit(i)) != 0) dropped.push_back(emulator::kSensorChannels[i].name);
    }
    m["dropped"] = dropped;
  };
  add("/state", "hehpa.State", "the plant's true state and outputs").numbers = FromTrace(
      {"x_P", "v_P", "a_P", "x_SV", "dx_SV", "p_B", "p_S", "x_PC", "dx_PC", "Phi_D", "p_P", "q_A", "q_B", "q_PC"});
  add("/valves", "hehpa.Valves", "the valve voltages applied").numbers = FromTrace({"u_s", "u_PC"});
  add("/reference", "hehpa.Reference", "the profile's targets").numbers = FromTrace({"a_T", "v_T", "x_T"});
  add("/controller", "hehpa.Controller", "the in-process controller's targets (null for a controller on a bus)")
      .numbers = FromTrace({"p_BT", "dp_BT", "chi_SVT", "chi_SVT_cmd", "chi_PCT", "chi_PCT_cmd"});
  Channel& status = add("/status", "hehpa.Status", "the run's state");
  status.other_properties = {
      {"state",
       {{"type", "string"},
        {"enum", {"running", "safe_state", "stopped", "interrupted", "overrun", "solver_failure"}},
        {"description", "safe_state: the valves de-energised (watchdog); the last four end the run"}}},
      {"cycle", {{"type", "integer"}, {"description", "the I/O cycle"}}}};
  status.add_other = [](const LiveSample& s, json& m) {
    m["state"] = StateName(s);
    m["cycle"] = s.cycle;
  };
  Channel& diagnostics = add("/diagnostics", "hehpa.Diagnostics", "the bus's rejected frames and the watchdog");
  json rejection_schema = {{"type", "object"}, {"description", "frames or samples rejected, by reason"}};
  for (int r = 0; r < io_bridge::kRejectReasonCount; ++r) {
    rejection_schema["properties"][std::string(io_bridge::ToString(static_cast<io_bridge::RejectReason>(r)))] = {
        {"type", "integer"}};
  }
  diagnostics.other_properties = {
      {"on_bus", {{"type", "boolean"}, {"description", "the controller is on a bus (run), not in-process"}}},
      {"rejected", rejection_schema},
      {"rejected_total", {{"type", "integer"}}},
      {"watchdog_trips", {{"type", "integer"}, {"description", "times the command watchdog tripped"}}}};
  diagnostics.add_other = [](const LiveSample& s, json& m) {
    m["on_bus"] = s.counters.on_bus;
    json by_reason = json::object();
    for (int r = 0; r < io_bridge::kRejectReasonCount; ++r) {
      by_reason[std::string(io_bridge::ToString(static_cast<io_bridge::RejectReason>(r)))] =
          s.counters.rejections.by_reason[static_cast<std::size_t>(r)];
    }
    m["rejected"] = by_reason;
    m["rejected_total"] = s.counters.rejections.total();
    m["watchdog_trips"] = s.counters.watchdog_trips;
  };
  Channel& faults = add("/faults", "hehpa.Faults", "the scenario's faults acting over this step");
  faults.other_properties = {
      {"mask", {{"type", "integer"}, {"description", "bit i: the scenario's fault i acts (the trace's faults)"}}},
      {"active", {{"type", "array"}, {"items", {{"type", "string"}}}, {"description", "their names"}}}};
  std::vector<std::string> names;
  for (const LiveFault& f : options.faults) names.push_back(f.name);
  faults.add_other = [names](const LiveSample& s, json& m) {
    m["mask"] = s.row.faults;
    json active = json::array();
    for (std::size_t i = 0; i < names.size() && i < 64; ++i) {
      if ((s.row.faults >> i) & 1U) active.push_back(names[i]);
    }
    m["active"] = active;
  };
  Channel& realtime = add("/realtime", "hehpa.Realtime", "the real-time pacer's figures (null when not paced)");
  realtime.numbers = {
      {"wake_latency_us", "us", "this cycle's wake-up lateness",
       [](const LiveSample& s) { return s.wake_latency_ns < 0 ? NAN : static_cast<double>(s.wake_latency_ns) / 1e3; }},
      {"execution_us", "us", "the previous cycle's execution time",
       [](const LiveSample& s) { return s.execution_ns < 0 ? NAN : static_cast<double>(s.execution_ns) / 1e3; }},
      {"overruns", "-", "deadlines missed so far",
       [](const LiveSample& s) { return static_cast<double>(s.overruns); }}};
  return channels;
}

void PutLittleEndian(std::string& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

// Equal, in a time that does not depend on where they differ.
bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char diff = 0;
  for (std::size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

class LiveServer final : public LiveView {
 public:
  explicit LiveServer(const LiveOptions& options)
      : options_(options),
        channels_(MakeChannels(options)),
        every_(std::max<std::int64_t>(1, std::llround(1e9 / (options.rate_hz * static_cast<double>(options.io_ns))))),
        samples_(kRingSamples),
        commands_(kCommandSlots) {
    for (const Channel& c : channels_) status_channel_ = c.topic == "/status" ? c.id : status_channel_;
    websocket::Handlers handlers;
    handlers.open = [this](ClientId c) { Open(c); };
    handlers.close = [this](ClientId c) { clients_.erase(c); };
    handlers.message = [this](ClientId c, const std::string& payload, bool binary) { Receive(c, payload, binary); };
    handlers.http = [](const std::string& method, const std::string& target) { return ServeFile(method, target); };
    try {
      server_ = std::make_unique<websocket::Server>(options.bind, options.port, kSubprotocol, std::move(handlers));
    } catch (const std::runtime_error& e) {
      throw emulator::ConfigError("--live " + std::to_string(options.port) + " (--live-bind " + options.bind +
                                  "): " + e.what());
    }
    SchedulePump();
    thread_ = std::thread([this] { server_->Run(); });
  }

  ~LiveServer() override { Finish("stopped"); }
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  int port() const override { return server_->port(); }

  bool Due(std::int64_t cycle) const override { return cycle % every_ == 0; }

  void Publish(const LiveSample& sample) override {
    if (samples_.Push(sample)) {
      published_.fetch_add(1, std::memory_order_relaxed);
    } else {
      dropped_handoff_.fetch_add(1, std::memory_order_relaxed);
    }
  }

  bool TakeFaultCommand(io_bridge::FaultCommand& command) override {
    if (!commands_.Pop(command)) return false;
    taken_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }

  void Finish(const std::string& state) override {
    {
      std::lock_guard lock(finish_mutex_);
      if (!finish_requested_.load()) {
        final_state_ = state;
        finish_requested_.store(true, std::memory_order_release);
      }
    }
    std::lock_guard lock(join_mutex_);
    if (thread_.joinable()) thread_.join();
  }

  json Statistics() const override {
    return {{"port", server_->port()},
            {"bind", options_.bind},
            {"rate_hz", options_.rate_hz},
            {"every_io_cycles", every_},
            {"samples", published_.load()},
            {"dropped_at_handoff", dropped_handoff_.load()},
            {"dropped_for_slow_clients", dropped_client_.load()},
            {"clients", clients_seen_.load()},
            {"fault_commands", taken_.load()},
            {"fault_commands_refused", refused_.load()}};
  }

 private:
  struct Client {
    std::map<std::uint32_t, int> subscriptions;  // subscription id -> channel id
    std::set<std::uint32_t> fault_channels;      // client channels advertised as /fault_command
  };

  void Open(ClientId c) {
    clients_[c] = {};
    clients_seen_.fetch_add(1, std::memory_order_relaxed);
    json faults = json::array();
    for (const LiveFault& f : options_.faults) {
      faults.push_back({{"index", f.index}, {"name", f.name}, {"kind", f.kind}, {"bus_trigger", f.bus_trigger}});
    }
    SendText(c, {{"op", "serverInfo"},
                 {"name", options_.name},
                 {"capabilities", {"clientPublish", "time"}},
                 {"supportedEncodings", {"json"}},
                 {"metadata",
                  {{"faults", faults.dump()},
                   {"step_ns", std::to_string(options_.step_ns)},
                   {"rate_hz", emulator::FormatNumber(options_.rate_hz)},
                   {"fault_topic", kFaultTopic}}},
                 {"sessionId", session_id_}});
    json advertised = json::array();
    for (const Channel& ch : channels_) {
      advertised.push_back({{"id", ch.id},
                            {"topic", ch.topic},
                            {"encoding", "json"},
                            {"schemaName", ch.schema_name},
                            {"schema", ChannelSchema(ch).dump()},
                            {"schemaEncoding", "jsonschema"}});
    }
    SendText(c, {{"op", "advertise"}, {"channels", advertised}});
    if (!started_) SendStatus(c, 0, "waiting: the run has not started yet");
  }

  void SendText(ClientId c, const json& message) { server_->Send(c, message.dump(), /*binary=*/false); }

  void SendStatus(ClientId c, int level, const std::string& message) {
    SendText(c, {{"op", "status"}, {"level", level}, {"message", message}});
  }

  void Receive(ClientId c, const std::string& payload, bool binary) {
    const auto it = clients_.find(c);
    if (it == clients_.end()) return;
    Client& client = it->second;
    if (binary) {
      const live_protocol::ClientData data = live_protocol::ParseClientBinary(payload);
      if (!data.error.empty()) {
        SendStatus(c, 2, data.error);
      } else if (!client.fault_channels.contains(data.channel)) {
        SendStatus(c, 2, "client channel " + std::to_string(data.channel) + " was not advertised as " + kFaultTopic);
      } else {
        TakeCommand(c, data.payload);
      }
      return;
    }
    const live_protocol::ClientText text = live_protocol::ParseClientText(payload);
    if (!text.error.empty()) {
      SendStatus(c, 2, text.error);
    } else if (text.op == "subscribe") {
      for (const live_protocol::Subscription& sub : text.subscribe) {
        if (sub.channel < 1 || sub.channel > static_cast<std::int64_t>(channels_.size())) {
          SendStatus(c, 1, "subscribe: no channel " + std::to_string(sub.channel));
        } else {
          client.subscriptions[sub.id] = static_cast<int>(sub.channel);
        }
      }
    } else if (text.op == "unsubscribe") {
      for (const std::uint32_t id : text.ids) client.subscriptions.erase(id);
    } else if (text.op == "advertise") {
      for (const live_protocol::ClientChannel& ch : text.advertise) {
        if (ch.topic == kFaultTopic && ch.encoding == "json") {
          client.fault_channels.insert(ch.id);
        } else {
          SendStatus(c, 1, std::string("advertise: only ") + kFaultTopic + " (json) is taken, not " + ch.topic);
        }
      }
    } else if (text.op == "unadvertise") {
      for (const std::uint32_t id : text.ids) client.fault_channels.erase(id);
    } else {
      SendStatus(c, 1, "op " + text.op + " is not supported by this server");
    }
  }

  void TakeCommand(ClientId c, const std::string& payload) {
    const live_protocol::FaultRequest request = live_protocol::ParseFaultRequest(payload);
    const auto refuse = [&](const std::string& why) {
      refused_.fetch_add(1, std::memory_order_relaxed);
      SendStatus(c, 2, "fault command refused: " + why);
    };
    if (!request.error.empty()) {
      refuse(request.error);
      return;
    }
    if (!SameToken(request.token, options_.token)) {
      refuse("a valid token is needed (hehpa-emu printed it when the run started); without it a client only watches");
      return;
    }
    if (request.fault < 0 || request.fault >= static_cast<std::int64_t>(options_.faults.size()) ||
        !options_.faults[static_cast<std::size_t>(request.fault)].bus_trigger) {
      refuse("the scenario has no fault " + std::to_string(request.fault) + " with trigger: bus");
      return;
    }
    if (!commands_.Push({static_cast<int>(request.fault), request.start})) {
      refuse("too many commands wait for the plant");
      return;
    }
    SendStatus(c, 0,
               "fault " + std::to_string(request.fault) + " (" +
                   options_.faults[static_cast<std::size_t>(request.fault)].name +
                   "): " + (request.start ? "start" : "stop") + " sent; it acts from the plant's next step");
  }

  static websocket::HttpReply ServeFile(const std::string& method, const std::string& target) {
    const std::string resource = target.substr(0, target.find('?'));
    struct File {
      const char* path;
      const char* type;
      std::string_view (*body)();
    };
    static constexpr File kFiles[] = {{"/", "text/html; charset=utf-8", embedded::LivePanelHtml},
                                      {"/index.html", "text/html; charset=utf-8", embedded::LivePanelHtml},
                                      {"/panel.js", "text/javascript; charset=utf-8", embedded::LivePanelScript},
                                      {"/uPlot.iife.min.js", "text/javascript; charset=utf-8", embedded::UplotScript},
                                      {"/uPlot.min.css", "text/css; charset=utf-8", embedded::UplotStyle}};
    for (const File& f : kFiles) {
      if (resource == f.path && method == "GET") return {200, f.type, std::string(f.body())};
    }
    return {404, "text/plain; charset=utf-8", "not found: the panel is at /\n"};
  }

  void SchedulePump() {
    server_->After(kPumpMs, [this] { Pump(); });
  }

  // Sends every sample waiting in the ring to the clients subscribed to each channel.
  void Pump() {
    LiveSample sample;
    while (samples_.Pop(sample)) {
      const auto timestamp = static_cast<std::uint64_t>(sample.row.k * options_.step_ns);
      std::string time_message(1, '\x02');
      PutLittleEndian(time_message, timestamp, 8);
      for (const auto& [c, client] : clients_) {
        if (Writable(c)) server_->Send(c, time_message, /*binary=*/true);
      }
      for (const Channel& ch : channels_) {
        std::string body;  // made once, for the first subscriber
        for (const auto& [c, client] : clients_) {
          for (const auto& [subscription, channel] : client.subscriptions) {
            if (channel != ch.id || !Writable(c)) continue;
            if (body.empty()) body = Message(ch, sample);
            SendData(c, subscription, timestamp, body);
          }
        }
      }
      last_timestamp_ = timestamp;
      started_ = true;
    }
    if (finish_requested_.load(std::memory_order_acquire)) {
      EndRun();
      return;
    }
    SchedulePump();
  }

  static std::string Message(const Channel& ch, const LiveSample& sample) {
    json m = {{"t", sample.row.t}, {"k", sample.row.k}};
    for (const NumberField& f : ch.numbers) {
      const double v = f.value(sample);
      m[f.name] = std::isfinite(v) ? json(v) : json(nullptr);
    }
    if (ch.add_other) ch.add_other(sample, m);
    return m.dump();
  }

  void SendData(ClientId c, std::uint32_t subscription, std::uint64_t timestamp, const std::string& body) {
    std::string message(1, '\x01');
    PutLittleEndian(message, subscription, 4);
    PutLittleEndian(message, timestamp, 8);
    message += body;
    server_->Send(c, message, /*binary=*/true);
  }

  // A client more than kMaxUnsentBytes behind misses this message (counted).
  bool Writable(ClientId c) {
    const std::size_t unsent = server_->Unsent(c);
    if (unsent == std::numeric_limits<std::size_t>::max()) return false;  // closing
    if (unsent > kMaxUnsentBytes) {
      dropped_client_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    return true;
  }

  // The run has ended: one last /status, then the connections close and the server stops.
  void EndRun() {
    std::string state;
    {
      std::lock_guard lock(finish_mutex_);
      state = final_state_;
    }
    for (const auto& [c, client] : clients_) {
      for (const auto& [subscription, channel] : client.subscriptions) {
        if (channel == status_channel_ && Writable(c)) {
          SendData(c, subscription, last_timestamp_, json{{"state", state}}.dump());
        }
      }
      SendStatus(c, 0, "the run has ended: " + state);
    }
    server_->CloseAll("the run has ended");
    // Close frames out, then stop whatever is left (a client that never answers the close).
    server_->After(500, [this] { server_->Stop(); });
  }

  LiveOptions options_;
  std::vector<Channel> channels_;
  int status_channel_ = 0;
  std::int64_t every_;
  Ring<LiveSample> samples_;
  Ring<io_bridge::FaultCommand> commands_;
  std::string session_id_ = std::to_string(std::chrono::system_clock::now().time_since_epoch().count());
  std::unique_ptr<websocket::Server> server_;
  std::map<ClientId, Client> clients_;  // the server's thread only, as last_timestamp_
  std::uint64_t last_timestamp_ = 0;
  bool started_ = false;  // a sample has gone out
  std::thread thread_;
  std::mutex finish_mutex_, join_mutex_;
  std::atomic<bool> finish_requested_{false};
  std::string final_state_;
  std::atomic<std::uint64_t> published_{0}, dropped_handoff_{0}, dropped_client_{0}, clients_seen_{0}, taken_{0},
      refused_{0};
};

}  // namespace

void RegisterLiveServer() {
  RegisterLiveView(
      [](const LiveOptions& options) -> std::unique_ptr<LiveView> { return std::make_unique<LiveServer>(options); });
}

}  // namespace hehpa::hil
