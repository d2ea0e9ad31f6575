#include "hehpa/apps/cli.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "cli_common.h"
#include "hehpa/apps/async_sink.h"
#include "hehpa/apps/bus_driver.h"
#include "hehpa/apps/campaign.h"
#include "hehpa/apps/plots.h"
#include "hehpa/apps/session.h"
#include "hehpa/apps/trace.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/random.h"
#include "hehpa/fault_injection/injector.h"
#include "hehpa/fault_injection/scenario.h"
#include "hehpa/io_bridge/bus_faults.h"
#include "hehpa/io_bridge/bus_load.h"
#include "hehpa/io_bridge/dbc.h"
#include "hehpa/io_bridge/idl.h"

namespace hehpa {
namespace {

using cli::json;
namespace fs = std::filesystem;

// What a sim or run writes, and how it ended.
struct RunOutputs {
  json summary;
  int exit_code = kExitSuccess;
};

// Options of the outputs and of the run's shape that sim and run share.
struct RunOptions {
  cli::ParameterOptions parameters;
  std::string profile = "sine";
  std::string disturbance = "on";
  std::string out_dir;
  std::string scenario_file;
  std::string trace = "full";
  std::string on_overrun = "halt";
  int spin_us = 30;

  void AddTo(CLI::App& command) {
    parameters.AddTo(command, true);
    command.add_option("--profile", profile, "sine, pulse, or a CSV file with columns t[s],a_T[m/s^2]");
    command.add_option("--disturbance", disturbance, "composite disturbance Phi_D: on or off")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--out", out_dir, "output directory (trace.csv, summary.json, plots/)")->required();
    command.add_option("--scenario", scenario_file, "fault scenario (YAML): disturbances, drifts, sensor and bus faults");
    command.add_option("--trace", trace, "full: write trace.csv; off: summary only (long real-time runs)")
        ->check(CLI::IsMember({"full", "off"}));
    command.add_option("--on-overrun", on_overrun, "real time: halt at the first missed deadline, or warn")
        ->check(CLI::IsMember({"halt", "warn"}));
    command.add_option("--spin-us", spin_us, "real time: sleep until this long before each deadline, then spin")
        ->check(CLI::Range(0, 1000000));
  }

  /// The scenario of --scenario (validated up front), if any.
  std::optional<faults::Scenario> LoadScenario() const {
    if (scenario_file.empty()) return std::nullopt;
    return faults::LoadScenario(scenario_file);
  }

