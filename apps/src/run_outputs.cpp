// SPDX-License-Identifier: Apache-2.0
#include "run_outputs.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/async_sink.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/hil/parameter_set.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/junit.h"
#include "hehpa/hil/live.h"
#include "hehpa/hil/metrics.h"
#include "hehpa/hil/run_summary.h"
#include "hehpa/hil/trace_csv.h"

namespace hehpa::apps {

using emulator::FormatNumber;

namespace {

// --live: the server, started before the run (so a client can connect while a bus controller is
// awaited), and its start line on stderr: the address and the token, whatever -q says.
std::unique_ptr<hil::LiveView> OpenLive(const RunOptions& options, const hil::SessionConfig& config,
                                        const std::string& controller) {
  if (options.live_port < 0) return nullptr;
  hil::LiveOptions live;
  live.port = options.live_port;
  live.bind = options.live_bind;
  live.rate_hz = options.live_hz;
  live.step_ns = config.step_ns;
  live.io_ns = config.io_ns();
  live.token = hil::NewLiveToken();
  live.name = "hehpa-emu " + std::string(controller == "bus" ? "run" : "sim") + " (" + controller + ")";
  if (config.faults != nullptr) {
    const fault_injection::FaultScenario& scenario = config.faults->scenario();
    for (std::size_t i = 0; i < scenario.faults.size(); ++i) {
      live.faults.push_back(
          {static_cast<int>(i), scenario.faults[i].name, scenario.faults[i].Kind(), scenario.faults[i].bus_trigger});
    }
  }
  std::unique_ptr<hil::LiveView> view = hil::OpenLiveView(live);
  const bool loopback = live.bind.rfind("127.", 0) == 0 || live.bind == "::1";
  const std::string host = live.bind == "0.0.0.0" || live.bind == "::" ? "HOST" : live.bind;
  const std::string address = host + ":" + std::to_string(view->port());
  std::cerr << "live view: http://" << address << "/?token=" << live.token << " (Foxglove: ws://" << address
            << "; the token lets a client start and stop faults, without it a client only watches)" << std::endl;
  if (!loopback) {
    hil::LogWarning("--live-bind " + live.bind + ": the live view is open to the network on port " +
                    std::to_string(view->port()) + ", not only to this machine");
  }
  return view;
}

}  // namespace

RunOutputs RunInto(const RunOptions& options, const hil::ParameterSet& set, const hil::SessionConfig& config,
                   const std::string& controller, const profiles::AccelerationProfile& profile,
                   hil::ValveSource& source, bool controller_internal_columns, const fs::path& dir) {
  std::unique_ptr<hil::LiveView> live = OpenLive(options, config, controller);  // a port in use: nothing written
  fs::create_directories(dir);
  std::unique_ptr<hil::TraceFile> writer;
  if (options.trace == "full") {
    hil::TraceFileSetup setup;
    setup.columns = hil::TraceColumnsFor(controller_internal_columns);
    setup.metadata_json = json{{"tool", hil::ToolJson()},
                               {"parameters", hil::ParameterSetToJson(set)},
                               {"run",
                                {{"profile", options.profile},
                                 {"controller", controller},
                                 {"scenario", options.scenario_file},
                                 {"trace_every", options.trace_every}}}}
                              .dump();
    writer = hil::OpenTraceFile(options.trace_format, dir.string(), setup);
  }
  // The verdict, by the campaign's evaluator: the scenario's criteria, or the default ones.
  const std::optional<fault_injection::AcceptanceCriteria>& scenario_criteria =
      config.faults != nullptr ? config.faults->scenario().acceptance : std::nullopt;
  const fault_injection::AcceptanceCriteria criteria =
      scenario_criteria.value_or(fault_injection::AcceptanceCriteria{});
  hil::MetricsRecorder metrics(hil::PlanMetrics(set, config.step_ns, config.disturbance, criteria.settle_after_s));
  std::vector<hil::TraceSink*> sinks = {&metrics};
  // In real time the trace is formatted and written on a thread of its own, off the step loop.
  std::unique_ptr<hil::AsyncTraceSink> async_writer;
  if (writer && config.realtime) async_writer = std::make_unique<hil::AsyncTraceSink>(*writer);
  hil::TraceSink* trace_sink = async_writer ? static_cast<hil::TraceSink*>(async_writer.get()) : writer.get();
  // Decimated before the hand-off: the dropped rows cost the real-time thread nothing further.
  std::optional<hil::DecimatingTraceSink> decimated;
  if (writer && options.trace_every > 1) {
    trace_sink = &decimated.emplace(*trace_sink,
                                    static_cast<std::int64_t>(options.trace_every) * (config.io_ns() / config.step_ns));
  }
  if (writer) sinks.push_back(trace_sink);
  hil::SessionConfig live_config = config;
  live_config.live = live.get();
  const hil::SessionResult result = hil::RunSession(set, live_config, profile, source, sinks);
  if (async_writer) async_writer->Drain();
  if (live) {
    live->Finish(result.solver_failed    ? "solver_failure"
                 : result.interrupted_by ? "interrupted"
                 : result.overrun_halted ? "overrun"
                                         : "stopped");
  }
  hil::RunDescription description{options.profile,
                                  controller,
                                  config.disturbance,
                                  config.duration_s,
                                  config.step_ns,
                                  config.io_ns(),
                                  options.parameters.params_file,
                                  options.parameters.overrides,
                                  config.valve_electronics};
  RunOutputs outputs;
  outputs.description = description;
  outputs.figures = hil::ComputeRunFigures(metrics);
  outputs.summary = hil::SummarizeRun(description, outputs.figures, result);
  outputs.result = result;
  if (live) outputs.summary["live"] = live->Statistics();
  if (config.faults != nullptr) {
    outputs.summary["run"]["scenario"] = {{"file", options.scenario_file},
                                          {"seed", config.faults->scenario().seed},
                                          {"faults", config.faults->scenario().faults.size()}};
  }
  const hil::AcceptanceFigures acceptance = hil::ComputeAcceptanceFigures(metrics, result);
  outputs.failed = hil::FailedCriteria(criteria, acceptance, result);
  outputs.judged = scenario_criteria.has_value();
  if (outputs.judged) {
    outputs.summary["acceptance"] = {{"verdict", outputs.failed.empty() ? "pass" : "fail"},
                                     {"failed", outputs.failed},
                                     {"figures", hil::AcceptanceFiguresToJson(acceptance)}};
  }
  const std::string trace_note =
      writer ? "the trace up to there is in " + (dir / options.TraceFileName()).string() : "";
  if (result.realtime_environment && !result.realtime_environment->notice.empty()) {
    hil::LogWarning("real time: " + result.realtime_environment->notice);
  }
  if (result.solver_failed) {
    hil::LogError("solver failure (" + controller + "): the integrator returned " + result.failure.FlagName() +
                  " at t = " + emulator::FormatNumber(result.failure.t) + " s, last step size " +
                  emulator::FormatNumber(result.failure.last_step_size) + " s" +
                  (result.failure.message.empty() ? "" : ": " + result.failure.message));
    if (!trace_note.empty()) hil::LogError(trace_note);
    outputs.exit_code = kExitSolverFailure;
  } else if (result.interrupted_by != 0) {
    hil::LogError(result.stop_reason +
                  " at t = " + emulator::FormatNumber(result.events.empty() ? 0.0 : result.events.back().t) +
                  " s: the run ended there, its outputs are written up to it" +
                  (trace_note.empty() ? "" : " (" + trace_note + ")"));
    outputs.exit_code = hil::InterruptedExitCode(result.interrupted_by);
  } else if (result.overrun_halted) {
    hil::LogError("real-time deadline missed at t = " + emulator::FormatNumber(result.events.back().t) +
                  " s; halted (--on-overrun halt)" + (trace_note.empty() ? "" : "; " + trace_note));
    outputs.exit_code = kExitRealtimeOverrun;
  }
  if (outputs.exit_code == kExitSuccess && outputs.judged && !outputs.failed.empty()) {
    std::string failed;
    for (const std::string& f : outputs.failed) failed += " " + f + ";";
    hil::LogError("the scenario's acceptance criteria failed:" + failed);
    outputs.exit_code = kExitCampaignFailures;
  }
  outputs.summary["out_dir"] = dir.string();
  outputs.trace = std::move(writer);
  return outputs;
}

namespace {

std::string JUnitCaseName(const RunOptions& options, const std::string& label) {
  return label + ": profile=" + options.profile + ", disturbance=" + options.disturbance +
         (options.scenario_file.empty() ? "" : ", scenario=" + options.scenario_file);
}

}  // namespace

void WriteRunJUnit(const RunOptions& options, const std::string& command,
                   const std::vector<std::pair<std::string, const RunOutputs*>>& runs) {
  if (options.junit_path.empty()) return;
  std::vector<hil::JUnitCase> cases;
  for (const auto& [label, outputs] : runs) {
    hil::JUnitCase c;
    c.name = JUnitCaseName(options, label);
    c.time_s = outputs->result.wall_time_s;
    if (!outputs->failed.empty()) {
      c.outcome = hil::JUnitCase::Outcome::kFailure;
      c.type = "fail";
      c.message = hil::FailureMessage("fail", outputs->failed);
      c.details = c.message + "\noutputs: " + outputs->summary.value("out_dir", std::string());
    }
    cases.push_back(std::move(c));
  }
  hil::WriteJUnitFile(options.junit_path, "hehpa-emu " + command, cases);
}

void WriteRunJUnitError(const RunOptions& options, const std::string& command, const std::string& type,
                        const std::string& message, double time_s) {
  if (options.junit_path.empty()) return;
  hil::JUnitCase c;
  c.name = JUnitCaseName(options, command);
  c.time_s = time_s;
  c.outcome = hil::JUnitCase::Outcome::kFailure;  // the controller under test did not run it
  c.type = type;
  c.message = type + ": " + message;
  hil::WriteJUnitFile(options.junit_path, "hehpa-emu " + command, {c});
}

namespace {

std::string Milliseconds(const std::optional<double>& seconds) {
  if (!seconds) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", *seconds * 1e3);
  return text;
}

std::string Scaled(const std::optional<double>& value, double factor) {
  if (!value) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", *value * factor);
  return text;
}

std::optional<double> Rms(const RunOutputs& o, const char* loop) {
  const hil::LoopFigures* l = o.figures.Loop(loop);
  return l && l->error ? std::optional<double>(l->error->rms) : std::nullopt;
}
std::optional<double> MaxAbs(const RunOutputs& o, const char* loop) {
  const hil::LoopFigures* l = o.figures.Loop(loop);
  return l && l->error ? std::optional<double>(l->error->max_abs) : std::nullopt;
}
std::optional<double> Settling(const RunOutputs& o, const char* loop) {
  const hil::LoopFigures* l = o.figures.Loop(loop);
  return l ? l->settling_time_s : std::nullopt;
}
std::string Percentiles(const RunOutputs& o, emulator::Percentiles emulator::RealtimePacer::Statistics::*field) {
  if (!o.result.realtime) return "-";
  const emulator::Percentiles& p = (*o.result.realtime).*field;
  return Scaled(p.p50, 1) + "/" + Scaled(p.p999, 1) + "/" + Scaled(p.max, 1);
}

}  // namespace

void PrintSummary(std::ostream& out, const std::vector<std::pair<std::string, const RunOutputs*>>& runs) {
  const hil::RunDescription& run = runs.front().second->description;
  out << "HEHPA run: profile " << run.profile << ", " << FormatNumber(run.duration_s) << " s at "
      << FormatNumber(static_cast<double>(run.step_ns) / 1e3) << " us steps, disturbance "
      << (run.disturbance ? "on" : "off") << "\n";
  struct Line {
    const char* label;
    std::string (*cell)(const RunOutputs&);
  };
  using O = const RunOutputs&;
  const Line lines[] = {
      {"status", [](O o) { return hil::RunStatus(o.result); }},
      {"acceleration error RMS [m/s^2]", [](O o) { return Scaled(Rms(o, "acceleration"), 1); }},
      {"acceleration error max [m/s^2]", [](O o) { return Scaled(MaxAbs(o, "acceleration"), 1); }},
      {"acceleration 5% settling [ms]", [](O o) { return Milliseconds(Settling(o, "acceleration")); }},
      {"velocity error RMS [mm/s]", [](O o) { return Scaled(Rms(o, "velocity"), 1e3); }},
      {"position error RMS [um]", [](O o) { return Scaled(Rms(o, "position"), 1e6); }},
      {"brake pressure error RMS [bar]", [](O o) { return Scaled(Rms(o, "brake_pressure"), 1e-5); }},
      {"brake pressure 5% settling [ms]", [](O o) { return Milliseconds(Settling(o, "brake_pressure")); }},
      {"servo spool 5% settling [ms]", [](O o) { return Milliseconds(Settling(o, "servo_spool")); }},
      {"supply pressure error RMS [bar]", [](O o) { return Scaled(Rms(o, "supply_pressure"), 1e-5); }},
      {"disturbance recovery [ms]",
       [](O o) { return Milliseconds(o.figures.disturbance ? o.figures.disturbance->recovery_s : std::nullopt); }},
      {"release recovery [ms]",
       [](O o) {
         return Milliseconds(o.figures.disturbance ? o.figures.disturbance->release_recovery_s : std::nullopt);
       }},
      {"solver steps / rhs / jac",
       [](O o) {
         const emulator::SolverStatistics& v = o.result.solver;
         return std::to_string(v.steps) + "/" + std::to_string(v.rhs_evaluations) + "/" +
                std::to_string(v.jacobian_evaluations);
       }},
      {"accuracy warnings / worst estimate",
       [](O o) {
         const emulator::SolverStatistics& v = o.result.solver;
         if (v.method != emulator::IntegrationMethod::kRos34pw2) return std::string("- (cvode)");
         char text[64];
         std::snprintf(text, sizeof text, "%ld / %.2g", v.accuracy.warnings, v.accuracy.worst_estimate);
         return std::string(text);
       }},
      {"error-test / convergence fails",
       [](O o) {
         const emulator::SolverStatistics& v = o.result.solver;
         return std::to_string(v.error_test_failures) + "/" + std::to_string(v.nonlinear_convergence_failures);
       }},
      {"wall time [ms]", [](O o) { return Milliseconds(o.result.wall_time_s); }},
      {"rt wake-up p50/p99.9/max [us]",
       [](O o) { return Percentiles(o, &emulator::RealtimePacer::Statistics::wake_latency_us); }},
      {"rt execution p50/p99.9/max [us]",
       [](O o) { return Percentiles(o, &emulator::RealtimePacer::Statistics::execution_us); }},
      {"rt overruns",
       [](O o) { return o.result.realtime ? std::to_string(o.result.realtime->overruns) : std::string("-"); }},
      {"bus rejected frames", [](O o) { return o.bus_rejected ? std::to_string(*o.bus_rejected) : std::string("-"); }},
  };
  char text[160];
  std::snprintf(text, sizeof text, "  %-34s", "");
  out << text;
  for (const auto& [label, outputs] : runs) {
    std::snprintf(text, sizeof text, "%18s", label.c_str());
    out << text;
  }
  out << "\n";
  for (const Line& line : lines) {
    bool any = false;
    for (const auto& [label, outputs] : runs) any |= line.cell(*outputs) != "-";
    if (!any) continue;  // a run kind without this figure (no realtime, no bus)
    std::snprintf(text, sizeof text, "  %-34s", line.label);
    out << text;
    for (const auto& [label, outputs] : runs) {
      std::snprintf(text, sizeof text, "%18s", line.cell(*outputs).c_str());
      out << text;
    }
    out << "\n";
  }
  for (const auto& [label, outputs] : runs) {
    for (const hil::SessionEvent& e : outputs->result.events) {
      out << "  event " << label << " t = " << FormatNumber(e.t) << " s: " << e.what << "\n";
    }
  }
}

void CloseTrace(RunOutputs& outputs) {
  if (outputs.trace) outputs.trace->Close(outputs.summary.dump());
  outputs.trace.reset();
}

}  // namespace hehpa::apps
