// SPDX-License-Identifier: Apache-2.0
// hehpa-emu campaign and merge: fault campaigns on forked workers, and the join of their shards.
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/apps/plots.h"
#include "hehpa/campaign/campaign.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/trace_file.h"
#include "hehpa/hil/interrupt.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/fault_injection/campaign_spec.h"

namespace hehpa::apps {
namespace {

// "30s", "30 s" (seconds, up to a day) or "100runs", "100 runs" (whole runs). Throws ConfigError.
campaign::ProgressSettings ParseProgressEvery(const std::string& text) {
  campaign::ProgressSettings settings;
  settings.mode = campaign::ProgressSettings::Mode::kLines;
  const auto fail = [&]() -> campaign::ProgressSettings {
    throw emulator::ConfigError("--progress-every '" + text +
                                "': expected seconds or runs, as 30s or 100runs (a number and its unit)");
  };
  std::size_t digits = 0;
  while (digits < text.size() && (std::isdigit(static_cast<unsigned char>(text[digits])) || text[digits] == '.')) {
    ++digits;
  }
  std::size_t unit_at = digits;
  if (unit_at < text.size() && text[unit_at] == ' ') ++unit_at;
  const std::string unit = text.substr(unit_at);
  const std::optional<double> value = emulator::ParseNumber(text.substr(0, digits));
  if (digits == 0 || !value || !std::isfinite(*value) || *value <= 0) return fail();
  if (unit == "s") {
    if (*value > 86400) return fail();
    settings.every_s = *value;
  } else if (unit == "runs") {
    if (*value != std::floor(*value) || *value > 1e9) return fail();
    settings.every_runs = static_cast<std::size_t>(*value);
  } else {
    return fail();
  }
  return settings;
}

class CampaignCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand(
        "campaign", "run a fault campaign: every run of SPEC.yaml on N worker processes, results and a report in OUT");
    command_->add_option("spec", options_.spec_path, "campaign spec (YAML)")->required();
    command_->add_option("--out", options_.out_dir, "output directory (results.jsonl, report.html, ...)")
        ->required()
        ->check(cli::kNonEmpty);
    command_
        ->add_option("--jobs,-j", options_.jobs,
                     "worker processes (default 2; with --controller-cmd one per --can interface)")
        ->transform(cli::WholeIn(1, 4096));
    command_->add_flag("--resume", options_.resume, "run exactly the runs OUT/results.jsonl has no line for");
    command_->add_option("--shard", options_.shard, "I/N: only the I-th (from 0) of N disjoint slices")
        ->check(cli::kNonEmpty);
    command_->add_option("--replay", options_.replay, "run only this run, with its trace and plots, into OUT")
        ->transform(cli::WholeIn(0, 9999999));
    command_->add_option("--run-timeout", options_.run_timeout_s, "seconds before a run is killed as hung")
        ->check(cli::PositiveUpTo(1e6));
    command_
        ->add_option("--stop-grace", options_.stop_grace_s,
                     "seconds the running runs get to finish after a SIGINT/SIGTERM before they are killed")
        ->check(cli::PositiveUpTo(1e6));
    command_->add_option("--worst", options_.worst, "worst runs replayed with traces for the report")
        ->transform(cli::WholeIn(0, 100));
    command_->add_flag("--no-plots", no_plots_, "no PNGs in the report (no python3 needed)");
    command_
        ->add_option("--trace-format", options_.replay_trace.format,
                     "with --replay: csv (trace.csv), hdf5 (trace.h5) or mat (trace.mat), as sim's (plots need csv)")
        ->check(CLI::IsMember({"csv", "hdf5", "mat"}));
    command_
        ->add_option("--trace-every", options_.replay_trace.every,
                     "with --replay: keep every N-th I/O step in the trace, and every step where a fault starts or "
                     "ends")
        ->transform(cli::WholeIn(1, 1000000000));
    command_
        ->add_option("--progress-every", progress_every_,
                     "off a terminal (a Slurm or CI log): a progress line every N s (\"30s\") or every N runs "
                     "(\"100runs\"); on a terminal the line is rewritten in place; -q: none")
        ->transform(CLI::Validator(
            [](std::string& text) -> std::string {
              try {
                ParseProgressEvery(text);
              } catch (const emulator::ConfigError& e) {
                return e.what();
              }
              return {};
            },
            "Ns|Nruns"));
    command_
        ->add_option("--junit", options_.junit_path,
                     "also write the results as JUnit XML to this file (one testcase per run), for CI systems")
        ->check(cli::kNonEmpty);
    command_->add_flag("--bus-quantization", options_.bus_quantization,
                       "in-process runs: quantize commands and sensors as the bus codecs do");
    dds_.AddTo(*command_);
    command_
        ->add_option("--controller-cmd", options_.controller.command,
                     "run each run against this controller on the bus: a /bin/sh command line started per run, "
                     "with {iface} {dds_domain} {step_us} {params} {profile} {controller} {run} {seed} {run_dir} "
                     "{spec_dir} replaced (default: the spec's controller.command)")
        ->check(cli::kNonEmpty);
    command_->add_flag("--controller-attach", options_.controller.attach,
                       "run against a controller that stays up on the one --can interface (hehpa-ctrl --serve, a "
                       "box): runs one after another, each started by its Control(start)");
    command_
        ->add_option("--can", options_.controller.can_interfaces,
                     "IFACE[,IFACE...]: with --controller-cmd, one CAN interface per worker")
        ->delimiter(',')
        ->check(cli::kNonEmpty);
    mode_option_ =
        command_->add_option("--mode", mode_, "with --controller-cmd: lockstep (default; deterministic) or realtime")
            ->check(CLI::IsMember({"lockstep", "realtime"}));
    timeout_option_ =
        command_
            ->add_option("--controller-timeout", options_.controller.timeout_s,
                         "seconds the plant waits for the controller's start, and in lockstep for each tick, before "
                         "the run is controller_timeout (or controller_crashed if it ended)")
            ->check(cli::PositiveUpTo(1e6));
  }

