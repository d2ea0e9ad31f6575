// SPDX-License-Identifier: Apache-2.0
// Compiled as C++17 (hil/CMakeLists.txt): websocketpp 0.8's headers are not valid C++20.
#include "websocket_server.h"

#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace hehpa::hil::websocket {

using Endpoint = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;

struct Server::Impl {
  mutable Endpoint endpoint;  // get_con_from_hdl is not const, and Unsent() only reads
  Handlers handlers;
  std::string subprotocol;
  std::map<ClientId, Handle> clients;
  std::map<Handle, ClientId, std::owner_less<Handle>> ids;
  ClientId next_id = 1;
  int port = 0;

  Endpoint::connection_ptr Connection(ClientId client) const {
    const auto it = clients.find(client);
    if (it == clients.end()) return nullptr;
    std::error_code error;
    Endpoint::connection_ptr con = endpoint.get_con_from_hdl(it->second, error);
    return error ? nullptr : con;
  }
};

Server::Server(const std::string& bind, int port, const std::string& subprotocol, Handlers handlers)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.handlers = std::move(handlers);
  s.subprotocol = subprotocol;
  s.endpoint.clear_access_channels(websocketpp::log::alevel::all);  // errors reach the caller, not stdout
  s.endpoint.clear_error_channels(websocketpp::log::elevel::all);
  std::error_code error;
  s.endpoint.init_asio(error);
  if (error) throw std::runtime_error("cannot set up asio: " + error.message());
  s.endpoint.set_reuse_addr(true);
  s.endpoint.set_max_message_size(1 << 16);  // a fault command is a few dozen bytes
  s.endpoint.set_validate_handler([&s](const Handle& h) {
    Endpoint::connection_ptr con = s.endpoint.get_con_from_hdl(h);
    for (const std::string& p : con->get_requested_subprotocols()) {
      if (p == s.subprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    con->set_status(websocketpp::http::status_code::bad_request);
    con->set_body("this server speaks the WebSocket subprotocol " + s.subprotocol + "\n");
    return false;
  });
  s.endpoint.set_open_handler([&s](const Handle& h) {
    const ClientId id = s.next_id++;
    s.clients[id] = h;
    s.ids[h] = id;
    if (s.handlers.open) s.handlers.open(id);
  });
  const auto closed = [&s](const Handle& h) {
    const auto it = s.ids.find(h);
    if (it == s.ids.end()) return;
    const ClientId id = it->second;
    s.ids.erase(it);
    s.clients.erase(id);
    if (s.handlers.close) s.handlers.close(id);
  };
  s.endpoint.set_close_handler(closed);
  s.endpoint.set_fail_handler(closed);
  s.endpoint.set_message_handler([&s](const Handle& h, const Endpoint::message_ptr& m) {
    const auto it = s.ids.find(h);
    if (it == s.ids.end() || !s.handlers.message) return;
    s.handlers.message(it->second, m->get_payload(), m->get_opcode() == websocketpp::frame::opcode::binary);
  });
  s.endpoint.set_http_handler([&s](const Handle& h) {
    Endpoint::connection_ptr con = s.endpoint.get_con_from_hdl(h);
    HttpReply reply;
    if (s.handlers.http) reply = s.handlers.http(con->get_request().get_method(), con->get_resource());
    con->set_status(static_cast<websocketpp::http::status_code::value>(reply.status));
    con->append_header("Content-Type", reply.content_type);
    con->append_header("Cache-Control", "no-store");
    con->append_header("X-Content-Type-Options", "nosniff");
    con->set_body(reply.body);
  });
  const asio::ip::address address = asio::ip::make_address(bind, error);
  if (error) throw std::runtime_error("'" + bind + "' is not an IP address");
  s.endpoint.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(port)), error);
  if (!error) s.endpoint.start_accept(error);
  if (error) throw std::runtime_error("cannot listen on " + bind + ":" + std::to_string(port) + ": " + error.message());
  s.port = s.endpoint.get_local_endpoint(error).port();
  if (error) throw std::runtime_error("cannot read the port listened on: " + error.message());
}

Server::~Server() = default;

int Server::port() const { return impl_->port; }

void Server::Send(ClientId client, const std::string& data, bool binary) {
  const Endpoint::connection_ptr con = impl_->Connection(client);
  if (!con) return;
  // An error here is a connection closing under us: its close handler forgets it.
  static_cast<void>(con->send(data, binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text));
}

std::size_t Server::Unsent(ClientId client) const {
  const Endpoint::connection_ptr con = impl_->Connection(client);
  if (!con || con->get_state() != websocketpp::session::state::open) return std::numeric_limits<std::size_t>::max();
  return con->get_buffered_amount();
}

void Server::After(long ms, std::function<void()> f) {
  impl_->endpoint.set_timer(ms, [f = std::move(f)](const std::error_code& error) {
    if (!error) f();
  });
}

void Server::CloseAll(const std::string& reason) {
  std::error_code error;
  impl_->endpoint.stop_listening(error);
  for (const auto& [id, h] : impl_->clients) {
    impl_->endpoint.close(h, websocketpp::close::status::going_away, reason, error);
  }
}

void Server::Run() { impl_->endpoint.run(); }

void Server::Stop() { impl_->endpoint.stop(); }

}  // namespace hehpa::hil::websocket
