// SPDX-License-Identifier: Apache-2.0
// The live view's server in-process, with this thread as the plant's: samples through the ring to a
// subscribed client, a fault command from the client back to the plant (refused without the token),
// the panel over HTTP, the end of the run. Built under ThreadSanitizer too: the two hand-offs are
// the threads' only shared data. The client is a minimal RFC 6455 one over a plain socket, so the
// test needs nothing but the server.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <optional>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "hehpa/hil/live.h"
#include "hehpa/hil/live_server.h"

namespace hehpa::hil {
namespace {

using json = nlohmann::json;

class RawClient {
 public:
  explicit RawClient(int port) {
    fd_ = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<std::uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    timeval timeout{5, 0};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
    connected_ = connect(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) == 0;
  }
  ~RawClient() { close(fd_); }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;

  bool connected() const { return connected_; }

  // The response's head and as much of its body as came with it.
  std::string Request(const std::string& request) {
    Write(request);
    std::string response;
    char buffer[65536];
    while (response.find("\r\n\r\n") == std::string::npos) {
      const ssize_t n = read(fd_, buffer, sizeof buffer);
      if (n <= 0) break;
      response.append(buffer, static_cast<std::size_t>(n));
    }
    pending_ = response.substr(std::min(response.size(), response.find("\r\n\r\n") + 4));
    return response;
  }

  std::string Upgrade(const std::string& subprotocol) {
    return Request(
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
        (subprotocol.empty() ? "" : "Sec-WebSocket-Protocol: " + subprotocol + "\r\n") + "\r\n");
  }

  // A masked frame, as a client must send (opcode 1 text, 2 binary).
  void Send(int opcode, const std::string& payload) {
    std::string frame(1, static_cast<char>(0x80 | opcode));
    if (payload.size() < 126) {
      frame.push_back(static_cast<char>(0x80 | payload.size()));
    } else {
      frame.push_back(static_cast<char>(0x80 | 126));
      frame.push_back(static_cast<char>(payload.size() >> 8));
      frame.push_back(static_cast<char>(payload.size() & 0xFF));
    }
    const char mask[4] = {0x12, 0x34, 0x56, 0x78};
    frame.append(mask, 4);
    for (std::size_t i = 0; i < payload.size(); ++i) frame.push_back(static_cast<char>(payload[i] ^ mask[i % 4]));
    Write(frame);
  }

  struct Frame {
    int opcode = 0;
    std::string payload;
  };
  // The next frame, or nothing when the socket ends or times out.
  std::optional<Frame> Receive() {
    if (!Fill(2)) return std::nullopt;
    const int opcode = pending_[0] & 0x0F;
    std::size_t length = static_cast<unsigned char>(pending_[1]) & 0x7F;
    std::size_t header = 2;
    if (length == 126) {
      if (!Fill(4)) return std::nullopt;
      length = (static_cast<std::size_t>(static_cast<unsigned char>(pending_[2])) << 8) |
               static_cast<unsigned char>(pending_[3]);
      header = 4;
    } else if (length == 127) {
      if (!Fill(10)) return std::nullopt;
      length = 0;
      for (int i = 2; i < 10; ++i)
        length = (length << 8) | static_cast<unsigned char>(pending_[static_cast<std::size_t>(i)]);
      header = 10;
    }
    if (!Fill(header + length)) return std::nullopt;
    Frame f{opcode, pending_.substr(header, length)};
    pending_.erase(0, header + length);
    return f;
  }

  // The next text message whose op is `op`.
  std::optional<json> ReceiveOp(const std::string& op) {
    while (const std::optional<Frame> f = Receive()) {
      if (f->opcode != 1) continue;
      json m = json::parse(f->payload);
      if (m.value("op", "") == op) return m;
    }
    return std::nullopt;
  }

 private:
  void Write(const std::string& data) {
    ASSERT_EQ(write(fd_, data.data(), data.size()), static_cast<ssize_t>(data.size()));
  }
  bool Fill(std::size_t bytes) {
    char buffer[65536];
    while (pending_.size() < bytes) {
      const ssize_t n = read(fd_, buffer, sizeof buffer);
      if (n <= 0) return false;
      pending_.append(buffer, static_cast<std::size_t>(n));
    }
    return true;
  }

  int fd_ = -1;
  bool connected_ = false;
  std::string pending_;
};

std::string Le(std::uint64_t value, int bytes) {
  std::string out;
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
  return out;
}

std::uint64_t FromLe(const std::string& in, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[at + i])) << (8 * i);
  return v;
}

const std::string kToken(32, 'a');

std::unique_ptr<LiveView> Open() {
  RegisterLiveServer();
  LiveOptions options;
  options.rate_hz = 50;
  options.step_ns = 100'000;
  options.io_ns = 100'000;
  options.token = kToken;
  options.faults = {{0, "push", "disturbance", true}, {1, "drift", "viscosity", false}};
  options.name = "live_server_test";
  return OpenLiveView(options);
}

