// SPDX-License-Identifier: Apache-2.0
#pragma once
// The bus contract as a DBC file for CANdb++, CANalyzer, SavvyCAN, cantools and the like:
// io_bridge/hehpa.dbc is GenerateDbc(BusSchema::Builtin()) (`hehpa-emu dbc > io_bridge/hehpa.dbc`).

#include <string>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::io_bridge {

/// The DBC text of a schema: nodes, messages with their signals (little-endian, sign, factor, offset,
/// range, unit, receiver), comments, value tables, and the attributes CycleTime_us and E2E_DataID.
std::string GenerateDbc(const BusSchema& schema);

/// What a DBC file says of its messages, read back by a parser independent of GenerateDbc.
struct DbcSignal {
  std::string name;
  int start_bit = 0, length = 0;
  bool little_endian = true, is_signed = false;
  double factor = 0, offset = 0, min = 0, max = 0;
  std::string unit;
  std::vector<std::string> receivers;
};
struct DbcMessage {
  std::uint32_t id = 0;
  std::string name;
  int length = 0;
  std::string sender;
  std::vector<DbcSignal> signals;
  int cycle_time_us = -1;  ///< from BA_ "CycleTime_us", -1 if absent
  int data_id = -1;        ///< from BA_ "E2E_DataID"
};
/// Parses the BO_, SG_ and BA_ lines of a DBC; throws ConfigError on a line it cannot read.
std::vector<DbcMessage> ParseDbc(const std::string& text);

}  // namespace hehpa::io_bridge