  SessionConfig Session(const ParameterSet& set, bool realtime) const {
    SessionConfig config;
    config.step_ns = parameters.step_ns();
    config.duration_s = set.scenario.t_end;
    config.disturbance = disturbance == "on";
    config.realtime = realtime;
    config.on_overrun = on_overrun == "halt" ? OverrunPolicy::kHalt : OverrunPolicy::kWarn;
    config.spin_ns = static_cast<std::int64_t>(spin_us) * 1000;
    return config;
  }
};

// Runs one session into `dir`: trace.csv (unless --trace off), summary.json, and the messages a user
// needs on failure. `controller` names the run in the summary.
RunOutputs RunInto(const RunOptions& options, const ParameterSet& set, const SessionConfig& config,
                   const std::string& controller, const AccelerationProfile& profile, ValveDriver& driver,
                   bool controller_internal_columns, const fs::path& dir) {
  fs::create_directories(dir);
  std::unique_ptr<CsvTraceWriter> writer;
  if (options.trace == "full") writer = std::make_unique<CsvTraceWriter>((dir / "trace.csv").string(), controller_internal_columns);
  MetricsRecorder metrics;
  metrics.Reserve(static_cast<std::size_t>(StepCount(config.duration_s, config.step_ns)) + 1);
  std::vector<TraceSink*> sinks = {&metrics};
  // In real time the trace is formatted and written on a thread of its own, off the step loop.
  std::unique_ptr<AsyncTraceSink> async_writer;
  if (writer && config.realtime) async_writer = std::make_unique<AsyncTraceSink>(*writer);
  if (writer) sinks.push_back(async_writer ? static_cast<TraceSink*>(async_writer.get()) : writer.get());
  const SessionResult result = RunSession(set, config, profile, driver, sinks);
  if (async_writer) async_writer->Drain();
  if (writer) writer->Close();
  RunDescription description{options.profile, controller, config.disturbance, config.duration_s, config.step_s(),
                             options.parameters.params_file, options.parameters.overrides};
  RunOutputs outputs{SummarizeRun(description, set, metrics, result)};
  if (config.scenario != nullptr) {
    outputs.summary["run"]["scenario"] = {{"file", options.scenario_file},
                                          {"seed", config.scenario->seed},
                                          {"faults", config.scenario->faults.size()}};
  }
  const std::string trace_note = writer ? "the trace up to there is in " + (dir / "trace.csv").string() : "";
  if (result.realtime_environment && !result.realtime_environment->notice.empty()) {
    std::cerr << "hehpa-emu: real time: " << result.realtime_environment->notice << "\n";
  }
  if (result.solver_failed) {
    std::cerr << "hehpa-emu: solver failure (" << controller << "): CVODE returned " << result.failure.FlagName()
              << " at t = " << FormatNumber(result.failure.t) << " s, last step size "
              << FormatNumber(result.failure.last_step_size) << " s"
              << (result.failure.message.empty() ? "" : ": " + result.failure.message) << "\n";
    if (!trace_note.empty()) std::cerr << "hehpa-emu: " << trace_note << "\n";
    outputs.exit_code = kExitSolverFailure;
  } else if (result.overrun_halted) {
    std::cerr << "hehpa-emu: real-time deadline missed at t = " << FormatNumber(result.events.back().t)
              << " s; halted (--on-overrun halt)" << (trace_note.empty() ? "" : "; " + trace_note) << "\n";
    outputs.exit_code = kExitRealtimeOverrun;
  }
  outputs.summary["out_dir"] = dir.string();
  return outputs;
}

// ----- sim -----

struct SimOptions {
  RunOptions run;
  std::string controller = "ftsmc";
  std::string valve_input;
  std::string mode = "free";
  bool bus_quantization = false;
  bool plots = false;
  bool compare = false;
};

int RunSim(const SimOptions& options) {
  if (options.compare && options.controller == "none") {
    throw ConfigError("--compare runs ftsmc against smc; it cannot be combined with --controller none");
  }
  if (!options.valve_input.empty() && options.controller != "none") {
    throw ConfigError("--valve-input replays recorded inputs open loop; it needs --controller none");
  }
  const ParameterSet set = options.run.parameters.Load();
  StepCount(set.scenario.t_end, options.run.parameters.step_ns());  // a whole number of steps, checked up front
  const std::unique_ptr<AccelerationProfile> profile = MakeAccelerationProfile(options.run.profile, set.scenario);
  std::shared_ptr<const ValveInputSchedule> schedule;
  if (!options.valve_input.empty()) {
    schedule = std::make_shared<ValveInputSchedule>(ValveInputSchedule::FromCsv(options.valve_input, set.plant));
  }
  const fs::path out_dir(options.run.out_dir);
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error) throw ConfigError("--out '" + options.run.out_dir + "': cannot create the directory: " + error.message());

