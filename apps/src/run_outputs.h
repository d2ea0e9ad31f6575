// SPDX-License-Identifier: Apache-2.0
#pragma once
// What `sim` and `run` share: the options of a run's shape and outputs, one session written into a
// directory (trace.csv, summary.json, the messages a user needs on failure), and the terminal summary.

#include <filesystem>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "cli_common.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/hil/trace_file.h"
#include "hehpa/hil/run_summary.h"
#include "hehpa/hil/interrupt.h"
#include "hehpa/hil/session.h"
#include "hehpa/profiles/profiles.h"

namespace hehpa::apps {

namespace fs = std::filesystem;
using cli::json;

/// What a sim or run writes, and how it ended: summary.json's content, and the figures it was made
/// from (the terminal report prints those, never the JSON back).
// NOLINTNEXTLINE(bugprone-exception-escape): clang-tidy 14 misreads nlohmann::json's noexcept move
struct RunOutputs {
  json summary;
  /// kExitSuccess, kExitSolverFailure, kExitRealtimeOverrun, or kExitCampaignFailures (the scenario's
  /// acceptance criteria failed)
  int exit_code = 0;
  hil::RunDescription description;
  hil::RunFigures figures;
  hil::SessionResult result;
  std::optional<std::uint64_t> bus_rejected;  ///< a bus run's rejected frames or samples
  /// The acceptance criteria the run failed: the scenario's, or without any only a solver failure and
  /// a halting overrun. Empty: it passed.
  std::vector<std::string> failed;
  bool judged = false;                    ///< the scenario carries acceptance criteria (summary.json's "acceptance")
  std::unique_ptr<hil::TraceFile> trace;  ///< written, to be closed by CloseTrace once the summary is whole
};

/// Options of the outputs and of the run's shape that sim and run share.
struct RunOptions {
  cli::ParameterOptions parameters;
  std::string profile = "sine";
  std::string disturbance = "on";
  std::string out_dir;
  std::string scenario_file;
  std::string junit_path;
  std::string trace = "full";
  std::string trace_format = "csv";
  int trace_every = 1;  ///< keep every N-th I/O step (and each fault's start and end)
  int io_us = 0;        ///< 0: the step
  std::string valve_electronics = "off";
  std::string on_overrun = "halt";
  int spin_us = 30;
  int cpu = -1;
  int live_port = -1;  ///< --live PORT (0: any free port); -1: no live view
  std::string live_bind = "127.0.0.1";
  double live_hz = 50;

  void AddTo(CLI::App& command) {
    parameters.AddTo(command, true);
    command.add_option("--profile", profile, "sine, pulse, or a CSV file with columns t[s],a_T[m/s^2]")
        ->check(cli::kNonEmpty);
    command.add_option("--disturbance", disturbance, "composite disturbance Phi_D: on or off")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--out", out_dir, "output directory (trace.csv, summary.json, plots/)")
        ->required()
        ->check(cli::kNonEmpty);
    command
        .add_option("--scenario", scenario_file,
                    "fault scenario (YAML): disturbances, drifts, sensor and bus faults, acceptance criteria")
        ->check(cli::kNonEmpty);
    command
        .add_option("--junit", junit_path,
                    "also write the verdict as JUnit XML to this file (pass/fail by the scenario's acceptance "
                    "criteria), for CI systems")
        ->check(cli::kNonEmpty);
    command
        .add_option("--io-us", io_us,
                    "I/O cycle [us]: sensors sampled, commands applied (and on a bus frames exchanged) every N us, "
                    "a whole multiple of --step-us (default: the step)")
        ->transform(cli::WholeIn(1, 1000000));
    command
        .add_option("--valve-electronics", valve_electronics,
                    "on: the valves close their own spool position loops at the plant's step (the reference "
                    "controller's spool FTSMC, as on-board electronics would) and the controller gives spool "
                    "setpoints chi_SVT, chi_PCT (on a bus: ValveSetpoint) instead of voltages")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--trace", trace, "full: write trace.csv; off: summary only (long real-time runs)")
        ->check(CLI::IsMember({"full", "off"}));
    command
        .add_option("--trace-format", trace_format,
                    "csv: trace.csv; hdf5: trace.h5 (one compressed dataset per column with its unit, flushed at "
                    "least once a second; long runs); mat: trace.mat (MATLAB, version 5: a variable per column)")
        ->check(CLI::IsMember({"csv", "hdf5", "mat"}));
    command
        .add_option("--trace-every", trace_every,
                    "keep every N-th I/O step in the trace, and every step where a fault starts or ends")
        ->transform(cli::WholeIn(1, 1000000000));
    command.add_option("--on-overrun", on_overrun, "real time: halt at the first missed deadline, or warn")
        ->check(CLI::IsMember({"halt", "warn"}));
    command.add_option("--spin-us", spin_us, "real time: sleep until this long before each deadline, then spin")
        ->transform(cli::WholeIn(0, 1000000));
    command
        .add_option("--cpu", cpu,
                    "real time: pin the plant's thread to this CPU (sched_setaffinity), e.g. one isolated with "
                    "isolcpus; default: not pinned")
        ->transform(cli::WholeIn(0, 1023));
    command
        .add_option("--live", live_port,
                    "serve the run live on this TCP port (0: any free one): the Foxglove WebSocket protocol "
                    "(foxglove.websocket.v1) and a web panel at http://127.0.0.1:PORT/; the start line on stderr "
                    "gives the address and the token the panel's fault buttons need")
        ->transform(cli::WholeIn(0, 65535));
    command
        .add_option("--live-bind", live_bind,
                    "the address --live listens on (default 127.0.0.1, this machine only; 0.0.0.0 opens it to "
                    "every network the machine is on: anyone there can watch, fault commands still need the token)")
        ->check(cli::kNonEmpty);
    command.add_option("--live-hz", live_hz, "--live: samples per second of run time (default 50)")
        ->check(cli::PositiveUpTo(1000));
  }

