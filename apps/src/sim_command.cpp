// SPDX-License-Identifier: Apache-2.0
// hehpa-emu sim: the plant from t = 0, closed loop under the reference controller or open loop from
// recorded valve inputs, as fast as possible or paced by the wall clock.
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/apps/plots.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/hil/trace_file.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/output_files.h"
#include "run_outputs.h"

namespace hehpa::apps {
namespace {

using emulator::ConfigError;

class SimCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("sim", "closed- or open-loop run, as fast as possible or in real time");
    run_.AddTo(*command_);
    command_->add_option("--controller", controller_, "ftsmc, smc, or none (open loop)")
        ->check(CLI::IsMember({"ftsmc", "smc", "none"}));
    command_
        ->add_option("--valve-input", valve_input_,
                     "CSV with columns t[s],u_s[V],u_PC[V], each row held until the next (--controller none)")
        ->check(cli::kNonEmpty);
    command_->add_option("--mode", mode_, "free (as fast as possible) or realtime (paced by the wall clock)")
        ->check(CLI::IsMember({"free", "realtime"}));
    command_->add_flag("--bus-quantization", bus_quantization_,
                       "pass sensors and commands through the bus codec's scaling, as run over CAN would");
    command_->add_flag("--plots", plots_, "draw PNG plots into OUT/plots");
    command_->add_flag("--compare", compare_, "run ftsmc and smc and draw them together");
  }

  int Run(char** argv) override;

 private:
  RunOptions run_;
  std::string controller_ = "ftsmc";
  std::string valve_input_;
  std::string mode_ = "free";
  bool bus_quantization_ = false;
  bool plots_ = false;
  bool compare_ = false;
};

int SimCommand::Run(char** argv) {
  if (plots_ && run_.trace_format != "csv") {
    throw emulator::ConfigError("--plots draws from trace.csv: it needs --trace-format csv");
  }
  if (!hil::TraceFormatAvailable(run_.trace_format)) cli::ContinueInDdsTwin(argv);  // the programs with HDF5
  if (run_.live_port >= 0 && mode_ != "realtime") {
    throw emulator::ConfigError(
        "--live shows a run as it goes: it needs --mode realtime (a free run is over before "
        "a client could connect)");
  }
  if (run_.live_port >= 0 && compare_) {
    throw emulator::ConfigError("--live shows one run: it cannot be combined with --compare");
  }
  if (compare_ && controller_ == "none") {
    throw emulator::ConfigError("--compare runs ftsmc against smc; it cannot be combined with --controller none");
  }
  if (!valve_input_.empty() && controller_ != "none") {
    throw emulator::ConfigError("--valve-input replays recorded inputs open loop; it needs --controller none");
  }
  const hil::ParameterSet set = run_.parameters.Load();
  emulator::StepCount(set.scenario.t_end, run_.parameters.step_ns());  // a whole number of steps, checked up front
  const std::unique_ptr<profiles::AccelerationProfile> profile =
      profiles::MakeAccelerationProfile(run_.profile, set.scenario);
  std::optional<profiles::ValveInputSchedule> schedule;
  if (!valve_input_.empty()) schedule = profiles::ValveInputSchedule::FromCsv(valve_input_, set.plant);
  const fs::path out_dir(run_.out_dir);
  const hil::DirectoryLock lock(out_dir, "--out");  // one run per directory: a second is refused

  const std::optional<fault_injection::FaultScenario> scenario =
      run_.LoadFaultScenario(set.scenario.t_end, /*controller_on_bus=*/run_.live_port >= 0);  // live clients command
  if (scenario && scenario->HasBusFaults()) {
    throw emulator::ConfigError(scenario->origin +
                                ": bus faults act on a transport: give this scenario to `run` (sim has no bus)");
  }
  const std::vector<std::string> controllers =
      compare_ ? std::vector<std::string>{"ftsmc", "smc"} : std::vector<std::string>{controller_};
  std::vector<std::pair<std::string, RunOutputs>> runs;
  std::vector<std::pair<std::string, std::string>> traces;
  int exit_code = kExitSuccess;
  for (const auto& controller : controllers) {
    const fs::path dir = compare_ ? out_dir / controller : out_dir;
    if (mode_ == "realtime") hil::SetLogTimestamps(true);  // a bench run's messages say when
    hil::SessionConfig config = run_.Session(set, mode_ == "realtime");
    std::optional<hil::ScenarioBinding> faults;
    if (scenario) config.faults = &faults.emplace(*scenario, set, config.step_ns);
    std::unique_ptr<hil::ValveSource> source;
    if (controller == "none") {
      if (config.valve_electronics) {
        throw emulator::ConfigError(
            "--valve-electronics on needs a controller: --valve-input replays voltages, not spool setpoints");
      }
      source = std::make_unique<hil::ScheduleSource>(schedule ? &*schedule : nullptr);
    } else {
      source = std::make_unique<hil::ControllerSource>(
          controller == "ftsmc" ? controller_ref::ControllerKind::kFtsmc : controller_ref::ControllerKind::kSmc, set,
          config.io_ns(), config.valve_electronics);
    }
    std::unique_ptr<hil::ValveSource> quantized;
    if (bus_quantization_) quantized = std::make_unique<hil::QuantizingSource>(*source);
    RunOutputs outputs = RunInto(run_, set, config, controller, *profile, quantized ? *quantized : *source,
                                 /*controller_internal_columns=*/true, dir);
    outputs.summary["run"]["mode"] = mode_;
    outputs.summary["run"]["bus_quantization"] = bus_quantization_;
    CloseTrace(outputs);
    hil::WriteJsonFile(dir / "summary.json", outputs.summary);
    if (outputs.exit_code != kExitSuccess) exit_code = outputs.exit_code;
    const bool interrupted = outputs.result.interrupted_by != 0;
    runs.emplace_back(controller, std::move(outputs));
    if (run_.trace == "full") traces.emplace_back(controller, (dir / run_.TraceFileName()).string());
    if (interrupted) break;  // --compare: the other controller's run is not started
  }
  if (compare_) {
    json combined;
    for (const auto& [label, outputs] : runs) combined[label] = outputs.summary;
    hil::WriteJsonFile(out_dir / "compare.json", combined);
  }
  std::vector<std::pair<std::string, const RunOutputs*>> columns;
  columns.reserve(runs.size());
  for (const auto& [label, outputs] : runs) columns.emplace_back(label, &outputs);
  PrintSummary(std::cout, columns);
  WriteRunJUnit(run_, "sim", columns);
  for (const auto& [label, trace] : traces) std::cout << "  trace " << trace << "\n";
  if (plots_) {
    if (traces.empty()) throw emulator::ConfigError("--plots needs a trace: drop --trace off");
    RenderPlots((out_dir / "plots").string(), traces);
    std::cout << "  plots " << (out_dir / "plots").string() << "/ (acceleration.png, overview.png, ...)\n";
  }
  return exit_code;
}

}  // namespace

std::unique_ptr<Subcommand> MakeSimCommand() { return std::make_unique<SimCommand>(); }

}  // namespace hehpa::apps
