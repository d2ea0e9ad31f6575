// SPDX-License-Identifier: Apache-2.0
// hehpa-emu bus-load: the contract's cyclic messages at their cycle times on classic CAN and CAN FD.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/io_bridge/bus_load.h"

namespace hehpa::apps {
namespace {

using cli::json;

class BusLoadCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("bus-load", "the bus contract's load at its cycle times, classic CAN and CAN FD");
    command_->add_option("--bitrate", bitrate_, "nominal bit rate [bit/s]")->required()->check(cli::PositiveUpTo(1e9));
    command_->add_option("--data-bitrate", data_bitrate_, "CAN FD data-phase bit rate [bit/s]")
        ->check(cli::PositiveUpTo(1e9));
    command_->add_option("--io-us", io_us_, "at this I/O cycle [us] (default: the schema's, 100)")
        ->transform(cli::WholeIn(1, 1000000));
    command_
        ->add_option("--valve-electronics", valve_electronics_,
                     "on: the contract with spool setpoints (ValveSetpoint) instead of voltages (ValveCommand)")
        ->check(CLI::IsMember({"on", "off"}));
    command_->add_flag("--can-fd", can_fd_,
                       "the bus is CAN FD (run --can-fd): judge the CAN FD column, in which the FD frames "
                       "SensorsFd and ReferenceFd replace the classic sensor and reference frames");
    command_->add_flag("--json", as_json_, "as JSON");
  }

  int Run(char** /*argv*/) override {
    if (!(bitrate_ > 0) || !(data_bitrate_ > 0)) {
      throw emulator::ConfigError("--bitrate and --data-bitrate must be positive");
    }
    const io_bridge::BusLoadReport load = io_bridge::ComputeBusLoad(io_bridge::BusSchema::Builtin(), bitrate_,
                                                                    data_bitrate_, io_us_, valve_electronics_ == "on");
    if (as_json_) {
      json messages = json::array();
      for (const auto& m : load.messages) {
        messages.push_back({{"name", m.name},
                            {"id", m.id},
                            {"bytes", m.bytes},
                            {"fd", m.fd},
                            {"cycle_time_us", m.cycle_time_us},
                            {"classic_bits", m.classic_bits},
                            {"classic_load", m.classic_load},
                            {"fd_load", m.fd_load}});
      }
      std::cout << json{{"bitrate", bitrate_},
                        {"data_bitrate", data_bitrate_},
                        {"io_us", io_us_ > 0 ? io_us_ : io_bridge::BusSchema::Builtin().io_cycle_us()},
                        {"valve_electronics", valve_electronics_ == "on"},
                        {"can_fd", can_fd_},
                        {"classic_load", load.classic_load},
                        {"fd_load", load.fd_load},
                        {"load", can_fd_ ? load.fd_load : load.classic_load},
                        {"messages", messages}}
                       .dump(1)
                << "\n";
      return kExitSuccess;
    }
    std::printf("bus load at %s bit/s (CAN FD data phase %s bit/s), I/O cycle %d us, worst-case bit stuffing\n",
                emulator::FormatNumber(bitrate_).c_str(), emulator::FormatNumber(data_bitrate_).c_str(),
                io_us_ > 0 ? io_us_ : io_bridge::BusSchema::Builtin().io_cycle_us());
    std::printf("  %-22s %5s %5s %10s %6s %10s %10s\n", "message", "id", "bytes", "cycle [us]", "bits", "classic",
                "CAN FD");
    // A "-": not sent on that bus (an FD frame on classic CAN, or a classic one an FD frame replaces).
    const auto percent = [](double fraction, bool sent) {
      char cell[16];
      if (sent) {
        std::snprintf(cell, sizeof cell, "%9.2f%%", 100 * fraction);
      } else {
        std::snprintf(cell, sizeof cell, "%10s", "-");
      }
      return std::string(cell);
    };
    for (const auto& m : load.messages) {
      std::printf("  %-22s 0x%03X %5d %10d %6d %s %s\n", m.name.c_str(), m.id, m.bytes, m.cycle_time_us, m.classic_bits,
                  percent(m.classic_load, !m.fd).c_str(), percent(m.fd_load, m.fd_load > 0).c_str());
    }
    std::printf("  %-22s %5s %5s %10s %6s %9.2f%% %9.2f%%\n", "total", "", "", "", "", 100 * load.classic_load,
                100 * load.fd_load);
    const double used = can_fd_ ? load.fd_load : load.classic_load;
    std::printf("  %s: %.1f%% of the bus%s\n", can_fd_ ? "CAN FD (--can-fd)" : "classic CAN", 100 * used,
                used > 0.7 ? ", above 70%" : "");
    return kExitSuccess;
  }

 private:
  double bitrate_ = 0, data_bitrate_ = 2e6;
  int io_us_ = 0;
  std::string valve_electronics_ = "off";
  bool can_fd_ = false;
  bool as_json_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> MakeBusLoadCommand() { return std::make_unique<BusLoadCommand>(); }

}  // namespace hehpa::apps
