// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/session.h"

#include <chrono>
#include <memory>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/sensors.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/interrupt.h"
#include "hehpa/hil/live.h"

namespace hehpa::hil {

ControllerTargets NoTargets() {
  ControllerTargets t;
  t.p_BT = t.dp_BT = t.chi_SVT = t.chi_SVT_cmd = t.chi_PCT = t.chi_PCT_cmd = kNoValue;
  return t;
}

void RunContext::Stop(std::int64_t k, double t, const std::string& reason) {
  if (!stop_reason_.empty()) return;
  stop_reason_ = reason;
  Log(k, t, reason);
}

ControllerSource::ControllerSource(controller_ref::ControllerKind kind, const ParameterSet& parameters,
                                   std::int64_t io_ns, bool outer_loops_only)
    : controller_(kind, parameters.controller, parameters.plant),
      steps_per_sample_(emulator::StepsPerPeriod(parameters.controller.T_s, io_ns, "controller.T_s")),
      outer_loops_only_(outer_loops_only) {}

StepOutput ControllerSource::Step(const StepInput& step, RunContext& /*context*/) {
  if (step.k % steps_per_sample_ == 0) {
    held_ = outer_loops_only_ ? controller_.StepOuter(*step.measurement, *step.reference)
                              : controller_.Step(*step.measurement, *step.reference);
  }
  StepOutput out;
  out.valves = held_.command;
  out.setpoints = held_.setpoints;
  out.targets = held_.targets;
  return out;
}

StepOutput ScheduleSource::Step(const StepInput& step, RunContext& /*context*/) {
  return {schedule_ != nullptr && schedule_->size() > 0 ? schedule_->At(step.t) : emulator::ValveInputs{}, NoTargets()};
}

StepOutput QuantizingSource::Step(const StepInput& step, RunContext& context) {
  const emulator::PlantMeasurement quantized = quantizer_.Measurement(*step.measurement);
  StepInput seen = step;
  seen.measurement = &quantized;
  emulator::ReferenceSample reference;
  if (step.reference != nullptr) {
    reference = quantizer_.Reference(*step.reference);
    seen.reference = &reference;
  }
  StepOutput out = inner_.Step(seen, context);
  out.valves = quantizer_.Command(out.valves);
  out.setpoints = quantizer_.Setpoints(out.setpoints);
  return out;
}

// The loop of one run; a class so that RunContext can hand its buffers over in one place.
class SessionLoop {
 public:
  static SessionResult Run(const ParameterSet& parameters, const SessionConfig& config,
                           const profiles::AccelerationProfile& profile, ValveSource& source,
                           const std::vector<TraceSink*>& sinks);
};

SessionResult SessionLoop::Run(const ParameterSet& parameters, const SessionConfig& config,
                               const profiles::AccelerationProfile& profile, ValveSource& source,
                               const std::vector<TraceSink*>& sinks) {
  const std::int64_t steps = emulator::StepCount(config.duration_s, config.step_ns);
  const std::int64_t io_steps = config.io_steps;
  if (io_steps < 1 || steps % io_steps != 0) {
    throw emulator::ConfigError("the duration " + emulator::FormatNumber(config.duration_s) +
                                " s is not a whole number of I/O cycles of " +
                                emulator::FormatNumber(static_cast<double>(config.io_ns()) / 1e3) + " us (--io-us)");
  }
  emulator::PlantRuntime runtime(
      parameters.plant, parameters.solver, config.step_ns,
      emulator::InitialState(parameters.plant, profiles::InitialConditionsOf(parameters.scenario)));
  if (config.disturbance) runtime.AddForce(std::make_shared<profiles::TrapezoidDisturbance>(parameters.scenario));
  emulator::SensorBank sensors(parameters.sensors);
  std::optional<controller_ref::ValveElectronics> electronics;
  if (config.valve_electronics) electronics.emplace(parameters.controller, parameters.plant, config.step_s());
  ScenarioBinding* faults = config.faults;
  if (faults != nullptr) faults->Attach(runtime);
  SessionResult result;
  std::optional<emulator::RealtimePacer> pacer;
  if (config.realtime) {
    result.realtime_environment = emulator::PrepareRealtimeProcess(/*priority=*/80, config.cpu);
    pacer.emplace(config.io_ns(), config.spin_ns);
  }

  RunContext context;
  context.io_steps_ = io_steps;
  context.interrupt_ = config.interrupt;
  // The fault binding's events first, then the source's: the order summary.json lists them in.
  const auto take_fault_events = [&] {
    for (SessionEvent& e : faults->TakeEvents()) result.events.push_back(std::move(e));
  };
  const auto take_source_events = [&] {
    for (SessionEvent& e : context.events_) result.events.push_back(std::move(e));
    context.events_.clear();
  };
  source.BeforeRun(context);
  const auto started = std::chrono::steady_clock::now();
  if (pacer) pacer->Start();
  TraceRow row;
  StepOutput decided;                    // held over the I/O cycle
  constexpr int kMaxOverrunEvents = 20;  // the count is in the statistics; the log keeps the first ones
  int overrun_events = 0;
  std::uint64_t overruns = 0;
  bool accuracy_warning = false, corner_crossed = false;  // over the plant steps since the last I/O instant
  LiveSample live_sample;
  emulator::ChannelMask last_dropped = 0;
  for (std::int64_t k = 0;; ++k) {
    const bool io_instant = k % io_steps == 0;
    const std::int64_t cycle = k / io_steps;
    if (pacer && io_instant) pacer->WaitForStep(cycle);
    if (faults != nullptr) faults->BeginStep(k, runtime);
    row.k = k;
    row.t = runtime.time();
    row.x = runtime.state();
    row.outputs = runtime.Outputs();  // a_P, flows: none of them depends on the valve voltages
    row.Phi_D = runtime.DisturbanceForceAt(row.t);
    row.reference = profile.At(row.t);
    if (faults != nullptr && !io_instant) {
      row.faults = faults->active_mask();
      take_fault_events();
    }
    if (io_instant) {
      row.measurement = sensors.Read(cycle, emulator::IdealMeasurement(row.x, row.outputs));
      StepInput input;
      input.k = cycle;
      input.t = row.t;
      input.measurement = &row.measurement;
      input.reference = &row.reference;
      input.overruns = overruns;
      input.accuracy_warning = accuracy_warning;
      input.corner_crossed = corner_crossed;
      accuracy_warning = corner_crossed = false;
      if (faults != nullptr) {
        input.dropped = faults->ApplySensorFaults(k, row.measurement);
        last_dropped = input.dropped;
        row.faults = input.active_faults = faults->active_mask();
        input.bus_faults_active = faults->bus_faults_active();
        take_fault_events();
      }
      decided = source.Step(input, context);
      row.valves = decided.valves;
      row.targets = decided.targets;
      if (!electronics) runtime.SetValveInputs(row.valves);
    }
    if (electronics) {
      if (decided.de_energised) {
        electronics->Reset();
        row.valves = {};
      } else {
        row.valves = electronics->Step(emulator::IdealMeasurement(row.x, row.outputs), decided.setpoints, row.targets);
      }
      runtime.SetValveInputs(row.valves);
    }
    for (TraceSink* sink : sinks) sink->Append(row);
    ++result.rows;
    if (config.live != nullptr && io_instant) {
      if (config.live->Due(cycle)) {
        live_sample.row = row;
        live_sample.cycle = cycle;
        live_sample.safe_state = decided.de_energised;
        live_sample.dropped = last_dropped;
        live_sample.overruns = overruns;
        live_sample.wake_latency_ns = pacer ? pacer->last_wake_latency_ns() : -1;
        live_sample.execution_ns = pacer && cycle > 0 ? pacer->last_execution_ns() : -1;
        live_sample.counters = source.Counters();
        config.live->Publish(live_sample);
      }
      io_bridge::FaultCommand command;
      while (config.live->TakeFaultCommand(command)) context.ReceivedFaultCommand(command);
    }
    for (const io_bridge::FaultCommand& command : context.fault_commands_) {
      if (faults != nullptr) {
        faults->Trigger(command.fault, command.start, k + 1);
        take_fault_events();
      } else {
        result.events.push_back(
            {row.t, k,
             "fault command for fault " + std::to_string(command.fault) + " ignored: the run has no --scenario"});
      }
    }
    context.fault_commands_.clear();
    if (io_instant && context.interrupted() && result.interrupted_by == 0) {
      result.interrupted_by = *config.interrupt;
      context.Stop(cycle, row.t, "interrupted by " + SignalName(result.interrupted_by));
    }
    take_source_events();
    result.stop_reason = context.stop_reason();
    if (k == steps || (io_instant && !result.stop_reason.empty())) break;
    const emulator::AdvanceStatus status = runtime.Step();
    if (!status.ok()) {
      result.solver_failed = true;
      result.failure = status;
      break;
    }
    accuracy_warning = accuracy_warning || status.accuracy_warning;
    corner_crossed = corner_crossed || status.corners != 0;
    if (pacer && (k + 1) % io_steps == 0 && pacer->EndStep(cycle)) {
      ++overruns;
      if (++overrun_events <= kMaxOverrunEvents) {
        result.events.push_back(
            {row.t, k,
             io_steps == 1 ? "real-time overrun: step " + std::to_string(k) + " finished after its deadline"
                           : "real-time overrun: I/O cycle " + std::to_string(cycle) + " finished after its deadline"});
      }
      if (config.on_overrun == OverrunPolicy::kHalt) {
        result.overrun_halted = true;
        break;
      }
    }
  }
  source.AfterRun((result.rows - 1) / io_steps, overruns, context);
  take_source_events();
  result.solver = runtime.solver_statistics();
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (pacer) result.realtime = pacer->ComputeStatistics();
  return result;
}

SessionResult RunSession(const ParameterSet& parameters, const SessionConfig& config,
                         const profiles::AccelerationProfile& profile, ValveSource& source,
                         const std::vector<TraceSink*>& sinks) {
  return SessionLoop::Run(parameters, config, profile, source, sinks);
}

}  // namespace hehpa::hil
