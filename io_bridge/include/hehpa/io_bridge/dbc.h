// SPDX-License-Identifier: Apache-2.0
#pragma once
// The bus contract as a DBC file for CANdb++, CANalyzer, SavvyCAN, cantools and the like:
// io_bridge/hehpa.dbc is GenerateDbc(BusSchema::Builtin()) (`hehpa-emu dbc > io_bridge/hehpa.dbc`).

#include <string>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::io_bridge {

/// The DBC text of a schema at an I/O cycle (0: the schema's bus.io_cycle_us): nodes, messages with
/// their signals (little-endian, sign, factor, offset, range, unit, receiver), comments, value tables,
/// Vector's attributes BusType, DBName, GenMsgCycleTime, GenMsgSendType (Cyclic or Spontaneous) and
/// VFrameFormat, and the project's CycleTime_us and E2E_DataID. GenMsgCycleTime is whole milliseconds:
/// a message cycling faster than that, or not in whole milliseconds, has its cycle in CycleTime_us only.
std::string GenerateDbc(const BusSchema& schema, int io_us = 0);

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
  int cycle_time_us = -1;          ///< from BA_ "CycleTime_us", -1 if absent
  int data_id = -1;                ///< from BA_ "E2E_DataID"
  int gen_msg_cycle_time_ms = -1;  ///< from BA_ "GenMsgCycleTime"
  int send_type = -1;              ///< BA_ "GenMsgSendType": 0 Cyclic, 1 Spontaneous
  int frame_format = -1;           ///< BA_ "VFrameFormat": 0 StandardCAN, 14 StandardCAN_FD
};
/// Parses the BO_, SG_ and BA_ lines of a DBC; throws ConfigError on a line it cannot read.
std::vector<DbcMessage> ParseDbc(const std::string& text);

}  // namespace hehpa::io_bridge
