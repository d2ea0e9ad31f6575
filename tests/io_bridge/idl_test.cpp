// SPDX-License-Identifier: Apache-2.0
// The shipped IDL and ROS 2 message files say what the bus schema says; DDS names as documented.
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "hehpa/io_bridge/dds_options.h"
#include "hehpa/io_bridge/idl.h"
#include "test_support.h"

namespace hehpa::io_bridge {
namespace {

TEST(IdlTest, ShippedIdlIsTheOneGeneratedFromTheSchema) {
  // Regenerate with: build/release/apps/hehpa-emu idl --ros2-dir io_bridge/ros2/hehpa/msg > io_bridge/hehpa.idl
  EXPECT_EQ(testing::ReadFile(testing::SourcePath("io_bridge/hehpa.idl")), GenerateIdl(BusSchema::Builtin()));
}

TEST(IdlTest, ShippedRos2MessagesAreTheOnesGeneratedFromTheSchema) {
  const auto files = GenerateRos2Messages(BusSchema::Builtin());
  // Control, FaultCommand, ValveCommand, ValveSetpoint, Tick, Reference (its two frames in one), Sensors (the five
  // sensor frames in one), Status, Diagnostics.
  ASSERT_EQ(files.size(), 9u);
  const std::string package_cmake = testing::ReadFile(testing::SourcePath("io_bridge/ros2/hehpa/CMakeLists.txt"));
  for (const auto& [name, text] : files) {
    EXPECT_EQ(testing::ReadFile(testing::SourcePath("io_bridge/ros2/hehpa/msg/" + name)), text) << name;
    EXPECT_NE(package_cmake.find("msg/" + name), std::string::npos) << name << " missing from the ROS 2 package";
  }
}

// "struct Name_ { type field; ... }" of the shipped file, read back with a small tokenizer.
std::map<std::string, std::vector<std::pair<std::string, std::string>>> ReadIdlStructs(const std::string& idl) {
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> structs;
  std::istringstream lines(idl);
  std::string line, current;
  while (std::getline(lines, line)) {
    line = line.substr(0, line.find("//"));
    if (const auto at = line.find("struct "); at != std::string::npos) {
      std::istringstream words(line.substr(at + 7));
      words >> current;
      structs[current];
      continue;
    }
    if (line.find("};") != std::string::npos) {
      current.clear();
      continue;
    }
    const auto semicolon = line.find(';');
    if (current.empty() || semicolon == std::string::npos) continue;
    std::istringstream words(line.substr(0, semicolon));
    std::vector<std::string> tokens;
    for (std::string w; words >> w;) tokens.push_back(w);
    if (tokens.size() < 2) continue;
    std::string type;
    for (std::size_t i = 0; i + 1 < tokens.size(); ++i) type += (type.empty() ? "" : " ") + tokens[i];
    structs[current].emplace_back(type, tokens.back());
  }
  return structs;
}

TEST(IdlTest, EverySchemaSignalIsAFieldOfItsStructWithAFittingType) {
  const auto structs = ReadIdlStructs(testing::ReadFile(testing::SourcePath("io_bridge/hehpa.idl")));
  ASSERT_EQ(structs.size(), 9u);
  const std::map<std::string, int> integer_bits = {
      {"boolean", 1},   {"uint8", 8},          {"int8", 8},  {"unsigned short", 16},
      {"short", 16},    {"unsigned long", 32}, {"long", 32}, {"unsigned long long", 64},
      {"long long", 64}};
  std::size_t signals = 0;
  for (const MessageSpec& m : BusSchema::Builtin().messages()) {
    if (m.fd) continue;  // the CAN FD packings carry signals of the classic messages (BusSchema checks it)
    const auto it = structs.find(IdlStructName(m));
    ASSERT_NE(it, structs.end()) << m.name;
    EXPECT_EQ(it->second.front(), std::make_pair(std::string("unsigned long"), std::string("counter"))) << m.name;
    for (const SignalSpec& s : m.signals) {
      if (s.name == "E2E_CRC" || s.name == "E2E_Counter") continue;
      ++signals;
      std::string type;
      for (const auto& [field_type, field_name] : it->second) {
        if (field_name == DdsFieldName(s.name)) type = field_type;
      }
      ASSERT_FALSE(type.empty()) << m.name << "." << s.name << " is missing from " << it->first;
      if (IsPhysicalSignal(s)) {
        EXPECT_EQ(type, "double") << s.name;
      } else {
        ASSERT_TRUE(integer_bits.count(type)) << s.name << ": " << type;
        EXPECT_GE(integer_bits.at(type), s.length) << s.name;
      }
    }
  }
  std::size_t fields = 0;
  for (const auto& [name, members] : structs) fields += members.size();
  EXPECT_EQ(fields, signals + structs.size() + 2);  // + a counter each, + Sensors_.step, Reference_.step
}

TEST(IdlTest, TopicAndTypeNamesPlainAndForRos2) {
  EXPECT_EQ(DdsTopicName("Sensors_", false), "hehpa/sensors");
  EXPECT_EQ(DdsTopicName("ValveCommand_", false), "hehpa/valve_command");
  EXPECT_EQ(DdsTopicName("ValveCommand_", true), "rt/hehpa/valve_command");
  EXPECT_EQ(DdsTypeName("Sensors_", false), "hehpa::Sensors");
  EXPECT_EQ(DdsTypeName("Sensors_", true), "hehpa::msg::dds_::Sensors_");
}

TEST(IdlTest, LoopbackConfigurationKeepsCycloneOnLoopback) {
  const std::string& xml = LoopbackDdsConfig();
  EXPECT_EQ(xml, testing::ReadFile(testing::SourcePath("io_bridge/dds/cyclonedds-loopback.xml")));
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  EXPECT_NE(xml.find("<Peer Address=\"127.0.0.1\"/>"), std::string::npos);
}

TEST(IdlTest, CliPrintsTheShippedIdl) {
  const testing::ProcessResult r = testing::RunHehpaEmu({"idl"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, testing::ReadFile(testing::SourcePath("io_bridge/hehpa.idl")));
}

}  // namespace
}  // namespace hehpa::io_bridge
