// SPDX-License-Identifier: Apache-2.0
// hehpa-ctrl: the reference controller as its own process on the bus, the box a user's firmware
// replaces.
#include <charconv>
#include <cstdint>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.h"
#include "hehpa/apps/cli.h"
#include "hehpa/apps/exit_codes.h"
#include "hehpa/hil/log.h"
#include "hehpa/hil/controller_node.h"
#include "hehpa/emulator/build_info.h"
#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/realtime.h"
#include "hehpa/io_bridge/codec.h"
#include "hehpa/io_bridge/dds_options.h"
#include "hehpa/io_bridge/links.h"

namespace hehpa::apps {

int RunHehpaCtrl(int argc, char** argv) {
  CLI::App app{
      "HEHPA-HIL reference controller as a bus node: reads the plant's sensor frames, sends valve commands "
      "(and lockstep ticks)"};
  app.option_defaults()->always_capture_default();  // --help shows each option's default
  app.footer(cli::kExitCodeFooter);
  app.set_version_flag("--version", emulator::VersionLine("hehpa-ctrl"),
                       "print the version, the source commit and the build type, and exit");
  cli::LogFlags log_flags;
  log_flags.AddTo(app);
  cli::ParameterOptions parameters;
  cli::CanOptions can_options;
  cli::DdsCliOptions dds_options;
  std::string controller = "ftsmc";
  std::string profile_name = "sine";
  std::string reference = "profile";
  std::string valve_electronics = "off";
  double timeout_s = 30;
  bool round_trip = false;
  bool serve = false;
  std::vector<std::string> fault_commands;
  parameters.AddTo(app, false);
  can_options.AddTo(app, /*required=*/false);
  dds_options.AddTo(app);
  app.add_option("--controller", controller, "ftsmc or smc")->check(CLI::IsMember({"ftsmc", "smc"}));
  CLI::Option* profile_option = app.add_option(
      "--profile", profile_name, "sine, pulse, or a CSV file with columns t[s],a_T[m/s^2] (as the plant's)");
  app.add_option("--reference", reference,
                 "profile: track --profile; bus: track the Reference messages the plant sends (no --profile)")
      ->check(CLI::IsMember({"profile", "bus"}))
      ->excludes(profile_option);
  app.add_option("--valve-electronics", valve_electronics,
                 "on: the plant's valves close their own spool loops (its --valve-electronics on): run the outer "
                 "loops only and send spool setpoints (ValveSetpoint) instead of voltages")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--timeout", timeout_s, "give up after this many seconds without a sample from the plant")
      ->check(cli::PositiveUpTo(1e6));
  app.add_flag("--round-trip", round_trip,
               "benchmark: time each command to the plant's next sensor sample and print percentiles as JSON");
  app.add_flag("--serve", serve,
               "stay up across runs (a campaign's --controller-attach): after the plant's Status(stopped), "
               "answer its next Status(waiting) with a start, the controller's state reset");
  app.add_option("--fault-command", fault_commands,
                 "STEP:FAULT[:stop]: on answering sample STEP, send FaultCommand(start, or stop) for the plant "
                 "scenario's fault FAULT (one with trigger: bus); repeatable");
  int exit_code = 0;
  if (cli::ParseCommandLine(app, argc, argv, "hehpa-ctrl", exit_code)) return exit_code;
  log_flags.Apply("hehpa-ctrl");

  try {
    hil::ControllerNodeOptions options;
    for (const std::string& text : fault_commands) {
      // STEP:FAULT or STEP:FAULT:stop, in decimal
      const auto first = text.find(':');
      const auto second = first == std::string::npos ? std::string::npos : text.find(':', first + 1);
      const std::string step = text.substr(0, first);
      const std::string fault = first == std::string::npos ? "" : text.substr(first + 1, second - first - 1);
      const std::string action = second == std::string::npos ? "start" : text.substr(second + 1);
      const auto whole = [](const std::string& s, long long max) -> std::optional<long long> {
        long long value = 0;
        const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
        if (s.empty() || ec != std::errc() || end != s.data() + s.size() || value < 0 || value > max) return {};
        return value;
      };
      const std::optional<long long> step_number = whole(step, std::numeric_limits<std::int64_t>::max());
      const std::optional<long long> fault_number = whole(fault, 51);
      if (!step_number || !fault_number || (action != "start" && action != "stop")) {
        throw emulator::ConfigError("--fault-command '" + text +
                                    "' expects STEP:FAULT or STEP:FAULT:stop (STEP a sample number, FAULT 0..51)");
      }
      options.fault_commands.emplace_back(*step_number,
                                          io_bridge::FaultCommand{static_cast<int>(*fault_number), action == "start"});
    }
    const hil::ParameterSet set = parameters.Load();
    std::unique_ptr<profiles::AccelerationProfile> profile;
    if (reference == "profile") profile = profiles::MakeAccelerationProfile(profile_name, set.scenario);
    if (can_options.interface.empty() == !dds_options.enabled) {
      throw emulator::ConfigError("give one transport for the controller: --can IFACE or --dds");
    }
    std::unique_ptr<io_bridge::CanController> can;
    std::unique_ptr<io_bridge::ControllerLink> link;
    try {
      if (dds_options.enabled) {
        if (!io_bridge::RegisteredDdsTransport().available())
          throw emulator::ConfigError("--dds: this build has no DDS transport");
        io_bridge::DdsOptions resolved = dds_options.Resolve();
        resolved.valve_electronics = valve_electronics == "on";
        link = io_bridge::RegisteredDdsTransport().make_controller_link(resolved, parameters.step_ns());
      } else {
        can = can_options.Open();
        link = std::make_unique<io_bridge::CanControllerLink>(*can, /*fd_packing=*/can_options.fd);
      }
    } catch (const io_bridge::TransportError& e) {
      throw emulator::ConfigError(e.what());
    }
    options.kind =
        controller == "ftsmc" ? controller_ref::ControllerKind::kFtsmc : controller_ref::ControllerKind::kSmc;
    options.step_ns = parameters.step_ns();
    options.idle_timeout_s = timeout_s;
    options.measure_round_trip = round_trip;
    options.valve_electronics = valve_electronics == "on";
    options.reference = reference == "bus" ? hil::ReferenceSource::kBus : hil::ReferenceSource::kProfile;
    const auto answered = [&options](const hil::ControllerNodeResult& r) {
      std::string text =
          std::to_string(r.samples) + " samples answered, " + std::to_string(r.incomplete_samples) + " incomplete";
      if (options.reference == hil::ReferenceSource::kBus)
        text += ", " + std::to_string(r.samples_without_reference) + " without their reference";
      return text;
    };
    hil::ControllerNodeResult result = hil::RunControllerNode(*link, set, profile.get(), options);
    // Serving: every run the plant ends is followed by the next, from a fresh controller state (the
    // link stays, and forgets the last run's sequence counters: the next plant starts its own at 0),
    // until the plant is silent for --timeout; then it exits 0.
    options.ignore_stops_before_start = true;  // the last run's repeated Status(stopped)
    for (int runs = 1; serve && result.plant_stopped; ++runs) {
      std::cout << "hehpa-ctrl: run " << runs << ": " << answered(result) << std::endl;
      link->ResetForNextRun();
      result = hil::RunControllerNode(*link, set, profile.get(), options);
      if (result.plant_silent && result.samples == 0) {
        std::cout << "hehpa-ctrl: served " << runs << " runs; no plant for " << emulator::FormatNumber(timeout_s)
                  << " s" << std::endl;
        return kExitSuccess;
      }
    }
    if (round_trip) {
      const std::size_t samples = result.round_trip_us.size();
      const emulator::Percentiles p = emulator::ComputePercentiles(result.round_trip_us);
      std::cout << cli::json{{"round_trip_us_p50", p.p50}, {"round_trip_us_p99", p.p99}, {"round_trip_us_p999", p.p999},
                             {"round_trip_us_max", p.max}, {"samples", samples},         {"link", link->name()}}
                       .dump()
                << "\n";
    }
    std::cout << "hehpa-ctrl: " << answered(result) << "; rejected:";
    for (int r = 0; r < io_bridge::kRejectReasonCount; ++r) {
      std::cout << ' ' << io_bridge::ToString(static_cast<io_bridge::RejectReason>(r)) << '='
                << result.rejections.by_reason[static_cast<std::size_t>(r)];
    }
    std::cout << "\n";
    if (!result.plant_stopped) {
      hil::LogError(result.error);
      return kExitBusPeer;
    }
    return kExitSuccess;
  } catch (const emulator::ConfigError& e) {
    hil::LogError(e.what());
    return kExitUsageError;
  } catch (const std::exception& e) {
    hil::LogError(e.what());
    return kExitOtherError;
  }
}

}  // namespace hehpa::apps
