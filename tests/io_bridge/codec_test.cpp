// SPDX-License-Identifier: Apache-2.0
// The bus codecs: CRC, bit layout, scaling, saturation, NaN, and every receive-side rejection.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hehpa/emulator/channels.h"
#include "hehpa/io_bridge/codec.h"
#include "test_support.h"

namespace hehpa::io_bridge {
namespace {

const BusSchema& Schema() { return BusSchema::Builtin(); }

TEST(CodecTest, SensorSignalsHaveTheChannelTablesUnitAndDescription) {
  // The channel table (emulator/channels.h) describes the trace's columns; the schema the bus files.
  int carried = 0;
  for (const MessageSpec& m : Schema().messages()) {
    if (m.name.rfind("Sensors", 0) != 0) continue;
    for (const SignalSpec& s : m.signals) {
      const int channel = emulator::SensorChannelIndex(s.name);
      if (channel < 0) continue;
      ++carried;
      EXPECT_EQ(s.unit, emulator::kSensorChannels[static_cast<std::size_t>(channel)].unit) << m.name << "." << s.name;
      EXPECT_EQ(s.comment, emulator::kSensorChannels[static_cast<std::size_t>(channel)].description)
          << m.name << "." << s.name;
    }
  }
  EXPECT_EQ(carried, 2 * static_cast<int>(emulator::kSensorChannelCount));  // classic and CAN FD
}

TEST(CodecTest, Crc8IsSaeJ1850) {
  // The catalogue check value of CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xor-out 0xFF).
  const std::uint8_t check[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  EXPECT_EQ(Crc8SaeJ1850(check, sizeof check), 0x4B);
  EXPECT_EQ(Crc8SaeJ1850(nullptr, 0), 0x00);  // init 0xFF xor-out 0xFF over nothing
}

TEST(CodecTest, SignalBitsAreLittleEndianFromTheStartBit) {
  // u_s = 1 V -> raw 500000 = 0x07A120 at bits 12..35: byte 1 high nibble 0, byte 2 0x12, byte 3 0x7A,
  // byte 4 low nibble 0.
  const MessageSpec& m = Schema().Message("ValveCommand");
  std::array<std::uint8_t, 8> data{};
  ASSERT_EQ(EncodeSignal(m.Signal("u_s"), 1.0, data.data()), EncodeStatus::kOk);
  EXPECT_EQ(data[1], 0x00);
  EXPECT_EQ(data[2], 0x12);
  EXPECT_EQ(data[3], 0x7A);
  EXPECT_EQ(data[4], 0x00);
  ASSERT_EQ(EncodeSignal(m.Signal("u_s"), -1.0, data.data()), EncodeStatus::kOk);  // two's complement
  EXPECT_EQ(RawValue(data.data(), m.Signal("u_s")), -500000);
  EXPECT_DOUBLE_EQ(DecodeSignal(m.Signal("u_s"), data.data()), -1.0);
}

TEST(CodecTest, EverySignalRoundTripsWithinHalfAStepAndSaturatesAtItsLimits) {
  for (const MessageSpec& m : Schema().messages()) {
    for (const SignalSpec& s : m.signals) {
      std::array<std::uint8_t, 64> data{};  // room for the CAN FD messages
      for (const double value : {s.min, s.max, 0.5 * (s.min + s.max), s.min + 0.3 * (s.max - s.min)}) {
        ASSERT_EQ(EncodeSignal(s, value, data.data()), EncodeStatus::kOk) << m.name << "." << s.name;
        bool in_range = false;
        EXPECT_NEAR(DecodeSignal(s, data.data(), &in_range), value, 0.5 * s.factor + 1e-12 * std::abs(value))
            << m.name << "." << s.name;
        EXPECT_TRUE(in_range);
      }
      const double span = s.max - s.min + 1;
      EXPECT_EQ(EncodeSignal(s, s.max + span, data.data()), EncodeStatus::kSaturated) << s.name;
      EXPECT_NEAR(DecodeSignal(s, data.data()), s.max, s.factor);
      EXPECT_EQ(EncodeSignal(s, s.min - span, data.data()), EncodeStatus::kSaturated) << s.name;
      EXPECT_NEAR(DecodeSignal(s, data.data()), s.min, s.factor);
      EXPECT_EQ(EncodeSignal(s, std::numeric_limits<double>::quiet_NaN(), data.data()), EncodeStatus::kNotFinite);
      EXPECT_EQ(EncodeSignal(s, std::numeric_limits<double>::infinity(), data.data()), EncodeStatus::kNotFinite);
      EXPECT_TRUE(std::isnan(Quantize(s, std::numeric_limits<double>::quiet_NaN())));
    }
  }
}

TEST(CodecTest, ResolutionsAreFineEnoughForTheController) {
  // The issue's bar: position to better than a micrometre; the rest well under the controller's errors.
  EXPECT_LE(Schema().Message("SensorsPiston").Signal("x_P").factor, 1e-7);
  EXPECT_LE(Schema().Message("SensorsServoSpool").Signal("x_SV").factor, 1e-9);
  EXPECT_LE(Schema().Message("SensorsPressure").Signal("p_B").factor, 10.0);
  EXPECT_LE(Schema().Message("ValveCommand").Signal("u_s").factor, 1e-5);
}

// A valid frame of `message` with `values` by signal name.
CanFrame ValidFrame(MessageSender& sender, std::initializer_list<std::pair<const char*, double>> values) {
  CanFrame frame = sender.Begin();
  for (const auto& [name, value] : values) sender.Set(frame, sender.spec().SignalIndex(name), value);
  sender.Finish(frame);
  return frame;
}

// Rewrites the CRC after a deliberate change, so the change itself is what the receiver sees.
void Reseal(const MessageSpec& m, CanFrame& frame) { frame.data[kCrcByte] = E2eCrc(m, frame.data.data()); }

TEST(CodecTest, ValidatorAcceptsAValidSequenceAndRejectsEachFault) {
  const MessageSpec& m = Schema().Message("ValveCommand");
  MessageSender sender(m);
  MessageSender other(m);  // frames broken for other reasons than their counter, off the main sequence
  FrameValidator validator(Schema());
  const auto check = [&](const CanFrame& f) { return validator.Check(f).rejected; };
  for (int i = 0; i < 40; ++i) {  // counters wrap 0..14 twice and more
    ASSERT_FALSE(check(ValidFrame(sender, {{"u_s", 0.1 * i - 2}, {"u_PC", 5}}))) << i;
  }
  EXPECT_EQ(validator.rejections().total(), 0u);

  CanFrame short_frame = ValidFrame(other, {{"u_s", 1}});
  short_frame.length = 6;
  EXPECT_EQ(check(short_frame), RejectReason::kWrongLength);

  CanFrame corrupted = ValidFrame(other, {{"u_s", 1}});
  corrupted.data[3] ^= 0x10;
  EXPECT_EQ(check(corrupted), RejectReason::kBadCrc);

  // The CRC covers the data id: the same payload under another message's id fails it.
  CanFrame wrong_id = ValidFrame(other, {{"u_s", 1}});
  wrong_id.id = Schema().Message("Tick").id;
  EXPECT_EQ(check(wrong_id), RejectReason::kBadCrc);

  const CanFrame next = ValidFrame(sender, {{"u_s", 1}});
  EXPECT_FALSE(check(next));
  EXPECT_EQ(check(next), RejectReason::kBadCounter);                              // repeated
  ValidFrame(sender, {{"u_s", 1}});                                               // one lost on the way
  EXPECT_EQ(check(ValidFrame(sender, {{"u_s", 1}})), RejectReason::kBadCounter);  // skipped
  EXPECT_FALSE(check(ValidFrame(sender, {{"u_s", 1}})));                          // back in sequence after the skip

  CanFrame counter_15 = ValidFrame(other, {{"u_s", 1}});
  counter_15.data[1] |= 0x0F;
  Reseal(m, counter_15);
  EXPECT_EQ(check(counter_15), RejectReason::kBadCounter);

  CanFrame out_of_range = ValidFrame(sender, {{"u_s", 1}});
  WriteRawBits(out_of_range.data.data(), m.Signal("u_s"), 0x7FFFFF);  // raw max = 16.8 V, beyond 10 V
  Reseal(m, out_of_range);
  EXPECT_EQ(check(out_of_range), RejectReason::kOutOfRange);

  CanFrame unknown;
  unknown.id = 0x555;
  unknown.length = 8;
  EXPECT_EQ(check(unknown), RejectReason::kUnknownId);
  CanFrame extended = ValidFrame(other, {{"u_s", 1}});
  extended.extended = true;
  EXPECT_EQ(check(extended), RejectReason::kUnknownId);

  CanFrame error_frame;
  error_frame.error = true;
  EXPECT_FALSE(check(error_frame));  // counted by the transport, not a message

  const RejectionCounts& r = validator.rejections();
  EXPECT_EQ(r[RejectReason::kWrongLength], 1u);
  EXPECT_EQ(r[RejectReason::kBadCrc], 2u);
  EXPECT_EQ(r[RejectReason::kBadCounter], 3u);
  EXPECT_EQ(r[RejectReason::kOutOfRange], 1u);
  EXPECT_EQ(r[RejectReason::kUnknownId], 2u);
  EXPECT_EQ(r.total(), 9u);
}

TEST(CodecTest, ValidatorIgnoresTheTrafficOfItsOwnSide) {
  FrameValidator plant(Schema());
  plant.AcceptOnlyFrom("HEHPA_Controller");
  MessageSender status(Schema().Message("Status"));  // the plant's own message, echoed on a shared bus
  const FrameValidator::Result r = plant.Check(ValidFrame(status, {{"step", 3}}));
  EXPECT_EQ(r.message, nullptr);
  EXPECT_FALSE(r.rejected);
  EXPECT_EQ(plant.rejections().total(), 0u);
}

TEST(CodecTest, SchemaParserRejectsBrokenContracts) {
  const auto expect_error = [](const std::string& json, const char* fragment) {
    try {
      BusSchema::Parse(json);
      ADD_FAILURE() << "accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  const std::string head =
      R"({"bus": {"name": "B", "nodes": ["A", "C"], "io_cycle_us": 100}, "messages": [{"name": "M", "id": 16, "length": 8,
    "cycle_time_us": 100, "sender": "A", "data_id": 16, "signals": [
    {"name": "E2E_CRC", "start_bit": 0, "length": 8, "byte_order": "little_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 255, "unit": ""},
    {"name": "E2E_Counter", "start_bit": 8, "length": 4, "byte_order": "little_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 14, "unit": ""})";
  const auto with = [&](const std::string& signal) { return head + "," + signal + "]}]}"; };
  EXPECT_NO_THROW(BusSchema::Parse(head + "]}]}"));
  expect_error(
      with(
          R"({"name": "x", "start_bit": 10, "length": 8, "byte_order": "little_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 1, "unit": ""})"),
      "overlaps");
  expect_error(
      with(
          R"({"name": "x", "start_bit": 60, "length": 8, "byte_order": "little_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 1, "unit": ""})"),
      "does not fit");
  expect_error(
      with(
          R"({"name": "x", "start_bit": 12, "length": 8, "byte_order": "little_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 1000, "unit": ""})"),
      "does not fit in 8 bits");
  expect_error(
      with(
          R"({"name": "x", "start_bit": 12, "length": 8, "byte_order": "big_endian", "signed": false, "factor": 1, "offset": 0, "min": 0, "max": 1, "unit": ""})"),
      "byte_order");
  expect_error("{", "not valid JSON");
}

}  // namespace
}  // namespace hehpa::io_bridge
