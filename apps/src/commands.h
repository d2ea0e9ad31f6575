// SPDX-License-Identifier: Apache-2.0
#pragma once
// The subcommands of hehpa-emu, one file each: each registers its options on the command line and
// runs when it was chosen. Setup errors are thrown (emulator::ConfigError, hil::BusPeerError, ...);
// hehpa_emu.cpp maps them to exit codes.

#include <memory>

#include <CLI/CLI.hpp>

namespace hehpa::apps {

class Subcommand {
 public:
  virtual ~Subcommand() = default;
  /// Adds the subcommand and its options to `app`.
  virtual void Register(CLI::App& app) = 0;
  /// Runs it; `argv` as given (a DDS run execs hehpa-emu's twin with it). Returns the exit code.
  virtual int Run(char** argv) = 0;
  bool chosen() const { return command_ != nullptr && command_->parsed(); }

 protected:
  CLI::App* command_ = nullptr;
};

std::unique_ptr<Subcommand> MakeSimCommand();
std::unique_ptr<Subcommand> MakeRunCommand();
std::unique_ptr<Subcommand> MakeParamsCommand();
std::unique_ptr<Subcommand> MakeBenchCommand();
std::unique_ptr<Subcommand> MakeBusLoadCommand();
std::unique_ptr<Subcommand> MakeDbcCommand();
std::unique_ptr<Subcommand> MakeIdlCommand();
std::unique_ptr<Subcommand> MakeCampaignCommand();
std::unique_ptr<Subcommand> MakeMergeCommand();

}  // namespace hehpa::apps
