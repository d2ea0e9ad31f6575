// SPDX-License-Identifier: Apache-2.0
// hehpa-emu dbc and idl: the bus contract as a DBC file, as DDS IDL and as ROS 2 messages, all
// generated from the one bus schema.
#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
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
  }
  int Run(char** /*argv*/) override {
    std::cout << io_bridge::GenerateDbc(io_bridge::BusSchema::Builtin());
    return kExitSuccess;
  }
};

class IdlCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("idl", "print the bus contract as DDS IDL (io_bridge/hehpa.idl)");
    command_->add_option("--ros2-dir", ros2_dir_,
                         "also write the ROS 2 message files (io_bridge/ros2/hehpa/msg/*.msg) into this folder");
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
