// SPDX-License-Identifier: Apache-2.0
#pragma once
// Bus load of the schema's messages at their cycle times, with worst-case bit stuffing
// (ISO 11898-1:2015 frame formats, 11-bit identifiers).

#include <string>
#include <vector>

#include "hehpa/io_bridge/bus_schema.h"

namespace hehpa::io_bridge {

/// Worst-case bits on the wire of a classic CAN data frame with `bytes` of payload: 47 + 8n bits of
/// frame, one stuff bit per 4 of the 34 + 8n stuffable bits (SOF to CRC), and 3 bits of interframe space.
int ClassicFrameBitsWorstCase(int bytes);

/// Worst-case duration [s] of a CAN FD frame with bit-rate switch: arbitration and the end of frame at
/// the nominal rate, the data phase (ESI, DLC, data, stuff count, CRC with its fixed stuff bits) at the
/// data rate.
double FdFrameSecondsWorstCase(int bytes, double nominal_bitrate, double data_bitrate);

struct MessageLoad {
  std::string name;
  std::uint32_t id = 0;
  int bytes = 0;
  bool fd = false;  ///< a CAN FD frame, sent only on CAN FD
  int cycle_time_us = 0;
  int classic_bits = 0;     ///< 0 for a CAN FD frame
  double classic_load = 0;  ///< fraction of the nominal bit rate on classic CAN (0: not sent there)
  double fd_load = 0;       ///< fraction of the bus time with CAN FD (0: a CAN FD frame carries it)
};

struct BusLoadReport {
  std::vector<MessageLoad> messages;  ///< cyclic messages only
  double classic_load = 0;            ///< classic CAN: the classic messages
  double fd_load = 0;                 ///< CAN FD (--can-fd): the FD frames instead of what they replace
};

/// At an I/O cycle of `io_us` (0: the schema's own): the messages of every I/O cycle go out at it. The
/// command is ValveCommand (voltages), or with `valve_electronics` ValveSetpoint: one of the two. On
/// CAN FD the schema's FD frames (SensorsFd, ReferenceFd) replace the classic messages they carry.
BusLoadReport ComputeBusLoad(const BusSchema& schema, double nominal_bitrate, double data_bitrate, int io_us = 0,
                             bool valve_electronics = false);

}  // namespace hehpa::io_bridge