TEST(LiveServerTest, ServesThePanelAndTakesOnlyTheFoxgloveSubprotocol) {
  const std::unique_ptr<LiveView> view = Open();
  {
    RawClient http(view->port());
    ASSERT_TRUE(http.connected());
    const std::string page = http.Request("GET /?token=x HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
    EXPECT_NE(page.find("HTTP/1.1 200"), std::string::npos) << page;
    EXPECT_NE(page.find("text/html"), std::string::npos);
  }
  {
    RawClient http(view->port());
    EXPECT_NE(http.Request("GET /../etc/passwd HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n").find("HTTP/1.1 404"),
              std::string::npos);
  }
  {
    RawClient ws(view->port());
    EXPECT_NE(ws.Upgrade("").find("HTTP/1.1 400"), std::string::npos);
  }
  RawClient ws(view->port());
  const std::string head = ws.Upgrade("foxglove.websocket.v1");
  EXPECT_NE(head.find("HTTP/1.1 101"), std::string::npos) << head;
  EXPECT_NE(head.find("foxglove.websocket.v1"), std::string::npos);
  const std::optional<json> info = ws.ReceiveOp("serverInfo");
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ((*info)["name"], "live_server_test");
  EXPECT_EQ(json::parse((*info)["metadata"]["faults"].get<std::string>()).size(), 2U);
}

TEST(LiveServerTest, SamplesReachASubscriberAndATokenedCommandReachesThePlant) {
  const std::unique_ptr<LiveView> view = Open();
  EXPECT_TRUE(view->Due(0));
  EXPECT_FALSE(view->Due(1));
  EXPECT_TRUE(view->Due(200));  // 50 Hz at 10 kHz
  RawClient ws(view->port());
  ws.Upgrade("foxglove.websocket.v1");
  const std::optional<json> advertise = ws.ReceiveOp("advertise");
  ASSERT_TRUE(advertise.has_value());
  int state_channel = 0;
  for (const json& c : (*advertise)["channels"])
    state_channel = c["topic"] == "/state" ? c["id"].get<int>() : state_channel;
  ASSERT_GT(state_channel, 0);
  ws.Send(1, json{{"op", "subscribe"}, {"subscriptions", {{{"id", 7}, {"channelId", state_channel}}}}}.dump());
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the subscription is in before the samples

  for (int i = 0; i < 5; ++i) {
    LiveSample sample;
    sample.row.k = std::int64_t{200} * i;
    sample.row.t = 0.02 * i;
    sample.row.x[emulator::kPistonPosition] = 0.001 * i;
    view->Publish(sample);
  }
  for (int i = 0; i < 5; ++i) {
    std::optional<RawClient::Frame> f;
    do {
      f = ws.Receive();
    } while (f && !(f->opcode == 2 && f->payload[0] == 0x01));
    ASSERT_TRUE(f.has_value()) << "sample " << i;
    EXPECT_EQ(FromLe(f->payload, 1, 4), 7U);
    EXPECT_EQ(FromLe(f->payload, 5, 8), static_cast<std::uint64_t>(200 * i) * 100'000U);
    const json m = json::parse(f->payload.substr(13));
    EXPECT_EQ(m["k"], 200 * i);
    EXPECT_EQ(m["x_P"].get<double>(), 0.001 * i);
  }

  ws.Send(1, json{{"op", "advertise"},
                  {"channels", {{{"id", 3}, {"topic", "/fault_command"}, {"encoding", "json"}, {"schemaName", "c"}}}}}
                 .dump());
  const auto command = [&](const json& body) { ws.Send(2, std::string(1, '\x01') + Le(3, 4) + body.dump()); };
  command({{"fault", 0}, {"start", true}, {"token", std::string(32, 'b')}});
  std::optional<json> status = ws.ReceiveOp("status");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ((*status)["level"], 2);
  EXPECT_NE((*status)["message"].get<std::string>().find("token"), std::string::npos);
  command({{"fault", 1}, {"start", true}, {"token", kToken}});  // not trigger: bus
  status = ws.ReceiveOp("status");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ((*status)["level"], 2);
  io_bridge::FaultCommand taken;
  EXPECT_FALSE(view->TakeFaultCommand(taken));
  command({{"fault", 0}, {"start", false}, {"token", kToken}});
  status = ws.ReceiveOp("status");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ((*status)["level"], 0) << *status;
  ASSERT_TRUE(view->TakeFaultCommand(taken));  // queued before the status went out
  EXPECT_EQ(taken, (io_bridge::FaultCommand{0, false}));
  EXPECT_FALSE(view->TakeFaultCommand(taken));

  view->Finish("stopped");
  bool closed = false;
  bool told = false;
  while (const std::optional<RawClient::Frame> f = ws.Receive()) {
    if (f->opcode == 1) told = told || json::parse(f->payload).value("message", "") == "the run has ended: stopped";
    if (f->opcode == 8) {
      closed = true;
      break;
    }
  }
  EXPECT_TRUE(told);
  EXPECT_TRUE(closed);
  const nlohmann::ordered_json stats = view->Statistics();
  EXPECT_EQ(stats["samples"], 5);
  EXPECT_EQ(stats["fault_commands"], 1);
  EXPECT_EQ(stats["fault_commands_refused"], 2);
  EXPECT_EQ(stats["dropped_at_handoff"], 0);
}

TEST(LiveServerTest, APortInUseIsAConfigurationError) {
  const std::unique_ptr<LiveView> first = Open();
  LiveOptions options;
  options.port = first->port();
  options.token = kToken;
  EXPECT_THROW(OpenLiveView(options), emulator::ConfigError);
}

}  // namespace
}  // namespace hehpa::hil
