// SPDX-License-Identifier: Apache-2.0
// hehpa-emu dbc and idl: the bus contract as a DBC file, as DDS IDL and as ROS 2 messages, all
// generated from the one bus schema.
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/io_bridge/dbc.h"
#include "hehpa/io_bridge/idl.h"

namespace hehpa::apps {
namespace {

namespace fs = std::filesystem;

class DbcCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("dbc", "print the bus contract as a DBC file (io_bridge/hehpa.dbc)");
    command_
        ->add_option("--io-us", io_us_,
                     "the I/O cycle the cycle times are written for (GenMsgCycleTime, CycleTime_us); default the "
                     "schema's bus.io_cycle_us (100)")
        ->transform(cli::WholeIn(1, 1000000));
  }
  int Run(char** /*argv*/) override {
    const io_bridge::BusSchema& schema = io_bridge::BusSchema::Builtin();
    std::cout << io_bridge::GenerateDbc(schema, io_us_);
    const int io_us = io_us_ > 0 ? io_us_ : schema.io_cycle_us();
    if (io_us % 1000 != 0) {
      hil::LogInfo("dbc: note: GenMsgCycleTime counts whole milliseconds, so the messages sent every " +
                   std::to_string(io_us) +
                   " us carry their cycle in CycleTime_us only; for a bench DBC give the bench's cycle (--io-us 1000)");
    }
    return kExitSuccess;
  }

 private:
  int io_us_ = 0;
};

class IdlCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("idl", "print the bus contract as DDS IDL (io_bridge/hehpa.idl)");
    command_
        ->add_option("--ros2-dir", ros2_dir_,
                     "also write the ROS 2 message files (io_bridge/ros2/hehpa/msg/*.msg) into this folder")
        ->check(cli::kNonEmpty);
  }
  int Run(char** /*argv*/) override {
    if (!ros2_dir_.empty()) {
      std::error_code error;
      fs::create_directories(ros2_dir_, error);
      if (error) throw emulator::ConfigError("--ros2-dir '" + ros2_dir_ + "': " + error.message());
      for (const auto& [file, text] : io_bridge::GenerateRos2Messages(io_bridge::BusSchema::Builtin())) {
        hil::WriteTextFile(fs::path(ros2_dir_) / file, text);
      }
    }
    std::cout << io_bridge::GenerateIdl(io_bridge::BusSchema::Builtin());
    return kExitSuccess;
  }

 private:
  std::string ros2_dir_;
};

}  // namespace

std::unique_ptr<Subcommand> MakeDbcCommand() { return std::make_unique<DbcCommand>(); }
std::unique_ptr<Subcommand> MakeIdlCommand() { return std::make_unique<IdlCommand>(); }

}  // namespace hehpa::apps
