// SPDX-License-Identifier: Apache-2.0
#pragma once
// A WebSocket and HTTP server on one port (websocketpp on standalone asio) behind a port of plain
// types. Its implementation is compiled as C++17: websocketpp 0.8's headers are not valid C++20.
// Every handler runs on the thread that calls Run().

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace hehpa::hil::websocket {

using ClientId = std::uint64_t;

struct HttpReply {
  int status = 404;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

struct Handlers {
  std::function<void(ClientId)> open, close;
  std::function<void(ClientId, const std::string& payload, bool binary)> message;
  std::function<HttpReply(const std::string& method, const std::string& resource)> http;
};

class Server {
 public:
  /// Listens on `bind`:`port` (0: a free port); a WebSocket client must ask for `subprotocol`.
  /// Throws std::runtime_error saying why it cannot.
  Server(const std::string& bind, int port, const std::string& subprotocol, Handlers handlers);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;
  /// Queues a message; a client that has gone is ignored.
  void Send(ClientId client, const std::string& data, bool binary);
  /// Bytes queued for `client` and not yet taken by the kernel (SIZE_MAX once it is closed).
  std::size_t Unsent(ClientId client) const;
  /// Calls `f` on the server's thread in `ms` milliseconds.
  void After(long ms, std::function<void()> f);
  /// Stops listening and closes every connection with "going away" and `reason`.
  void CloseAll(const std::string& reason);
  /// Serves until Stop().
  void Run();
  /// Ends Run() (from any thread).
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hehpa::hil::websocket