  int Run(char** argv) override {
    const bool trace_options = options_.replay_trace.format != "csv" || options_.replay_trace.every != 1;
    if (trace_options && options_.replay < 0) {
      throw emulator::ConfigError(
          "--trace-format and --trace-every are for --replay: a campaign's runs write no trace");
    }
    if (options_.replay_trace.format != "csv" && !no_plots_) {
      throw emulator::ConfigError("--trace-format " + options_.replay_trace.format +
                                  ": the replay's plots are drawn from trace.csv; add --no-plots");
    }
    if (!hil::TraceFormatAvailable(options_.replay_trace.format)) cli::ContinueInDdsTwin(argv);
    TakeTheSpecsController();
    options_.progress = ParseProgressEvery(progress_every_);
    if (!hil::LogEnabled(hil::LogLevel::kInfo)) {
      options_.progress.mode = campaign::ProgressSettings::Mode::kOff;
    } else if (isatty(STDERR_FILENO) != 0) {
      options_.progress.mode = campaign::ProgressSettings::Mode::kTerminal;
    } else {
      hil::SetLogTimestamps(true);  // a log read later: each line says when
    }
    if (dds_.enabled && !io_bridge::RegisteredDdsTransport().available()) cli::ContinueInDdsTwin(argv);
    PythonPlotter plotter;
    options_.plotter = no_plots_ ? nullptr : &plotter;
    options_.controller.realtime = mode_ == "realtime";
    options_.controller.dds = dds_.enabled;
    if (dds_.enabled) options_.controller.dds_options = dds_.Resolve();
    options_.interrupt = hil::InstallInterruptHandlers();
    const bool passed = campaign::RunCampaign(options_);
    if (*options_.interrupt != 0) {
      hil::LogError("campaign interrupted by " + std::string(hil::SignalName(*options_.interrupt)) +
                    ": the runs recorded so far are in " + options_.out_dir + "; --resume continues");
      return hil::InterruptedExitCode(*options_.interrupt);
    }
    return passed ? kExitSuccess : kExitCampaignFailures;
  }

 private:
  // The spec's `controller: {command, transport, mode, timeout}`, where the command line gives none.
  void TakeTheSpecsController() {
    if (!options_.controller.command.empty() || options_.controller.attach) return;
    const fault_injection::CampaignSpec spec = fault_injection::LoadCampaignSpec(options_.spec_path);
    if (!spec.bus_controller) return;
    const fault_injection::BusControllerSpec& bus = *spec.bus_controller;
    options_.controller.command = bus.command;
    if (bus.mode && mode_option_->count() == 0) mode_ = *bus.mode;
    if (bus.timeout_s && timeout_option_->count() == 0) options_.controller.timeout_s = *bus.timeout_s;
    if (bus.transport == "dds") {
      if (!options_.controller.can_interfaces.empty()) {
        throw emulator::ConfigError(spec.origin + ": controller.transport is dds, but --can was given");
      }
      dds_.enabled = true;
    } else if (options_.controller.can_interfaces.empty() && !dds_.enabled) {
      throw emulator::ConfigError(spec.origin +
                                  ": controller.transport is can: give the workers' interfaces, --can IF[,IF...]");
    }
  }

  std::string progress_every_ = "10s";
  campaign::CampaignOptions options_;
  cli::DdsCliOptions dds_;
  CLI::Option* mode_option_ = nullptr;
  CLI::Option* timeout_option_ = nullptr;
  std::string mode_ = "lockstep";
  bool no_plots_ = false;
};

class MergeCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ = app.add_subcommand("merge", "join the results of a campaign's shards and report");
    command_->add_option("shards", inputs_, "the shards' --out folders")->required();
    command_->add_option("--out", out_, "output directory")->required()->check(cli::kNonEmpty);
    command_->add_flag("--no-plots", no_plots_, "no PNGs in the report");
    command_->add_option("--junit", junit_, "also write the merged results as JUnit XML to this file")
        ->check(cli::kNonEmpty);
  }

  int Run(char** /*argv*/) override {
    PythonPlotter plotter;
    return campaign::RunCampaignMerge(out_, inputs_, no_plots_ ? nullptr : &plotter, junit_) ? kExitSuccess
                                                                                             : kExitCampaignFailures;
  }

 private:
  std::string out_;
  std::string junit_;
  std::vector<std::string> inputs_;
  bool no_plots_ = false;
};

}  // namespace

std::unique_ptr<Subcommand> MakeCampaignCommand() { return std::make_unique<CampaignCommand>(); }
std::unique_ptr<Subcommand> MakeMergeCommand() { return std::make_unique<MergeCommand>(); }

}  // namespace hehpa::apps
