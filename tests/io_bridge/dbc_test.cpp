// SPDX-License-Identifier: Apache-2.0
// The shipped DBC says what the bus schema says.
#include <gtest/gtest.h>

#include "hehpa/emulator/errors.h"
#include "hehpa/io_bridge/dbc.h"
#include "test_support.h"

namespace hehpa::io_bridge {
namespace {

TEST(DbcTest, ShippedFileIsTheOneGeneratedFromTheSchema) {
  // Regenerate with: build/release/apps/hehpa-emu dbc > io_bridge/hehpa.dbc
  EXPECT_EQ(testing::ReadFile(testing::SourcePath("io_bridge/hehpa.dbc")), GenerateDbc(BusSchema::Builtin()));
}

TEST(DbcTest, ShippedFileReadsBackAsTheSchema) {
  const std::vector<DbcMessage> dbc = ParseDbc(testing::ReadFile(testing::SourcePath("io_bridge/hehpa.dbc")));
  const BusSchema& schema = BusSchema::Builtin();
  ASSERT_EQ(dbc.size(), schema.messages().size());
  for (std::size_t i = 0; i < dbc.size(); ++i) {
    const MessageSpec& m = schema.messages()[i];
    const DbcMessage& d = dbc[i];
    EXPECT_EQ(d.id, m.id);
    EXPECT_EQ(d.name, m.name);
    EXPECT_EQ(d.length, m.length);
    EXPECT_EQ(d.sender, m.sender);
    EXPECT_EQ(d.cycle_time_us, m.cycle_time_us) << m.name;
    EXPECT_EQ(d.data_id, m.data_id) << m.name;
    EXPECT_EQ(d.send_type, m.cycle_time_us > 0 ? 0 : 1) << m.name;  // Cyclic, Spontaneous
    EXPECT_EQ(d.frame_format, m.fd ? 14 : 0) << m.name;             // StandardCAN_FD, StandardCAN
    // Whole milliseconds only: the 100 us messages have CycleTime_us alone.
    EXPECT_EQ(d.gen_msg_cycle_time_ms, m.cycle_time_us > 0 && m.cycle_time_us % 1000 == 0 ? m.cycle_time_us / 1000 : -1)
        << m.name;
    ASSERT_EQ(d.signals.size(), m.signals.size()) << m.name;
    for (std::size_t j = 0; j < d.signals.size(); ++j) {
      const SignalSpec& s = m.signals[j];
      const DbcSignal& g = d.signals[j];
      const std::string where = m.name + "." + s.name;
      EXPECT_EQ(g.name, s.name) << where;
      EXPECT_EQ(g.start_bit, s.start_bit) << where;
      EXPECT_EQ(g.length, s.length) << where;
      EXPECT_EQ(g.little_endian, s.little_endian) << where;
      EXPECT_EQ(g.is_signed, s.is_signed) << where;
      EXPECT_EQ(g.factor, s.factor) << where;
      EXPECT_EQ(g.offset, s.offset) << where;
      EXPECT_EQ(g.min, s.min) << where;
      EXPECT_EQ(g.max, s.max) << where;
      EXPECT_EQ(g.unit, s.unit) << where;
      ASSERT_EQ(g.receivers.size(), 1u) << where;
      EXPECT_NE(g.receivers[0], m.sender) << where;
    }
  }
}

TEST(DbcTest, CycleTimesFollowTheIoCycle) {
  const BusSchema& schema = BusSchema::Builtin();
  const std::vector<DbcMessage> dbc = ParseDbc(GenerateDbc(schema, 2000));
  ASSERT_EQ(dbc.size(), schema.messages().size());
  for (std::size_t i = 0; i < dbc.size(); ++i) {
    const MessageSpec& m = schema.messages()[i];
    // Every-cycle messages go out every 2 ms; Diagnostics keeps its 10 ms; events stay 0.
    const int expected_us = m.cycle_time_us == schema.io_cycle_us() ? 2000 : m.cycle_time_us;
    EXPECT_EQ(dbc[i].cycle_time_us, expected_us) << m.name;
    EXPECT_EQ(dbc[i].gen_msg_cycle_time_ms, expected_us > 0 ? expected_us / 1000 : -1) << m.name;
  }
  EXPECT_THROW(GenerateDbc(schema, -1), emulator::ConfigError);
}

}  // namespace
}  // namespace hehpa::io_bridge
