// SPDX-License-Identifier: Apache-2.0
// hehpa-emu run: the plant as a bus node (CAN, DDS, or both) with a controller on the other end.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <optional>

#include <unistd.h>

#include "commands.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/step_clock.h"
#include "hehpa/hil/trace_file.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/fault_binding.h"
#include "hehpa/hil/output_files.h"
#include "hehpa/hil/plant_bus_node.h"
#include "hehpa/io_bridge/bus_load.h"
#include "hehpa/io_bridge/dds_options.h"
#include "hehpa/io_bridge/message_gate.h"
#include "run_outputs.h"

namespace hehpa::apps {
namespace {

using emulator::ConfigError;
using emulator::FormatNumber;

class RunCommand final : public Subcommand {
 public:
  void Register(CLI::App& app) override {
    command_ =
        app.add_subcommand("run", "the plant as a bus node (CAN, DDS, or both), with a controller on the other end");
    run_.AddTo(*command_);
    can_.AddTo(*command_, /*required=*/false);
    dds_.AddTo(*command_);
    command_
        ->add_option("--controller-on", controller_on_,
                     "with both transports, the one the controller is on (the other is for monitoring; default can)")
        ->check(CLI::IsMember({"can", "dds"}));
    command_
        ->add_option("--mode", mode_, "realtime (wall clock) or lockstep (each step waits for the controller's tick)")
        ->check(CLI::IsMember({"realtime", "lockstep"}))
        ->required();
    command_
        ->add_option("--watchdog-ms", watchdog_ms_,
                     "command watchdog [ms] (default 2.5 command periods: the I/O step, or ValveCommand's "
                     "cycle time if longer)")
        ->check(cli::PositiveUpTo(1e9));
    command_->add_option("--start-timeout", start_timeout_s_, "seconds to wait for Control(start)")
        ->check(cli::PositiveUpTo(1e6));
    command_
        ->add_option("--lockstep-timeout", lockstep_timeout_s_,
                     "seconds to wait for a tick before the controller counts as lost")
        ->check(cli::PositiveUpTo(1e6));
    command_->add_option("--bitrate", bitrate_, "the bench bus's bit rate: warn above 70% load")
        ->check(cli::PositiveUpTo(1e9));
    command_->add_option("--data-bitrate", data_bitrate_, "CAN FD data-phase bit rate")->check(cli::PositiveUpTo(1e9));
  }

  int Run(char** argv) override {
    if ((dds_.enabled && !io_bridge::RegisteredDdsTransport().available()) ||
        !hil::TraceFormatAvailable(run_.trace_format)) {
      cli::ContinueInDdsTwin(argv);  // the dynamic twin carries DDS and HDF5
    }
    hil::SetLogTimestamps(true);  // a bench run: its messages say when
    return RunBus();
  }

 private:
  int RunBus();
  void WarnAboutBusLoad(const hil::SessionConfig& config) const;

