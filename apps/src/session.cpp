#include "hehpa/apps/session.h"

#include <chrono>
#include <cmath>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/fault_injection/injector.h"

namespace hehpa {
namespace {

// n such that n * step == value to within rounding, or -1.
std::int64_t WholeMultiple(double value_s, std::int64_t step_ns) {
  const double ratio = value_s * 1e9 / static_cast<double>(step_ns);
  const double n = std::round(ratio);
  return std::abs(ratio - n) <= 1e-9 * std::max(1.0, n) ? static_cast<std::int64_t>(n) : -1;
}

}  // namespace

ControllerTargets NoTargets() {
  ControllerTargets t;
  t.p_BT = t.dp_BT = t.chi_SVT = t.chi_SVT_cmd = t.chi_PCT = t.chi_PCT_cmd = kNoValue;
  return t;
}

std::int64_t StepCount(double duration_s, std::int64_t step_ns) {
  const std::int64_t n = WholeMultiple(duration_s, step_ns);
  if (n < 1) {
    throw ConfigError("duration " + FormatNumber(duration_s) + " s (--duration, scenario.t_end) is not a whole number of " +
                      FormatNumber(static_cast<double>(step_ns) / 1e3) + " us I/O steps (--step-us)");
  }
  return n;
}

InProcessControllerDriver::InProcessControllerDriver(ControllerKind kind, const ParameterSet& parameters,
                                                     std::int64_t step_ns)
    : controller_(kind, parameters.controller, parameters.plant),
      steps_per_sample_(WholeMultiple(parameters.controller.T_s, step_ns)) {
  if (steps_per_sample_ < 1) {
    throw ConfigError("'controller.T_s' = " + FormatNumber(parameters.controller.T_s) +
                      " s is not a whole multiple of the I/O step " +
                      FormatNumber(static_cast<double>(step_ns) / 1e3) + " us");
  }
}

ValveInputs InProcessControllerDriver::Drive(std::int64_t k, double /*t*/, const PlantMeasurement& measurement,
                                             const ReferenceSample& reference, ControllerTargets& targets) {
  if (k % steps_per_sample_ == 0) held_ = controller_.Step(measurement, reference);
  targets = held_.targets;
  return held_.command;
}

ValveInputs ScheduleDriver::Drive(std::int64_t /*k*/, double t, const PlantMeasurement& /*measurement*/,
                                  const ReferenceSample& /*reference*/, ControllerTargets& targets) {
  targets = NoTargets();
  return schedule_ && schedule_->size() > 0 ? schedule_->At(t) : ValveInputs{};
}

SessionResult RunSession(const ParameterSet& parameters, const SessionConfig& config,
                         const AccelerationProfile& profile, ValveDriver& driver,
                         const std::vector<TraceSink*>& sinks) {
  const std::int64_t steps = StepCount(config.duration_s, config.step_ns);
  PlantRuntime runtime(parameters.plant, parameters.solver, config.step_ns,
                       InitialState(parameters.plant, parameters.scenario));
  if (config.disturbance) runtime.AddForce(std::make_shared<TrapezoidDisturbance>(parameters.scenario));
  SensorBank sensors(parameters.sensors);
  std::unique_ptr<faults::FaultInjector> injector;
  if (config.scenario != nullptr) {
    injector = std::make_unique<faults::FaultInjector>(*config.scenario, parameters, config.step_ns);
    injector->Attach(runtime);
  }
  PlantMeasurement delivered;  // the last reading of each channel that reached the controller
  SessionResult result;
  std::optional<RealtimePacer> pacer;
  if (config.realtime) {
    result.realtime_environment = PrepareRealtimeProcess(/*priority=*/80);
    pacer.emplace(config.step_ns, config.spin_ns);
    pacer->Reserve(static_cast<std::size_t>(steps) + 1);
  }

  driver.BeforeRun();
  const auto started = std::chrono::steady_clock::now();
  if (pacer) pacer->Start();
  TraceRow row;
  constexpr int kMaxOverrunEvents = 20;  // the count is in the statistics; the log keeps the first ones
  int overrun_events = 0;
  const auto take_fault_events = [&] {
    for (faults::FaultEvent& e : injector->TakeEvents()) result.events.push_back({e.t, e.step, std::move(e.text)});
  };
  const auto take_events = [&] {
    for (SessionEvent& e : driver.TakeEvents()) result.events.push_back(std::move(e));
  };
  for (std::int64_t k = 0;; ++k) {
    if (pacer) pacer->WaitForStep(k);
    if (injector) injector->BeginStep(k, runtime);
    row.k = k;
    row.t = runtime.time();
    row.x = runtime.state();
    row.outputs = runtime.Outputs();  // a_P, flows: none of them depends on the valve voltages
    row.Phi_D = runtime.DisturbanceForceAt(row.t);
    row.reference = profile.At(row.t);
    row.measurement = sensors.Read(k, IdealMeasurement(row.x, row.outputs));
    if (injector) {
      row.faults = injector->active_mask();
      if (k == 0) delivered = row.measurement;
      const std::uint32_t dropped = injector->ApplySensorFaults(k, row.measurement);
      for (std::size_t i = 0; i < kSensorChannelNames.size(); ++i) {
        double PlantMeasurement::*field = SensorChannelField(i);
        if (dropped & (std::uint32_t{1} << i)) {
          row.measurement.*field = delivered.*field;
        } else {
          delivered.*field = row.measurement.*field;
        }
      }
      driver.SetFaultState(row.faults, dropped);
      take_fault_events();
    }
    row.valves = driver.Drive(k, row.t, row.measurement, row.reference, row.targets);
    runtime.SetValveInputs(row.valves);
    for (TraceSink* sink : sinks) sink->Append(row);
    ++result.rows;
    for (const bus::FaultCommand& command : driver.TakeFaultCommands()) {
      if (injector) {
        injector->Trigger(command.fault, command.start, k + 1);
        take_fault_events();
      } else {
        result.events.push_back({row.t, k, "fault command for fault " + std::to_string(command.fault) +
                                               " ignored: the run has no --scenario"});
      }
    }
    take_events();
    result.stop_reason = driver.stop_reason();
    if (k == steps || !result.stop_reason.empty()) break;
    const AdvanceStatus status = runtime.Step();
    if (!status.ok()) {
      result.solver_failed = true;
      result.failure = status;
      break;
    }
    if (pacer && pacer->EndStep(k)) {
      driver.NoteOverrun(k);
      if (++overrun_events <= kMaxOverrunEvents) {
        result.events.push_back({row.t, k, "real-time overrun: step " + std::to_string(k) + " finished after its deadline"});
      }
      if (config.on_overrun == OverrunPolicy::kHalt) {
        result.overrun_halted = true;
        break;
      }
    }
  }
  driver.AfterRun(result.rows - 1);
  take_events();
  result.solver = runtime.solver_statistics();
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  if (pacer) result.realtime = pacer->ComputeStatistics();
  return result;
}

}  // namespace hehpa
