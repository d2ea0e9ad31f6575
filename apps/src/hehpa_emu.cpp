// SPDX-License-Identifier: Apache-2.0
// hehpa-emu's front door: the subcommands (one file each), parsed with CLI11, and the one mapping of
// setup errors to exit codes (exit_codes.h).
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>
#include <memory>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/cli.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/apps/plots.h"
#include "hehpa/emulator/build_info.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/plant_bus_node.h"

namespace hehpa::apps {

int RunHehpaEmu(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe is a write error to report, not a silent death
  CLI::App app{"HEHPA-HIL: plant emulator of the hybrid electro-hydraulic/pneumatic actuator"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // --help shows each option's default
  app.footer(cli::kExitCodeFooter);
  app.set_version_flag("--version", emulator::VersionLine(std::filesystem::path(argv[0]).filename().string()),
                       "print the version, the source commit and the build type, and exit");
  cli::LogFlags log_flags;
  log_flags.AddTo(app);
  std::vector<std::unique_ptr<Subcommand>> commands;
  for (auto make : {MakeSimCommand, MakeRunCommand, MakeParamsCommand, MakeBenchCommand, MakeBusLoadCommand,
                    MakeDbcCommand, MakeIdlCommand, MakeCampaignCommand, MakeMergeCommand}) {
    commands.push_back(make());
    commands.back()->Register(app);
  }
  int exit_code = 0;
  if (cli::ParseCommandLine(app, argc, argv, "hehpa-emu", exit_code)) return exit_code;
  log_flags.Apply("hehpa-emu");

  try {
    for (const auto& command : commands) {
      if (!command->chosen()) continue;
      const int code = command->Run(argv);
      // What went to standard output is an output too: a full disk or a closed pipe there is an error.
      std::cout.flush();
      if (!std::cout || std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
        hil::LogError(std::string("writing to standard output failed: ") + std::strerror(errno));
        return code == kExitSuccess ? kExitOtherError : code;
      }
      return code;
    }
  } catch (const emulator::ConfigError& e) {
    hil::LogError(e.what());
    return kExitUsageError;
  } catch (const hil::BusPeerError& e) {
    hil::LogError(e.what());
    return kExitBusPeer;
  } catch (const PlotError& e) {
    hil::LogError(std::string("plots: ") + e.what());
    return kExitOtherError;
  } catch (const std::bad_alloc&) {
    hil::LogError("out of memory (a trace or a campaign too large for this machine's memory?)");
    return kExitOtherError;
  } catch (const std::exception& e) {
    hil::LogError(e.what());
    return kExitOtherError;
  }
  return kExitOtherError;
}

}  // namespace hehpa::apps
