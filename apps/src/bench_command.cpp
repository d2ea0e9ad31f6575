// SPDX-License-Identifier: Apache-2.0
// hehpa-emu bench: percentiles of the closed-loop step and the whole scenario's wall time, for the
// configured integrator and CVODE beside it, with the machine's noise floor measured the same way.
#include <algorithm>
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

// A dependent chain of multiply-adds: a fixed amount of work with no memory traffic and no branches
// on data, the yardstick the shared machine's own interruptions are measured with.
double FixedWork(long iterations, double x) {
  for (long i = 0; i < iterations; ++i) x = x * 0.9999999 + 1e-7;
  return x;
}

// The platform's noise floor at the step's size: FixedWork calibrated to take `target_us`, timed
// `count` times back to back exactly as the steps are (the time between successive stamps).
emulator::Percentiles NoiseFloor(double target_us, std::size_t count) {
  using Clock = std::chrono::steady_clock;
  volatile double sink = 1.0;
  long iterations = 1000;
  // The least disturbed of five calibrations: the machine's quiet speed, as the step's p50 is.
  double per_iteration_us = 1e300;
  for (int trial = 0; trial < 5; ++trial) {
    const auto started = Clock::now();
    for (int i = 0; i < 200; ++i) sink = FixedWork(iterations, sink);
    per_iteration_us =
        std::min(per_iteration_us, std::chrono::duration<double, std::micro>(Clock::now() - started).count() /
                                       (200.0 * static_cast<double>(iterations)));
  }
  iterations = std::max(1L, static_cast<long>(target_us / per_iteration_us));
  std::vector<double> us;
  us.reserve(count);
  auto last = Clock::now();
  for (std::size_t i = 0; i < count; ++i) {
    sink = FixedWork(iterations, sink);
    const auto now = Clock::now();
    us.push_back(std::chrono::duration<double, std::micro>(now - last).count());
    last = now;
  }
  return emulator::ComputePercentiles(us);
}

struct MethodTimes {
  std::vector<double> step_us, scenario_ms;
};

class BenchCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("bench", "time the closed-loop step and the whole scenario");
    parameters_.AddTo(*command_, true);
    command_->add_flag("--json", as_json_, "one JSON object");
    command_->add_option("--repeats", repeats_, "runs of the scenario (per method)")
        ->transform(cli::WholeIn(1, 100000));
    command_->add_flag("--no-cvode", no_cvode_, "do not time CVODE beside the configured method");
  }

  int Run(char** /*argv*/) override {
    const hil::ParameterSet set = parameters_.Load();
    hil::SessionConfig config;
    config.step_ns = parameters_.step_ns();
    config.duration_s = set.scenario.t_end;
    const profiles::SinusoidProfile profile(set.scenario);
    // The configured method, and CVODE beside it, the repeats interleaved: one sitting, one machine state.
    std::vector<hil::ParameterSet> sets = {set};
    if (!no_cvode_ && set.solver.method != emulator::IntegrationMethod::kCvode) {
      sets.push_back(set);
      sets.back().solver.method = emulator::IntegrationMethod::kCvode;
    }
    std::vector<MethodTimes> times(sets.size());
    for (int r = 0; r < repeats_; ++r) {
      for (std::size_t m = 0; m < sets.size(); ++m) {
        // Each step timed in one run, the whole scenario in another: the step timer's two clock reads
        // per step are instrumentation, not the scenario's cost.
        StepTimer timer;
        for (const bool timed : {true, false}) {
          hil::ControllerSource controller(controller_ref::ControllerKind::kFtsmc, sets[m], config.io_ns());
          std::vector<hil::TraceSink*> sinks;
          if (timed) sinks.push_back(&timer);
          const hil::SessionResult result = hil::RunSession(sets[m], config, profile, controller, sinks);
          if (result.solver_failed) {
            throw emulator::SetupError("bench: the scenario failed: " + result.failure.FlagName());
          }
          if (!timed) times[m].scenario_ms.push_back(result.wall_time_s * 1e3);
        }
        times[m].step_us.insert(times[m].step_us.end(), timer.step_us.begin(), timer.step_us.end());
      }
    }
    const emulator::Percentiles step = emulator::ComputePercentiles(times[0].step_us);
    const emulator::Percentiles noise = NoiseFloor(step.p50, times[0].step_us.size());
    const auto figures = [](MethodTimes t) {  // a copy: ComputePercentiles sorts
      const emulator::Percentiles p = emulator::ComputePercentiles(t.step_us);
      return cli::json{{"step_us_p50", p.p50},
                       {"step_us_p99", p.p99},
                       {"step_us_p999", p.p999},
                       {"step_us_max", p.max},
                       {"scenario_ms", emulator::ComputePercentiles(t.scenario_ms).p50}};
    };
    cli::json out = figures(times[0]);
    out["method"] = emulator::ToString(set.solver.method);
    out["steps"] = times[0].step_us.size();
    out["repeats"] = repeats_;
    out["step_us"] = parameters_.step_us;
    out["noise_floor"] = {{"work_us_p50", noise.p50},
                          {"work_us_p99", noise.p99},
                          {"work_us_p999", noise.p999},
                          {"work_us_max", noise.max}};
    if (sets.size() > 1) out["cvode"] = figures(times[1]);
    if (as_json_) {
      std::cout << out.dump() << "\n";
      return kExitSuccess;
    }
    std::printf("closed-loop step (sine, ftsmc, disturbance on), %zu steps per method over %d interleaved runs:\n",
                times[0].step_us.size(), repeats_);
    std::printf("  %-28s %9s %9s %9s %9s %12s\n", "", "p50 [us]", "p99", "p99.9", "max", "scenario [ms]");
    const auto row = [](const std::string& name, const emulator::Percentiles& p, const std::string& scenario) {
      std::printf("  %-28s %9.3f %9.3f %9.3f %9.3f %12s\n", name.c_str(), p.p50, p.p99, p.p999, p.max,
                  scenario.c_str());
    };
    for (std::size_t m = 0; m < sets.size(); ++m) {
      char scenario[32];
      std::snprintf(scenario, sizeof scenario, "%.3f", emulator::ComputePercentiles(times[m].scenario_ms).p50);
      row(std::string(emulator::ToString(sets[m].solver.method)), emulator::ComputePercentiles(times[m].step_us),
          scenario);
    }
    row("noise floor (fixed work)", noise, "");
    std::printf(
        "  the noise floor: a fixed workload of the first row's p50, timed the same way; the machine's\n"
        "  interruptions set its tail, which the step's tail is to be read against\n");
    return kExitSuccess;
  }

 private:
  cli::ParameterOptions parameters_;
  bool as_json_ = false;
  bool no_cvode_ = false;
  int repeats_ = 20;
};

}  // namespace

std::unique_ptr<Subcommand> MakeBenchCommand() { return std::make_unique<BenchCommand>(); }

}  // namespace hehpa::apps