  RunOptions run_;
  cli::CanOptions can_;
  cli::DdsCliOptions dds_;
  std::string controller_on_;  // "can" or "dds"; default: the one transport, or can when both
  std::string mode_;
  double watchdog_ms_ = 0;  // 0: 2.5 periods of ValveCommand
  double start_timeout_s_ = 30;
  double lockstep_timeout_s_ = 10;
  double bitrate_ = 0;
  double data_bitrate_ = 2e6;
};

void RunCommand::WarnAboutBusLoad(const hil::SessionConfig& config) const {
  if (bitrate_ <= 0 || can_.interface.empty()) return;  // vcan has no bit rate; a bench bus does
  const io_bridge::BusLoadReport load =
      io_bridge::ComputeBusLoad(io_bridge::BusSchema::Builtin(), bitrate_, data_bitrate_,
                                static_cast<int>(config.io_ns() / 1000), config.valve_electronics);
  const double used = can_.fd ? load.fd_load : load.classic_load;
  if (used > 0.7) {
    hil::LogWarning("the schema's cyclic messages need " + emulator::FormatNumber(std::round(used * 1000) / 10) +
                    "% of a " + emulator::FormatNumber(bitrate_) + " bit/s bus" + (can_.fd ? " (CAN FD)" : "") +
                    " at an I/O cycle of " + emulator::FormatNumber(static_cast<double>(config.io_ns()) / 1e3) +
                    " us (worst-case stuffing), above 70%; see hehpa-emu bus-load");
  }
}

int RunCommand::RunBus() {
  const bool with_can = !can_.interface.empty();
  if (!with_can && !dds_.enabled) throw emulator::ConfigError("run needs a transport: --can IFACE, --dds, or both");
  std::string controller_on = controller_on_;
  if (controller_on.empty()) controller_on = with_can ? "can" : "dds";
  if ((controller_on == "can" && !with_can) || (controller_on == "dds" && !dds_.enabled)) {
    throw emulator::ConfigError("--controller-on " + controller_on + ": that transport is not enabled (give --" +
                                (controller_on == "can" ? std::string("can IFACE") : std::string("dds")) + ")");
  }
  const hil::ParameterSet set = run_.parameters.Load();
  emulator::StepCount(set.scenario.t_end, run_.parameters.step_ns());
  const std::unique_ptr<profiles::AccelerationProfile> profile =
      profiles::MakeAccelerationProfile(run_.profile, set.scenario);
  const std::optional<fault_injection::FaultScenario> scenario =
      run_.LoadFaultScenario(set.scenario.t_end, /*controller_on_bus=*/true);
  const io_bridge::RunMode mode = mode_ == "realtime" ? io_bridge::RunMode::kRealtime : io_bridge::RunMode::kLockstep;
  hil::SessionConfig config = run_.Session(set, mode == io_bridge::RunMode::kRealtime);
  WarnAboutBusLoad(config);
  // The bus node lives on the I/O cycle: its step counter, watchdog and reference period count cycles.
  hil::PlantBusNodeOptions node_options = hil::PlantBusNodeOptionsFor(set, mode, config.io_ns());
  node_options.valve_electronics = config.valve_electronics;
  if (watchdog_ms_ > 0) node_options.watchdog_s = watchdog_ms_ * 1e-3;
  node_options.start_timeout_s = start_timeout_s_;
  node_options.lockstep_timeout_s = lockstep_timeout_s_;
  // A scenario's bus faults act on the link that carries the controller: on CAN at the frame level
  // (under the protocol, so CRC and counters see them), on DDS at the sample level.
  std::optional<hil::ScenarioBinding> faults;
  hil::BusFaultGate* fault_gate = nullptr;
  if (scenario) {
    config.faults = &faults.emplace(*scenario, set, config.step_ns);
    fault_gate = faults->EnableBusFaults(controller_on == "can");
  }
  // The transports: the one that carries the controller first, the other for monitoring.
  std::unique_ptr<io_bridge::CanController> can;
  std::unique_ptr<io_bridge::PlantLink> can_link, dds_link;
  io_bridge::DdsOptions dds_options;
  try {
    if (with_can) {
      can = can_.Open();
      if (fault_gate && controller_on == "can") can = io_bridge::WithMessageGate(std::move(can), *fault_gate);
      can_link = std::make_unique<io_bridge::CanPlantLink>(*can, /*fd_packing=*/can_.fd);
    }
    if (dds_.enabled) {
      dds_options = dds_.Resolve();
      dds_options.valve_electronics = config.valve_electronics;
      dds_link =
          io_bridge::RegisteredDdsTransport().make_plant_link(dds_options, node_options.mode, node_options.watchdog_s);
    }
  } catch (const io_bridge::TransportError& e) {
    throw emulator::ConfigError(e.what());  // a missing interface or a bad DDS configuration is a configuration error
  }
  std::vector<io_bridge::PlantLink*> links;
  if (controller_on == "can") {
    links.push_back(can_link.get());
    if (dds_link) links.push_back(dds_link.get());
  } else {
    links.push_back(dds_link.get());
    if (can_link) links.push_back(can_link.get());
  }
  io_bridge::PlantLinkGroup group(links);
  io_bridge::PlantLink& link = links.size() == 1 ? *links.front() : static_cast<io_bridge::PlantLink&>(group);
  if (fault_gate && controller_on == "dds") link.SetFaultGate(fault_gate);

  hil::PlantBusNode node(link, node_options);
  const fs::path dir(run_.out_dir);
  const hil::DirectoryLock lock(dir, "--out");  // one run per directory: a second is refused
  std::optional<RunOutputs> ran;
  const auto began = std::chrono::steady_clock::now();
  try {
    ran = RunInto(run_, set, config, "bus", *profile, node, /*controller_internal_columns=*/false, dir);
  } catch (const hil::BusPeerError& e) {
    // The controller never started the run.
    WriteRunJUnitError(run_, "run", "controller_timeout", e.what(),
                       std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count());
    throw;
  }
  RunOutputs& outputs = *ran;

  json rejected;
  for (int r = 0; r < io_bridge::kRejectReasonCount; ++r) {
    rejected[std::string(io_bridge::ToString(static_cast<io_bridge::RejectReason>(r)))] =
        node.rejections().by_reason[static_cast<std::size_t>(r)];
  }
  json link_counters;
  for (const io_bridge::PlantLink* l : links) {
    json counters;
    for (const auto& [key, value] : l->counters()) counters[key] = value;
    link_counters[l->name()] = counters;
  }
  outputs.summary["run"]["mode"] = mode_;
  outputs.summary["bus"] = {{"controller_link", links.front()->name()},
                            {"watchdog_s", node_options.watchdog_s},
                            {"watchdog_trips", node.watchdog_trips()},
                            {"rejected_total", node.rejections().total()},
                            {"rejected", rejected},
                            {"links", link_counters}};
  if (fault_gate) {
    json gate;
    for (const auto& [key, value] : fault_gate->counters()) gate[key] = value;
    outputs.summary["bus"]["faults"] = gate;
  }
  if (with_can) outputs.summary["bus"]["can"] = {{"interface", can_.interface}, {"can_fd", can_.fd}};
  if (dds_link) {
    outputs.summary["bus"]["dds"] = {{"domain", dds_options.domain_id},
                                     {"config", dds_options.config_source},
                                     {"ros2_names", dds_options.ros2_names}};
  }
  CloseTrace(outputs);
  hil::WriteJsonFile(dir / "summary.json", outputs.summary);
  outputs.bus_rejected = node.rejections().total();
  PrintSummary(std::cout, {{mode_, &outputs}});
  if (node.lost_controller()) {
    outputs.failed.insert(
        outputs.failed.begin(),
        "controller_timeout: " + outputs.summary.value("stop_reason", std::string("controller lost")));
  }
  WriteRunJUnit(run_, "run", {{mode_, &outputs}});
  if (run_.trace == "full") std::cout << "  trace " << (dir / run_.TraceFileName()).string() << "\n";
  if (node.lost_controller()) {
    hil::LogError(outputs.summary.value("stop_reason", std::string("the controller was lost")));
    return kExitBusPeer;
  }
  return outputs.exit_code;
}

}  // namespace

std::unique_ptr<Subcommand> MakeRunCommand() { return std::make_unique<RunCommand>(); }

}  // namespace hehpa::apps