  const std::optional<faults::Scenario> scenario = options.run.LoadScenario();
  if (scenario && scenario->HasBusFaults()) {
    throw ConfigError(scenario->origin + ": bus faults act on a transport: give this scenario to `run` (sim has no bus)");
  }
  SessionConfig config = options.run.Session(set, options.mode == "realtime");
  if (scenario) config.scenario = &*scenario;
  const std::vector<std::string> controllers =
      options.compare ? std::vector<std::string>{"ftsmc", "smc"} : std::vector<std::string>{options.controller};
  std::vector<std::pair<std::string, json>> summaries;
  std::vector<std::pair<std::string, std::string>> traces;
  int exit_code = kExitSuccess;
  for (const auto& controller : controllers) {
    const fs::path dir = options.compare ? out_dir / controller : out_dir;
    std::unique_ptr<ValveDriver> driver;
    if (controller == "none") {
      driver = std::make_unique<ScheduleDriver>(schedule);
    } else {
      driver = std::make_unique<InProcessControllerDriver>(
          controller == "ftsmc" ? ControllerKind::kFtsmc : ControllerKind::kSmc, set, config.step_ns);
    }
    std::unique_ptr<ValveDriver> quantized;
    if (options.bus_quantization) quantized = std::make_unique<BusQuantizingDriver>(*driver);
    RunOutputs outputs = RunInto(options.run, set, config, controller, *profile, quantized ? *quantized : *driver,
                                 /*controller_internal_columns=*/true, dir);
    outputs.summary["run"]["mode"] = options.mode;
    outputs.summary["run"]["bus_quantization"] = options.bus_quantization;
    cli::WriteJsonFile(dir / "summary.json", outputs.summary);
    if (outputs.exit_code != kExitSuccess) exit_code = outputs.exit_code;
    summaries.emplace_back(controller, std::move(outputs.summary));
    if (options.run.trace == "full") traces.emplace_back(controller, (dir / "trace.csv").string());
  }
  if (options.compare) {
    json combined;
    for (const auto& [label, summary] : summaries) combined[label] = summary;
    cli::WriteJsonFile(out_dir / "compare.json", combined);
  }
  cli::PrintSummary(std::cout, summaries);
  for (const auto& [label, trace] : traces) std::cout << "  trace " << trace << "\n";
  if (options.plots) {
    if (traces.empty()) throw ConfigError("--plots needs a trace: drop --trace off");
    RenderPlots((out_dir / "plots").string(), traces);
    std::cout << "  plots " << (out_dir / "plots").string() << "/ (acceleration.png, overview.png, ...)\n";
  }
  return exit_code;
}

// ----- run (the plant as a bus node) -----

// The scenario's bus faults as the transport's gate rules (the enumerations list the same things in
// the same order: the scenario's for files, the transport's for the gate).
static_assert(static_cast<int>(faults::BusMessage::kAll) == static_cast<int>(bus::FaultedMessage::kAll));
static_assert(static_cast<int>(faults::BusFaultMode::kBusOff) == static_cast<int>(bus::BusFaultKind::kBusOff));
static_assert(static_cast<int>(faults::BusFaultMode::kErrorFrames) == static_cast<int>(bus::BusFaultKind::kErrorFrames));
std::vector<bus::BusFaultRule> BusFaultRules(const faults::Scenario& scenario, std::int64_t step_ns) {
  std::vector<bus::BusFaultRule> rules;
  for (const faults::Fault& f : scenario.faults) {
    const auto* b = std::get_if<faults::BusFault>(&f.what);
    if (b == nullptr) continue;
    const faults::StepWindow w = faults::ToSteps(f, step_ns);
    bus::BusFaultRule r;
    r.fault = static_cast<int>(&f - scenario.faults.data());
    if (f.bus_trigger) {  // waits for its FaultCommand
      r.duration_steps = w.end == faults::kNeverStep ? w.end : w.end - w.start;
    }
    r.message = static_cast<bus::FaultedMessage>(b->message);
    r.kind = static_cast<bus::BusFaultKind>(b->mode);
    r.start_step = f.bus_trigger ? faults::kNeverStep : w.start;
    r.end_step = f.bus_trigger ? faults::kNeverStep : w.end;
    r.probability = b->probability;
    r.burst = b->burst;
    r.delay_ns = static_cast<std::int64_t>(std::llround(b->delay_s * 1e9));
    r.jitter_ns = static_cast<std::int64_t>(std::llround(b->jitter_s * 1e9));
    r.rate_hz = b->rate_hz;
    rules.push_back(r);
  }
  return rules;
}

struct BusRunOptions {
  RunOptions run;
  cli::CanOptions can;
  cli::DdsCliOptions dds;
  std::string controller_on;  // "can" or "dds"; default: the one transport, or can when both
  std::string mode;
  double watchdog_ms = 0;  // 0: 2.5 periods of ValveCommand
  double start_timeout_s = 30;
  double lockstep_timeout_s = 10;
  double bitrate = 0;
  double data_bitrate = 2e6;
};

void WarnAboutBusLoad(const BusRunOptions& options) {
  if (options.bitrate <= 0 || options.can.interface.empty()) return;  // vcan has no bit rate; a bench bus does
  const bus::BusLoadReport load = bus::ComputeBusLoad(bus::BusSchema::Builtin(), options.bitrate, options.data_bitrate);
  const double used = options.can.fd ? load.fd_load : load.classic_load;
  if (used > 0.7) {
    std::cerr << "hehpa-emu: warning: the schema's cyclic messages need " << FormatNumber(std::round(used * 1000) / 10)
              << "% of a " << FormatNumber(options.bitrate) << " bit/s bus" << (options.can.fd ? " (CAN FD)" : "")
              << " (worst-case stuffing), above 70%; see hehpa-emu bus-load\n";
  }
}

int RunBus(const BusRunOptions& options) {
  const bool with_can = !options.can.interface.empty();
  if (!with_can && !options.dds.enabled) throw ConfigError("run needs a transport: --can IFACE, --dds, or both");
  std::string controller_on = options.controller_on;
  if (controller_on.empty()) controller_on = with_can ? "can" : "dds";
  if ((controller_on == "can" && !with_can) || (controller_on == "dds" && !options.dds.enabled)) {
    throw ConfigError("--controller-on " + controller_on + ": that transport is not enabled (give --" +
                      (controller_on == "can" ? std::string("can IFACE") : std::string("dds")) + ")");
  }
  const ParameterSet set = options.run.parameters.Load();
  StepCount(set.scenario.t_end, options.run.parameters.step_ns());
  const std::unique_ptr<AccelerationProfile> profile = MakeAccelerationProfile(options.run.profile, set.scenario);
  const std::optional<faults::Scenario> scenario = options.run.LoadScenario();
  WarnAboutBusLoad(options);
  BusDriverOptions driver_options;
  driver_options.mode = options.mode == "realtime" ? bus::RunMode::kRealtime : bus::RunMode::kLockstep;
  driver_options.step_ns = options.run.parameters.step_ns();
  // The controller answers every sample, so its command period is the I/O step, or the schema's cycle
  // time if that is longer.
  const double command_period_s =
      std::max(bus::BusSchema::Builtin().Message("ValveCommand").cycle_time_us * 1e-6,
               static_cast<double>(driver_options.step_ns) / 1e9);
  driver_options.watchdog_s = options.watchdog_ms > 0 ? options.watchdog_ms * 1e-3 : 2.5 * command_period_s;
  driver_options.start_timeout_s = options.start_timeout_s;
  driver_options.lockstep_timeout_s = options.lockstep_timeout_s;

  // A scenario's bus faults act on the link that carries the controller: on CAN at the frame level
  // (under the protocol, so CRC and counters see them), on DDS at the sample level.
  std::unique_ptr<bus::BusFaultGate> fault_gate;
  if (scenario && scenario->HasBusFaults()) {
    for (const faults::Fault& f : scenario->faults) {
      const auto* b = std::get_if<faults::BusFault>(&f.what);
      if (b && b->mode == faults::BusFaultMode::kErrorFrames && controller_on != "can") {
        throw ConfigError(scenario->origin + ": " + f.name + ": error frames exist on CAN only (--controller-on can)");
      }
    }
    fault_gate = std::make_unique<bus::BusFaultGate>(BusFaultRules(*scenario, driver_options.step_ns),
                                                     StreamSeed(scenario->seed, 0xB05), driver_options.step_ns);
    driver_options.fault_gate = fault_gate.get();
  }
  // The transports: the one that carries the controller first, the other for monitoring.
  std::unique_ptr<bus::CanController> can;
  std::unique_ptr<bus::PlantLink> can_link, dds_link;
  bus::DdsOptions dds_options;
  try {
    if (with_can) {
      can = options.can.Open();
      if (fault_gate && controller_on == "can") can = bus::WithBusFaults(std::move(can), *fault_gate);
      can_link = std::make_unique<bus::CanPlantLink>(*can);
    }
    if (options.dds.enabled) {
      dds_options = options.dds.Resolve();
      dds_link = bus::RegisteredDdsTransport().make_plant_link(dds_options, driver_options.mode, driver_options.watchdog_s);
    }
  } catch (const bus::TransportError& e) {
    throw ConfigError(e.what());  // a missing interface or a bad DDS configuration is a configuration error
  }
  std::vector<bus::PlantLink*> links;
  if (controller_on == "can") {
    links.push_back(can_link.get());
    if (dds_link) links.push_back(dds_link.get());
  } else {
    links.push_back(dds_link.get());
    if (can_link) links.push_back(can_link.get());
  }
  bus::PlantLinkGroup group(links);
  bus::PlantLink& link = links.size() == 1 ? *links.front() : static_cast<bus::PlantLink&>(group);
  if (fault_gate && controller_on == "dds") link.SetFaultGate(fault_gate.get());

  BusValveDriver driver(link, driver_options);
  SessionConfig config = options.run.Session(set, driver_options.mode == bus::RunMode::kRealtime);
  if (scenario) config.scenario = &*scenario;
  const fs::path dir(options.run.out_dir);
  RunOutputs outputs = RunInto(options.run, set, config, "bus", *profile, driver, /*controller_internal_columns=*/false, dir);

  json rejected;
  for (int r = 0; r < bus::kRejectReasonCount; ++r) {
    rejected[std::string(bus::ToString(static_cast<bus::RejectReason>(r)))] = driver.rejections().by_reason[static_cast<std::size_t>(r)];
  }
  json link_counters;
  for (const bus::PlantLink* l : links) {
    json counters;
    for (const auto& [key, value] : l->counters()) counters[key] = value;
    link_counters[l->name()] = counters;
  }
  outputs.summary["run"]["mode"] = options.mode;
  outputs.summary["bus"] = {{"controller_link", links.front()->name()},
                            {"watchdog_s", driver_options.watchdog_s},
                            {"watchdog_trips", driver.watchdog_trips()},
                            {"rejected_total", driver.rejections().total()},
                            {"rejected", rejected},
                            {"links", link_counters}};
  if (fault_gate) {
    json gate;
    for (const auto& [key, value] : fault_gate->counters()) gate[key] = value;
    outputs.summary["bus"]["faults"] = gate;
  }
  if (with_can) outputs.summary["bus"]["can"] = {{"interface", options.can.interface}, {"can_fd", options.can.fd}};
  if (dds_link) {
    outputs.summary["bus"]["dds"] = {{"domain", dds_options.domain_id},
                                     {"config", dds_options.config_source},
                                     {"ros2_names", dds_options.ros2_names}};
  }
  cli::WriteJsonFile(dir / "summary.json", outputs.summary);
  cli::PrintSummary(std::cout, {{options.mode, outputs.summary}});
  if (options.run.trace == "full") std::cout << "  trace " << (dir / "trace.csv").string() << "\n";
  if (driver.lost_controller()) {
    std::cerr << "hehpa-emu: " << driver.stop_reason() << "\n";
    return kExitBusPeer;
  }
  return outputs.exit_code;
}

// ----- params, bench, bus-load, dbc -----

int RunParams(const cli::ParameterOptions& options, bool as_json) {
  const ParameterSet set = options.Load();
  const json values = ParameterSetToJson(set);
  if (as_json) {
    std::cout << values.dump(1) << "\n";
    return kExitSuccess;
  }
  for (const ParameterInfo& info : ParameterSchema()) {
    std::printf("%-10s %-22s %-14s %-8s %-16s %s\n", info.section.c_str(), info.key.c_str(),
                values[info.section][info.key].dump().c_str(), info.unit.c_str(),
                info.range.empty() ? "" : info.range.c_str(), info.note.c_str());
  }
  return kExitSuccess;
}

// Per-step timing: the time between successive rows is the cost of one closed-loop step (measure,
// reference, controller, integrate).
class StepTimer final : public TraceSink {
 public:
  void Append(const TraceRow& /*row*/) override {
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

int RunBench(const cli::ParameterOptions& options, int repeats, bool as_json) {
  const ParameterSet set = options.Load();
  SessionConfig config;
  config.step_ns = options.step_ns();
  config.duration_s = set.scenario.t_end;
  const SinusoidProfile profile(set.scenario);
  StepTimer timer;
  std::vector<double> scenario_ms;
  for (int r = 0; r < repeats; ++r) {
    InProcessControllerDriver driver(ControllerKind::kFtsmc, set, config.step_ns);
    timer.Restart();
    const SessionResult result = RunSession(set, config, profile, driver, {&timer});
    if (result.solver_failed) throw SetupError("bench: the scenario failed: " + result.failure.FlagName());
    scenario_ms.push_back(result.wall_time_s * 1e3);
  }
  const std::size_t steps = timer.step_us.size();
  const Percentiles step = ComputePercentiles(timer.step_us);
  const Percentiles scenario = ComputePercentiles(scenario_ms);
  const json out = {{"step_us_p50", step.p50},     {"step_us_p99", step.p99}, {"step_us_p999", step.p999},
                    {"step_us_max", step.max},     {"scenario_ms", scenario.p50}, {"steps", steps},
                    {"repeats", repeats},          {"step_us", options.step_us}};
  if (as_json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("closed-loop step (sine, ftsmc, disturbance on), %zu steps over %d runs:\n", steps, repeats);
    std::printf("  p50 %.3f us   p99 %.3f us   p99.9 %.3f us   max %.3f us\n", step.p50, step.p99, step.p999, step.max);
    std::printf("  whole %s s scenario (median of %d): %.3f ms\n", FormatNumber(config.duration_s).c_str(), repeats,
                scenario.p50);
  }
  return kExitSuccess;
}

int RunBusLoad(double bitrate, double data_bitrate, bool as_json) {
  if (!(bitrate > 0) || !(data_bitrate > 0)) throw ConfigError("--bitrate and --data-bitrate must be positive");
  const bus::BusLoadReport load = bus::ComputeBusLoad(bus::BusSchema::Builtin(), bitrate, data_bitrate);
  if (as_json) {
    json messages = json::array();
    for (const auto& m : load.messages) {
      messages.push_back({{"name", m.name}, {"id", m.id}, {"bytes", m.bytes}, {"cycle_time_us", m.cycle_time_us},
                          {"classic_bits", m.classic_bits}, {"classic_load", m.classic_load}, {"fd_load", m.fd_load}});
    }
    std::cout << json{{"bitrate", bitrate}, {"data_bitrate", data_bitrate}, {"classic_load", load.classic_load},
                      {"fd_load", load.fd_load}, {"messages", messages}}.dump(1) << "\n";
    return kExitSuccess;
  }
  std::printf("bus load at %s bit/s (CAN FD data phase %s bit/s), worst-case bit stuffing\n", FormatNumber(bitrate).c_str(),
              FormatNumber(data_bitrate).c_str());
  std::printf("  %-20s %5s %5s %10s %6s %10s %10s\n", "message", "id", "bytes", "cycle [us]", "bits", "classic", "CAN FD");
  for (const auto& m : load.messages) {
    std::printf("  %-20s 0x%03X %5d %10d %6d %9.2f%% %9.2f%%\n", m.name.c_str(), m.id, m.bytes, m.cycle_time_us,
                m.classic_bits, 100 * m.classic_load, 100 * m.fd_load);
  }
  std::printf("  %-20s %5s %5s %10s %6s %9.2f%% %9.2f%%\n", "total", "", "", "", "", 100 * load.classic_load,
              100 * load.fd_load);
  if (load.classic_load > 0.7) std::printf("  classic CAN: above 70%% of the bus\n");
  if (load.fd_load > 0.7) std::printf("  CAN FD: above 70%% of the bus\n");
  return kExitSuccess;
}

// hehpa-emu has no DDS (dds_options.h): a --dds run continues in hehpa-emu-dds, next to it.
[[noreturn]] void ContinueInDdsTwin(char** argv) {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  const fs::path twin = (error ? fs::path(argv[0]) : self).parent_path() / "hehpa-emu-dds";
  std::string twin_text = twin.string();
  argv[0] = twin_text.data();
  execv(twin_text.c_str(), argv);
  throw SetupError("--dds: cannot start " + twin_text + " (hehpa-emu's twin with the DDS transport): " +
                   std::strerror(errno));
}

int RunIdl(const std::string& ros2_dir) {
  if (!ros2_dir.empty()) {
    std::error_code error;
    fs::create_directories(ros2_dir, error);
    if (error) throw ConfigError("--ros2-dir '" + ros2_dir + "': " + error.message());
    for (const auto& [file, text] : bus::GenerateRos2Messages(bus::BusSchema::Builtin())) {
      cli::WriteTextFile(fs::path(ros2_dir) / file, text);
    }
  }
  std::cout << bus::GenerateIdl(bus::BusSchema::Builtin());
  return kExitSuccess;
}

}  // namespace

int RunHehpaEmu(int argc, char** argv) {
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe is a write error to report, not a silent death
  CLI::App app{"HEHPA-HIL: plant emulator of the hybrid electro-hydraulic/pneumatic actuator"};
  app.require_subcommand(1);

  SimOptions sim;
  CLI::App* sim_command = app.add_subcommand("sim", "closed- or open-loop run, as fast as possible or in real time");
  sim.run.AddTo(*sim_command);
  sim_command->add_option("--controller", sim.controller, "ftsmc, smc, or none (open loop)")
      ->check(CLI::IsMember({"ftsmc", "smc", "none"}));
  sim_command->add_option("--valve-input", sim.valve_input,
                          "CSV with columns t[s],u_s[V],u_PC[V], each row held until the next (--controller none)");
  sim_command->add_option("--mode", sim.mode, "free (as fast as possible) or realtime (paced by the wall clock)")
      ->check(CLI::IsMember({"free", "realtime"}));
  sim_command->add_flag("--bus-quantization", sim.bus_quantization,
                        "pass sensors and commands through the bus codec's scaling, as run over CAN would");
  sim_command->add_flag("--plots", sim.plots, "draw PNG plots into OUT/plots");
  sim_command->add_flag("--compare", sim.compare, "run ftsmc and smc and draw them together");

  BusRunOptions run;
  CLI::App* run_command =
      app.add_subcommand("run", "the plant as a bus node (CAN, DDS, or both), with a controller on the other end");
  run.run.AddTo(*run_command);
  run.can.AddTo(*run_command, /*required=*/false);
  run.dds.AddTo(*run_command);
  run_command->add_option("--controller-on", run.controller_on,
                          "with both transports, the one the controller is on (the other is for monitoring; default can)")
      ->check(CLI::IsMember({"can", "dds"}));
  run_command->add_option("--mode", run.mode, "realtime (wall clock) or lockstep (each step waits for the controller's tick)")
      ->check(CLI::IsMember({"realtime", "lockstep"}))
      ->required();
  run_command->add_option("--watchdog-ms", run.watchdog_ms,
                          "command watchdog [ms] (default 2.5 command periods: the I/O step, or ValveCommand's "
                          "cycle time if longer)")->check(CLI::PositiveNumber);
  run_command->add_option("--start-timeout", run.start_timeout_s, "seconds to wait for Control(start)")->check(CLI::PositiveNumber);
  run_command->add_option("--lockstep-timeout", run.lockstep_timeout_s, "seconds to wait for a tick before the controller counts as lost")
      ->check(CLI::PositiveNumber);
  run_command->add_option("--bitrate", run.bitrate, "the bench bus's bit rate: warn above 70% load")->check(CLI::PositiveNumber);
  run_command->add_option("--data-bitrate", run.data_bitrate, "CAN FD data-phase bit rate")->check(CLI::PositiveNumber);

  cli::ParameterOptions params;
  bool params_json = false;
  CLI::App* params_command = app.add_subcommand("params", "print the effective parameter set");
  params.AddTo(*params_command, true);
  params_command->add_flag("--json", params_json, "as {section: {key: value}} in SI");

  cli::ParameterOptions bench;
  bool bench_json = false;
  int repeats = 20;
  CLI::App* bench_command = app.add_subcommand("bench", "time the closed-loop step and the whole scenario");
  bench.AddTo(*bench_command, true);
  bench_command->add_flag("--json", bench_json, "one JSON object");
  bench_command->add_option("--repeats", repeats, "runs of the scenario")->check(CLI::Range(1, 100000));

  double bitrate = 0, data_bitrate = 2e6;
  bool load_json = false;
  CLI::App* load_command = app.add_subcommand("bus-load", "the bus contract's load at its cycle times, classic CAN and CAN FD");
  load_command->add_option("--bitrate", bitrate, "nominal bit rate [bit/s]")->required();
  load_command->add_option("--data-bitrate", data_bitrate, "CAN FD data-phase bit rate [bit/s]");
  load_command->add_flag("--json", load_json, "as JSON");

  CLI::App* dbc_command = app.add_subcommand("dbc", "print the bus contract as a DBC file (io_bridge/hehpa.dbc)");

  std::string ros2_dir;
  CLI::App* idl_command = app.add_subcommand("idl", "print the bus contract as DDS IDL (io_bridge/hehpa.idl)");
  idl_command->add_option("--ros2-dir", ros2_dir,
                          "also write the ROS 2 message files (io_bridge/ros2/hehpa/msg/*.msg) into this folder");

  CampaignOptions campaign;
  bool campaign_no_plots = false;
  CLI::App* campaign_command = app.add_subcommand(
      "campaign", "run a fault campaign: every run of SPEC.yaml on N worker processes, results and a report in OUT");
  campaign_command->add_option("spec", campaign.spec_path, "campaign spec (YAML)")->required();
  campaign_command->add_option("--out", campaign.out_dir, "output directory (results.jsonl, report.html, ...)")->required();
  campaign_command->add_option("--jobs,-j", campaign.jobs, "worker processes")->check(CLI::Range(1, 4096));
  campaign_command->add_flag("--resume", campaign.resume, "run exactly the runs OUT/results.jsonl has no line for");
  campaign_command->add_option("--shard", campaign.shard, "I/N: only the I-th (from 0) of N disjoint slices");
  campaign_command->add_option("--replay", campaign.replay, "run only this run, with its trace and plots, into OUT")
      ->check(CLI::NonNegativeNumber);
  campaign_command->add_option("--run-timeout", campaign.run_timeout_s, "seconds before a run is killed as hung")
      ->check(CLI::PositiveNumber);
  campaign_command->add_option("--worst", campaign.worst, "worst runs replayed with traces for the report")
      ->check(CLI::Range(0, 100));
  campaign_command->add_flag("--no-plots", campaign_no_plots, "no PNGs in the report (no python3 needed)");

  std::string merge_out;
  std::vector<std::string> merge_inputs;
  bool merge_no_plots = false;
  CLI::App* merge_command = app.add_subcommand("merge", "join the results of a campaign's shards and report");
  merge_command->add_option("shards", merge_inputs, "the shards' --out folders")->required();
  merge_command->add_option("--out", merge_out, "output directory")->required();
  merge_command->add_flag("--no-plots", merge_no_plots, "no PNGs in the report");

  int exit_code = 0;
  if (cli::ParseCommandLine(app, argc, argv, "hehpa-emu", exit_code)) return exit_code;

  try {
    if (*run_command && run.dds.enabled && !bus::RegisteredDdsTransport().available()) ContinueInDdsTwin(argv);
    if (*sim_command) return RunSim(sim);
    if (*run_command) return RunBus(run);
    if (*params_command) return RunParams(params, params_json);
    if (*bench_command) return RunBench(bench, repeats, bench_json);
    if (*load_command) return RunBusLoad(bitrate, data_bitrate, load_json);
    if (*dbc_command) {
      std::cout << bus::GenerateDbc(bus::BusSchema::Builtin());
      return kExitSuccess;
    }
    if (*idl_command) return RunIdl(ros2_dir);
    if (*campaign_command) {
      campaign.plots = !campaign_no_plots;
      return RunCampaign(campaign);
    }
    if (*merge_command) return RunCampaignMerge(merge_out, merge_inputs, !merge_no_plots);
  } catch (const ConfigError& e) {
    std::cerr << "hehpa-emu: " << e.what() << "\n";
    return kExitUsageError;
  } catch (const BusPeerError& e) {
    std::cerr << "hehpa-emu: " << e.what() << "\n";
    return kExitBusPeer;
  } catch (const PlotError& e) {
    std::cerr << "hehpa-emu: plots: " << e.what() << "\n";
    return kExitOtherError;
  } catch (const std::exception& e) {
    std::cerr << "hehpa-emu: " << e.what() << "\n";
    return kExitOtherError;
  }
  return kExitOtherError;
}

}  // namespace hehpa
