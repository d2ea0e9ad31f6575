// SPDX-License-Identifier: Apache-2.0
#include "run_outputs.h"

#include <cstdio>
#include <iostream>
#include <memory>

#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/hil/async_sink.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/metrics.h"
#include "hehpa/hil/run_summary.h"
#include "hehpa/hil/trace_csv.h"

namespace hehpa::apps {

using emulator::FormatNumber;

RunOutputs RunInto(const RunOptions& options, const hil::ParameterSet& set, const hil::SessionConfig& config,
                   const std::string& controller, const profiles::AccelerationProfile& profile, hil::ValveSource& source,
                   bool controller_internal_columns, const fs::path& dir) {
  fs::create_directories(dir);
  std::unique_ptr<hil::CsvTraceWriter> writer;
  if (options.trace == "full") writer = std::make_unique<hil::CsvTraceWriter>((dir / "trace.csv").string(), controller_internal_columns);
  hil::MetricsRecorder metrics;
  metrics.Reserve(static_cast<std::size_t>(emulator::StepCount(config.duration_s, config.step_ns)) + 1);
  std::vector<hil::TraceSink*> sinks = {&metrics};
  // In real time the trace is formatted and written on a thread of its own, off the step loop.
  std::unique_ptr<hil::AsyncTraceSink> async_writer;
  if (writer && config.realtime) async_writer = std::make_unique<hil::AsyncTraceSink>(*writer);
  if (writer) sinks.push_back(async_writer ? static_cast<hil::TraceSink*>(async_writer.get()) : writer.get());
  const hil::SessionResult result = hil::RunSession(set, config, profile, source, sinks);
  if (async_writer) async_writer->Drain();
  if (writer) writer->Close();
  hil::RunDescription description{options.profile, controller, config.disturbance, config.duration_s, config.step_ns,
                             options.parameters.params_file, options.parameters.overrides};
  RunOutputs outputs{hil::SummarizeRun(description, set, metrics, result)};
  if (config.faults != nullptr) {
    outputs.summary["run"]["scenario"] = {{"file", options.scenario_file},
                                          {"seed", config.faults->scenario().seed},
                                          {"faults", config.faults->scenario().faults.size()}};
  }
  const std::string trace_note = writer ? "the trace up to there is in " + (dir / "trace.csv").string() : "";
  if (result.realtime_environment && !result.realtime_environment->notice.empty()) {
    std::cerr << "hehpa-emu: real time: " << result.realtime_environment->notice << "\n";
  }
  if (result.solver_failed) {
    std::cerr << "hehpa-emu: solver failure (" << controller << "): CVODE returned " << result.failure.FlagName()
              << " at t = " << emulator::FormatNumber(result.failure.t) << " s, last step size "
              << emulator::FormatNumber(result.failure.last_step_size) << " s"
              << (result.failure.message.empty() ? "" : ": " + result.failure.message) << "\n";
    if (!trace_note.empty()) std::cerr << "hehpa-emu: " << trace_note << "\n";
    outputs.exit_code = kExitSolverFailure;
  } else if (result.overrun_halted) {
    std::cerr << "hehpa-emu: real-time deadline missed at t = " << emulator::FormatNumber(result.events.back().t)
              << " s; halted (--on-overrun halt)" << (trace_note.empty() ? "" : "; " + trace_note) << "\n";
    outputs.exit_code = kExitRealtimeOverrun;
  }
  outputs.summary["out_dir"] = dir.string();
  return outputs;
}


namespace {

std::string Milliseconds(const json& seconds) {
  if (!seconds.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", seconds.get<double>() * 1e3);
  return text;
}

std::string Scaled(const json& value, double factor) {
  if (!value.is_number()) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", value.get<double>() * factor);
  return text;
}

const json& Field(const json& j, std::initializer_list<const char*> path) {
  static const json missing;
  const json* at = &j;
  for (const char* key : path) {
    if (!at->is_object() || !at->contains(key)) return missing;
    at = &(*at)[key];
  }
  return *at;
}

}  // namespace

void PrintSummary(std::ostream& out, const std::vector<std::pair<std::string, json>>& runs) {
  const json& run = runs.front().second["run"];
  out << "HEHPA run: profile " << run["profile"].get<std::string>() << ", "
      << emulator::FormatNumber(run["duration_s"].get<double>()) << " s at " << emulator::FormatNumber(run["step_us"].get<double>())
      << " us steps, disturbance " << (run["disturbance"].get<bool>() ? "on" : "off") << "\n";
  struct Line {
    const char* label;
    std::string (*cell)(const json&);
  };
  const Line lines[] = {
      {"status", [](const json& s) { return s["status"].get<std::string>(); }},
      {"acceleration error RMS [m/s^2]", [](const json& s) { return Scaled(Field(s, {"tracking", "acceleration", "rms"}), 1); }},
      {"acceleration error max [m/s^2]", [](const json& s) { return Scaled(Field(s, {"tracking", "acceleration", "max_abs"}), 1); }},
      {"acceleration 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "acceleration", "settling_time_s"})); }},
      {"velocity error RMS [mm/s]", [](const json& s) { return Scaled(Field(s, {"tracking", "velocity", "rms"}), 1e3); }},
      {"position error RMS [um]", [](const json& s) { return Scaled(Field(s, {"tracking", "position", "rms"}), 1e6); }},
      {"brake pressure error RMS [bar]",
       [](const json& s) { return Scaled(Field(s, {"tracking", "brake_pressure", "rms"}), 1e-5); }},
      {"brake pressure 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "brake_pressure", "settling_time_s"})); }},
      {"servo spool 5% settling [ms]",
       [](const json& s) { return Milliseconds(Field(s, {"tracking", "servo_spool", "settling_time_s"})); }},
      {"supply pressure error RMS [bar]",
       [](const json& s) { return Scaled(Field(s, {"tracking", "supply_pressure", "rms"}), 1e-5); }},
      {"disturbance recovery [ms]", [](const json& s) { return Milliseconds(Field(s, {"disturbance", "recovery_s"})); }},
      {"release recovery [ms]", [](const json& s) { return Milliseconds(Field(s, {"disturbance", "release_recovery_s"})); }},
      {"solver steps / rhs / jac",
       [](const json& s) {
         const json& v = s["solver"];
         return std::to_string(v["steps"].get<long>()) + "/" + std::to_string(v["rhs_evaluations"].get<long>()) +
                "/" + std::to_string(v["jacobian_evaluations"].get<long>());
       }},
      {"error-test / convergence fails",
       [](const json& s) {
         const json& v = s["solver"];
         return std::to_string(v["error_test_failures"].get<long>()) + "/" +
                std::to_string(v["nonlinear_convergence_failures"].get<long>());
       }},
      {"wall time [ms]", [](const json& s) { return Milliseconds(s["wall_time_s"]); }},
      {"rt wake-up p50/p99.9/max [us]",
       [](const json& s) {
         const json& w = Field(s, {"realtime", "wake_latency_us"});
         return w.is_object() ? Scaled(w["p50"], 1) + "/" + Scaled(w["p999"], 1) + "/" + Scaled(w["max"], 1) : "-";
       }},
      {"rt execution p50/p99.9/max [us]",
       [](const json& s) {
         const json& w = Field(s, {"realtime", "execution_us"});
         return w.is_object() ? Scaled(w["p50"], 1) + "/" + Scaled(w["p999"], 1) + "/" + Scaled(w["max"], 1) : "-";
       }},
      {"rt overruns", [](const json& s) {
         const json& o = Field(s, {"realtime", "overruns"});
         return o.is_number() ? std::to_string(o.get<long>()) : "-";
       }},
      {"bus rejected frames", [](const json& s) {
         const json& r = Field(s, {"bus", "rejected_total"});
         return r.is_number() ? std::to_string(r.get<long>()) : "-";
       }},
  };
  char text[160];
  std::snprintf(text, sizeof text, "  %-34s", "");
  out << text;
  for (const auto& [label, summary] : runs) {
    std::snprintf(text, sizeof text, "%18s", label.c_str());
    out << text;
  }
  out << "\n";
  for (const Line& line : lines) {
    bool any = false;
    for (const auto& [label, summary] : runs) any |= line.cell(summary) != "-";
    if (!any) continue;  // a run kind without this figure (no realtime, no bus)
    std::snprintf(text, sizeof text, "  %-34s", line.label);
    out << text;
    for (const auto& [label, summary] : runs) {
      std::snprintf(text, sizeof text, "%18s", line.cell(summary).c_str());
      out << text;
    }
    out << "\n";
  }
  for (const auto& [label, summary] : runs) {
    for (const auto& e : summary["events"]) {
      out << "  event " << label << " t = " << emulator::FormatNumber(e["t_s"].get<double>()) << " s: "
          << e["what"].get<std::string>() << "\n";
    }
  }
}


}  // namespace hehpa::apps
