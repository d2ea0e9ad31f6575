// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/socketcan.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>

namespace hehpa::io_bridge {
namespace {

std::string Errno(const char* call) { return std::string(call) + ": " + std::strerror(errno); }

// Frames handled per Poll at the most, so a flooded bus cannot starve the caller's loop.
constexpr int kMaxFramesPerPoll = 4096;

}  // namespace

SocketCanController::SocketCanController(Options options) : options_(std::move(options)) {}

SocketCanController::~SocketCanController() { Stop(); }

void SocketCanController::Start() {
  if (socket_ >= 0) return;
  const std::string where = "CAN interface '" + options_.interface + "': ";
  if (options_.interface.empty() || options_.interface.size() >= IFNAMSIZ) {
    throw TransportError(where + "not a valid interface name");
  }
  const int s = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (s < 0)
    throw TransportError(where + Errno("socket(PF_CAN, SOCK_RAW, CAN_RAW)") + " (is the can-raw module loaded?)");
  const auto fail = [&](const std::string& what) {
    close(s);
    throw TransportError(where + what);
  };
  const int on = 1;
  if (options_.fd && setsockopt(s, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) != 0) {
    fail(Errno("setsockopt(CAN_RAW_FD_FRAMES)"));
  }
  const can_err_mask_t error_mask = CAN_ERR_MASK;  // every error class, delivered as error frames
  if (setsockopt(s, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask) != 0) {
    fail(Errno("setsockopt(CAN_RAW_ERR_FILTER)"));
  }
  if (setsockopt(s, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) fail(Errno("setsockopt(SO_RXQ_OVFL)"));
  if (setsockopt(s, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) fail(Errno("setsockopt(SO_TIMESTAMPNS)"));
  if (options_.receive_buffer_bytes > 0 &&
      setsockopt(s, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes, sizeof options_.receive_buffer_bytes) != 0) {
    fail(Errno("setsockopt(SO_RCVBUF)"));
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, options_.interface.c_str(), IFNAMSIZ - 1);
  if (ioctl(s, SIOCGIFINDEX, &ifr) != 0) fail(Errno("ioctl(SIOCGIFINDEX)") + " (no such interface?)");
  const int index = ifr.ifr_ifindex;
  if (options_.fd) {
    if (ioctl(s, SIOCGIFMTU, &ifr) != 0) fail(Errno("ioctl(SIOCGIFMTU)"));
    if (ifr.ifr_mtu != CANFD_MTU) fail("does not carry CAN FD frames (MTU " + std::to_string(ifr.ifr_mtu) + ")");
  }
  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = index;
  if (bind(s, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) fail(Errno("bind"));
  socket_ = s;
}

void SocketCanController::Stop() {
  if (socket_ >= 0) {
    close(socket_);
    socket_ = -1;
  }
}

SendStatus SocketCanController::Send(const CanFrame& frame) {
  canfd_frame raw{};
  // Error frames can be sent too (vcan passes them on): fault injection uses them.
  raw.can_id = frame.id | (frame.extended ? CAN_EFF_FLAG : 0U) | (frame.error ? CAN_ERR_FLAG : 0U);
  raw.len = frame.length;
  std::memcpy(raw.data, frame.data.data(), frame.length);
  const bool fd = options_.fd || frame.fd;
  if (fd) raw.flags = CANFD_BRS;
  const std::size_t size = fd ? CANFD_MTU : CAN_MTU;  // a classic can_frame is the prefix of canfd_frame
  const ssize_t n = write(socket_, &raw, size);
  if (n == static_cast<ssize_t>(size)) {
    ++stats_.sent;
    return SendStatus::kSent;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN)) {
    ++stats_.dropped_no_buffer;  // the queue is full: drop this frame, the next cycle sends a newer one
    return SendStatus::kNoBuffer;
  }
  ++stats_.send_failures;
  return SendStatus::kFailed;
}

int SocketCanController::Poll(std::chrono::microseconds timeout) {
  if (socket_ < 0) return 0;
  pollfd p{socket_, POLLIN, 0};
  const auto us = timeout.count();
  const timespec wait{static_cast<time_t>(us / 1'000'000), static_cast<long>(us % 1'000'000) * 1000};
  if (ppoll(&p, 1, &wait, nullptr) <= 0) return 0;  // timeout, or EINTR: the caller polls again
  int delivered = 0;
  while (delivered < kMaxFramesPerPoll) {
    canfd_frame raw{};
    iovec io{&raw, sizeof raw};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr message{};
    message.msg_iov = &io;
    message.msg_iovlen = 1;
    message.msg_control = control;
    message.msg_controllen = sizeof control;
    const ssize_t n = recvmsg(socket_, &message, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EINTR) continue;
      break;  // EAGAIN: drained
    }
    if (n != CAN_MTU && n != CANFD_MTU) {
      ++stats_.malformed_reads;
      continue;
    }
    CanFrame frame;
    for (cmsghdr* c = CMSG_FIRSTHDR(&message); c != nullptr; c = CMSG_NXTHDR(&message, c)) {
      if (c->cmsg_level != SOL_SOCKET) continue;
      if (c->cmsg_type == SO_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        frame.timestamp_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
      } else if (c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;  // the kernel's running count for this socket
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        stats_.rx_queue_overflows = dropped;
      }
    }
    frame.fd = n == CANFD_MTU;
    frame.bit_rate_switch = frame.fd && (raw.flags & CANFD_BRS);
    frame.error = (raw.can_id & CAN_ERR_FLAG) != 0;
    frame.extended = (raw.can_id & CAN_EFF_FLAG) != 0;
    frame.id = raw.can_id & (frame.error ? CAN_ERR_MASK : frame.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    frame.length = static_cast<std::uint8_t>(std::min<unsigned>(raw.len, frame.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN));
    std::memcpy(frame.data.data(), raw.data, frame.length);
    if (frame.error) ++stats_.error_frames;
    ++stats_.received;
    for (const auto& handler : handlers_) handler(frame);
    ++delivered;
  }
  return delivered;
}

}  // namespace hehpa::io_bridge
