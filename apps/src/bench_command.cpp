// SPDX-License-Identifier: Apache-2.0
// hehpa-emu bench: percentiles of the closed-loop step and the whole scenario's wall time.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/hil/session.h"

namespace hehpa::apps {
namespace {

// Per-step timing: the time between successive rows is the cost of one closed-loop step (measure,
// reference, controller, integrate).
class StepTimer final : public hil::TraceSink {
 public:
  void Append(const hil::TraceRow& /*row*/) override {
    const auto now = std::chrono::steady_clock::now();
    if (has_last_) step_us.push_back(std::chrono::duration<double, std::micro>(now - last_).count());
    last_ = now;
    has_last_ = true;
  }
  void Restart() { has_last_ = false; }
  std::vector<double> step_us;

 private:
  std::chrono::steady_clock::time_point last_;
  bool has_last_ = false;
};

class BenchCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("bench", "time the closed-loop step and the whole scenario");
    parameters_.AddTo(*command_, true);
    command_->add_flag("--json", as_json_, "one JSON object");
    command_->add_option("--repeats", repeats_, "runs of the scenario")->check(CLI::Range(1, 100000));
  }

  int Run(char** /*argv*/) override {
    const hil::ParameterSet set = parameters_.Load();
    hil::SessionConfig config;
    config.step_ns = parameters_.step_ns();
    config.duration_s = set.scenario.t_end;
    const profiles::SinusoidProfile profile(set.scenario);
    StepTimer timer;
    std::vector<double> scenario_ms;
    for (int r = 0; r < repeats_; ++r) {
      hil::ControllerSource controller(controller_ref::ControllerKind::kFtsmc, set, config.io_ns());
      timer.Restart();
      const hil::SessionResult result = hil::RunSession(set, config, profile, controller, {&timer});
      if (result.solver_failed) throw emulator::SetupError("bench: the scenario failed: " + result.failure.FlagName());
      scenario_ms.push_back(result.wall_time_s * 1e3);
    }
    const std::size_t steps = timer.step_us.size();
    const emulator::Percentiles step = emulator::ComputePercentiles(timer.step_us);
    const emulator::Percentiles scenario = emulator::ComputePercentiles(scenario_ms);
    const cli::json out = {{"step_us_p50", step.p50}, {"step_us_p99", step.p99},       {"step_us_p999", step.p999},
                           {"step_us_max", step.max}, {"scenario_ms", scenario.p50},   {"steps", steps},
                           {"repeats", repeats_},     {"step_us", parameters_.step_us}};
    if (as_json_) {
      std::cout << out.dump() << "\n";
    } else {
      std::printf("closed-loop step (sine, ftsmc, disturbance on), %zu steps over %d runs:\n", steps, repeats_);
      std::printf("  p50 %.3f us   p99 %.3f us   p99.9 %.3f us   max %.3f us\n", step.p50, step.p99, step.p999,
                  step.max);
      std::printf("  whole %s s scenario (median of %d): %.3f ms\n", emulator::FormatNumber(config.duration_s).c_str(),
                  repeats_, scenario.p50);
    }
    return kExitSuccess;
  }

 private:
  cli::ParameterOptions parameters_;
  bool as_json_ = false;
  int repeats_ = 20;
};

}  // namespace

std::unique_ptr<Subcommand> MakeBenchCommand() { return std::make_unique<BenchCommand>(); }

}  // namespace hehpa::apps