  /// The trace's file name in the run's folder.
  std::string TraceFileName() const { return hil::TraceFileName(trace_format); }

  /// The scenario of --scenario (validated up front), if any. Throws ConfigError if its criteria
  /// start judging at or after the run's end (`duration_s`): every run would pass unjudged.
  std::optional<fault_injection::FaultScenario> LoadFaultScenario(double duration_s, bool controller_on_bus) const {
    if (scenario_file.empty()) return std::nullopt;
    fault_injection::FaultScenario scenario = fault_injection::LoadFaultScenario(scenario_file);
    fault_injection::CheckScenarioFitsRun(scenario, duration_s, controller_on_bus);
    return scenario;
  }

  /// Throws ConfigError when --io-us is not a whole multiple of --step-us.
  hil::SessionConfig Session(const hil::ParameterSet& set, bool realtime) const {
    hil::SessionConfig config;
    config.step_ns = parameters.step_ns();
    if (io_us > 0) {
      const std::int64_t io_ns = static_cast<std::int64_t>(io_us) * 1000;
      if (io_ns % config.step_ns != 0) {
        throw emulator::ConfigError("--io-us " + std::to_string(io_us) + " is not a whole multiple of --step-us " +
                                    std::to_string(parameters.step_us));
      }
      config.io_steps = io_ns / config.step_ns;
      if (emulator::StepCount(set.scenario.t_end, config.step_ns) % config.io_steps != 0) {
        throw emulator::ConfigError("--io-us " + std::to_string(io_us) + ": the duration " +
                                    emulator::FormatNumber(set.scenario.t_end) +
                                    " s is not a whole number of I/O cycles");
      }
    }
    config.duration_s = set.scenario.t_end;
    config.disturbance = disturbance == "on";
    config.realtime = realtime;
    // Ctrl-C or SIGTERM ends the run at the next I/O instant with its outputs; a second one at once.
    config.interrupt = hil::InstallInterruptHandlers();
    config.on_overrun = on_overrun == "halt" ? hil::OverrunPolicy::kHalt : hil::OverrunPolicy::kWarn;
    config.spin_ns = static_cast<std::int64_t>(spin_us) * 1000;
    config.valve_electronics = valve_electronics == "on";
    if (cpu >= 0) {
      if (!realtime) throw emulator::ConfigError("--cpu " + std::to_string(cpu) + " is for real-time runs only");
      emulator::CheckCpuAvailable(cpu, "--cpu");
      config.cpu = cpu;
    }
    return config;
  }
};

/// Runs one session into `dir`: trace.csv (unless --trace off), summary.json's content, and the
/// messages a user needs on failure. `controller` names the run in the summary.
RunOutputs RunInto(const RunOptions& options, const hil::ParameterSet& set, const hil::SessionConfig& config,
                   const std::string& controller, const profiles::AccelerationProfile& profile,
                   hil::ValveSource& source, bool controller_internal_columns, const fs::path& dir);

/// Closes the run's trace file (its format may keep the summary: pass the whole one) and renames it
/// into place. Before summary.json is written. Throws SetupError.
void CloseTrace(RunOutputs& outputs);

/// --junit: one testcase per run (label, outputs), failed by its failed criteria.
void WriteRunJUnit(const RunOptions& options, const std::string& command,
                   const std::vector<std::pair<std::string, const RunOutputs*>>& runs);
/// --junit for a run the controller under test never started: one testcase failed with `type` and
/// `message`, lasting `time_s`.
void WriteRunJUnitError(const RunOptions& options, const std::string& command, const std::string& type,
                        const std::string& message, double time_s);

/// The readable summary on the terminal, one column per run (label, outputs).
void PrintSummary(std::ostream& out, const std::vector<std::pair<std::string, const RunOutputs*>>& runs);

}  // namespace hehpa::apps
