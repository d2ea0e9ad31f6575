// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/bus_load.h"

#include <cmath>
#include <set>
#include <string>

namespace hehpa::io_bridge {

int ClassicFrameBitsWorstCase(int bytes) {
  // SOF 1, id 11, RTR 1, IDE 1, r0 1, DLC 4, data 8n, CRC 15: 34 + 8n bits exposed to stuffing; CRC
  // delimiter 1, ACK 2, EOF 7 and interframe space 3 are not.
  const int stuffable = 34 + 8 * bytes;
  return stuffable + (stuffable - 1) / 4 + 13;
}

double FdFrameSecondsWorstCase(int bytes, double nominal_bitrate, double data_bitrate) {
  // Nominal rate: SOF 1, id 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1 (stuffable), then CRC delimiter 1,
  // ACK 2, EOF 7, IFS 3. Data rate: ESI 1, DLC 4, data 8n (stuffable, dynamic stuffing continues from
  // the arbitration phase), stuff count 4 and CRC 17 (n <= 16) or 21, with a fixed stuff bit before
  // every 4 bits of those.
  const int arbitration = 17;
  const int dynamic = 5 + 8 * bytes;
  const int crc = bytes <= 16 ? 17 : 21;
  const int fixed = 4 + crc;
  const int stuff = (arbitration + dynamic - 1) / 4;  // worst case over both phases
  const int arbitration_stuff = (arbitration - 1) / 4;
  const double nominal_bits = arbitration + arbitration_stuff + 13;
  const double data_bits = dynamic + (stuff - arbitration_stuff) + fixed + std::ceil(fixed / 4.0);
  return nominal_bits / nominal_bitrate + data_bits / data_bitrate;
}

BusLoadReport ComputeBusLoad(const BusSchema& schema, double nominal_bitrate, double data_bitrate, int io_us,
                             bool valve_electronics) {
  BusLoadReport report;
  const std::string unused_command = valve_electronics ? "ValveCommand" : "ValveSetpoint";
  std::set<std::string> replaced_on_fd;  // classic messages a CAN FD frame carries instead
  for (const MessageSpec& m : schema.messages()) replaced_on_fd.insert(m.replaces.begin(), m.replaces.end());
  for (const MessageSpec& m : schema.messages()) {
    if (m.cycle_time_us <= 0 || m.name == unused_command) continue;
    MessageLoad load;
    load.name = m.name;
    load.id = m.id;
    load.bytes = m.length;
    load.fd = m.fd;
    load.cycle_time_us = schema.CycleTimeUs(m, io_us);
    const double per_second = 1e6 / load.cycle_time_us;
    if (!m.fd) {  // on a classic bus
      load.classic_bits = ClassicFrameBitsWorstCase(m.length);
      load.classic_load = load.classic_bits * per_second / nominal_bitrate;
    }
    if (!replaced_on_fd.contains(m.name)) {  // on a CAN FD bus (--can-fd)
      load.fd_load = FdFrameSecondsWorstCase(m.length, nominal_bitrate, data_bitrate) * per_second;
    }
    report.classic_load += load.classic_load;
    report.fd_load += load.fd_load;
    report.messages.push_back(load);
  }
  return report;
}

}  // namespace hehpa::io_bridge
