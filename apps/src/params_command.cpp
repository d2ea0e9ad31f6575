// SPDX-License-Identifier: Apache-2.0
// hehpa-emu params: the effective parameter set after the file and the overrides.
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/exit_codes.h"

namespace hehpa::apps {
namespace {

class ParamsCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("params", "print the effective parameter set");
    parameters_.AddTo(*command_, true);
    command_->add_flag("--json", as_json_, "as {section: {key: value}} in SI");
  }

  int Run(char** /*argv*/) override {
    const hil::ParameterSet set = parameters_.Load();
    const cli::json values = hil::ParameterSetToJson(set);
    if (as_json_) {
      std::cout << values.dump(1) << "\n";
      return kExitSuccess;
    }
    for (const emulator::ParameterInfo& info : hil::ParameterSchema()) {
      std::printf("%-10s %-22s %-14s %-8s %-16s %s\n", info.section.c_str(), info.key.c_str(),
                  values[info.section][info.key].dump().c_str(), info.unit.c_str(),
                  info.range.empty() ? "" : info.range.c_str(), info.note.c_str());
    }
    return kExitSuccess;
  }

 private:
  cli::ParameterOptions parameters_;
  bool as_json_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> MakeParamsCommand() { return std::make_unique<ParamsCommand>(); }

}  // namespace hehpa::apps
