// SPDX-License-Identifier: Apache-2.0
// SocketCAN on a real kernel CAN stack (vcan0). Label "vcan": scripts/vcan-tests.sh runs these where
// vcan0 exists (natively, or inside User Mode Linux); without vcan0 they fail, they never skip.
#include <gtest/gtest.h>

#include <ctime>

#include "hehpa/io_bridge/codec.h"
#include "hehpa/io_bridge/socketcan.h"
#include "test_support.h"

namespace hehpa::io_bridge {
namespace {

constexpr const char* kInterface = "vcan0";

std::int64_t RealtimeNowNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::vector<CanFrame> Collect(SocketCanController& can, std::size_t wanted) {
  std::vector<CanFrame> frames;
  can.AddFrameHandler([&](const CanFrame& f) { frames.push_back(f); });
  for (int i = 0; i < 50 && frames.size() < wanted; ++i) can.Poll(std::chrono::microseconds(100'000));
  return frames;
}

TEST(SocketCanTest, FramesCrossBetweenSocketsWithKernelTimestamps) {
  SocketCanController sender({kInterface, false, 0}), receiver({kInterface, false, 0});
  sender.Start();
  receiver.Start();
  CanFrame frame;
  frame.id = 0x123;
  frame.length = 8;
  for (int i = 0; i < 8; ++i) frame.data[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(0x10 * i + 1);
  const std::int64_t before = RealtimeNowNs();
  ASSERT_EQ(sender.Send(frame), SendStatus::kSent);
  const auto frames = Collect(receiver, 1);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].id, 0x123u);
  EXPECT_EQ(frames[0].length, 8);
  EXPECT_EQ(frames[0].data, frame.data);
  EXPECT_FALSE(frames[0].fd);
  EXPECT_GE(frames[0].timestamp_ns, before - 1'000'000);  // the kernel's receive time
  EXPECT_LE(frames[0].timestamp_ns, RealtimeNowNs() + 1'000'000);
  EXPECT_EQ(sender.statistics().sent, 1u);
  EXPECT_EQ(receiver.statistics().received, 1u);
}

TEST(SocketCanTest, CanFdFramesWithBitRateSwitch) {
  SocketCanController sender({kInterface, true, 0}), receiver({kInterface, true, 0});
  sender.Start();
  receiver.Start();
  CanFrame frame;
  frame.id = 0x200;
  frame.length = 8;
  frame.data[7] = 0xAB;
  ASSERT_EQ(sender.Send(frame), SendStatus::kSent);
  const auto frames = Collect(receiver, 1);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(frames[0].fd);
  EXPECT_TRUE(frames[0].bit_rate_switch);
  EXPECT_EQ(frames[0].data[7], 0xAB);
}

TEST(SocketCanTest, ErrorFramesAreSubscribedAndCounted) {
  SocketCanController sender({kInterface, false, 0}), receiver({kInterface, false, 0});
  sender.Start();
  receiver.Start();
  CanFrame error;
  error.error = true;
  error.id = 0x004;  // CAN_ERR_CRTL: controller problem
  error.length = 8;
  error.data[1] = 0x04;  // CAN_ERR_CRTL_RX_WARNING
  ASSERT_EQ(sender.Send(error), SendStatus::kSent);
  const auto frames = Collect(receiver, 1);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_TRUE(frames[0].error);
  EXPECT_EQ(frames[0].id, 0x004u);
  EXPECT_EQ(receiver.statistics().error_frames, 1u);
}

TEST(SocketCanTest, ReceiveQueueOverflowIsCountedFromTheKernel) {
  // A receiver with the smallest receive buffer that does not read while 5000 frames pass: the kernel
  // drops most of them and reports the count (SO_RXQ_OVFL) on the next frame it does queue.
  SocketCanController sender({kInterface, false, 0}), receiver({kInterface, false, 1024});
  sender.Start();
  receiver.Start();
  CanFrame frame;
  frame.id = 0x300;
  frame.length = 8;
  for (int i = 0; i < 5000; ++i) sender.Send(frame);
  std::size_t received = 0;
  receiver.AddFrameHandler([&](const CanFrame&) { ++received; });
  while (receiver.Poll(std::chrono::microseconds(50'000)) > 0) {
  }
  sender.Send(frame);  // queued after the drops: it carries the count
  receiver.Poll(std::chrono::microseconds(200'000));
  EXPECT_LT(received, 5000u);
  EXPECT_GT(receiver.statistics().rx_queue_overflows, 1000u);
  EXPECT_EQ(received + receiver.statistics().rx_queue_overflows, 5001u);  // every frame: read or dropped
}

TEST(SocketCanTest, AMissingInterfaceNamesItselfTheCallAndErrno) {
  SocketCanController can({"nosuchcan9", false, 0});
  try {
    can.Start();
    ADD_FAILURE() << "started";
  } catch (const TransportError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nosuchcan9"), std::string::npos) << what;
    EXPECT_NE(what.find("SIOCGIFINDEX"), std::string::npos) << what;
    EXPECT_NE(what.find("No such device"), std::string::npos) << what;
  }
}

TEST(SocketCanTest, E2eProtectedMessagesValidateAcrossTheKernel) {
  SocketCanController sender({kInterface, false, 0}), receiver({kInterface, false, 0});
  sender.Start();
  receiver.Start();
  MessageSender command(BusSchema::Builtin().Message("ValveCommand"));
  FrameValidator validator(BusSchema::Builtin());
  std::size_t valid = 0;
  receiver.AddFrameHandler([&](const CanFrame& f) { valid += !validator.Check(f).rejected; });
  for (int i = 0; i < 100; ++i) {
    CanFrame frame = command.Begin();
    command.Set(frame, 2, 0.01 * i);
    command.Finish(frame);
    sender.Send(frame);
  }
  for (int i = 0; i < 50 && valid < 100; ++i) receiver.Poll(std::chrono::microseconds(100'000));
  EXPECT_EQ(valid, 100u);
  EXPECT_EQ(validator.rejections().total(), 0u);
}

}  // namespace
}  // namespace hehpa::io_bridge
