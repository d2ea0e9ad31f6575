// SPDX-License-Identifier: Apache-2.0
#pragma once
// A fault campaign: one base run (profile, controller, parameters, scenario) and the axes it varies,
// crossed on a grid or sampled at random from a seed, with the acceptance criteria every run is
// judged by. Run i of a spec is always the same run: the index alone reproduces it.
//
//   name: pad-wear-sweep
//   scenario: pad-wear.yaml        # relative to this file; or `faults:` (and `seed:`) inline
//   controller: ftsmc
//   vary:
//     mode: grid                   # grid | random (then samples: N, seed: S)
//     axes:
//       - {path: faults[0].mu_d, values: [0.2, 0.3, 0.4]}
//       - {path: faults[0].ramp, range: [10 ms, 50 ms], steps: 5}
//       - {path: controller, values: [ftsmc, smc]}
//       - {path: set.plant.beta_E, values: [8e8, 1.4e9]}
//   acceptance:
//     settle_after: 20 ms
//     a_error_max: 3 m/s^2
//
// Axis paths: faults[i].KEY (a key of the scenario's fault i), seed (the scenario's), controller,
// profile, disturbance, set.SECTION.KEY (a parameter override).

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hehpa/fault_injection/scenario.h"

namespace hehpa::fault_injection {

struct CampaignAxis {
  std::string path;
  std::vector<std::string> values;  ///< grid values, or the choices random sampling picks from
  bool is_range = false;            ///< values come from [lo, hi]
  double lo = 0, hi = 0;
  std::string unit;      ///< the unit the range was written in ("ms"), appended to generated values
  int steps = 0;         ///< grid points of a range
  bool integer = false;  ///< the path takes whole numbers (seed, count, burst, an integer parameter)
};

/// Checks parameter overrides ("section.key=value"), throwing ConfigError for a bad one. The parameter
/// set is not this module's to know: the campaign runner passes hil's check.
using OverrideCheck = std::function<void(const std::vector<std::string>& overrides)>;

/// Whether a parameter key ("section.key" or "key") takes whole numbers; the campaign runner passes
/// hil's schema. A range axis on such a key gives whole numbers; on any other key, real numbers.
using IntegerParameterTest = std::function<bool(const std::string& key)>;

/// `controller: {command, transport, mode, timeout}`: the runs go against a controller on the bus
/// (the command line's --controller-cmd, --mode and --controller-timeout take precedence).
struct BusControllerSpec {
  std::string command;              ///< started per run (placeholders as for --controller-cmd)
  std::string transport;            ///< "can" or "dds"
  std::optional<std::string> mode;  ///< "lockstep" or "realtime"
  std::optional<double> timeout_s;  ///< as --controller-timeout
};

struct CampaignSpec {
  std::string name;
  std::string origin;    ///< the file, for messages
  std::string path;      ///< as given on the command line (for replay commands)
  std::string base_dir;  ///< relative files are found from here
  std::string profile = "sine";
  std::string controller = "ftsmc";
  std::optional<BusControllerSpec> bus_controller;  ///< `controller` given as a map
  bool disturbance = false;  ///< the built-in composite disturbance (the scenario carries the faults)
  std::optional<double> duration_s;
  int step_us = 100;
  int io_us = 0;  ///< the I/O cycle [us], a whole multiple of step_us (0: the step)
  /// The valves close their own spool loops: controllers give spool setpoints (a bus controller sends
  /// ValveSetpoint; pass it --valve-electronics on in its command).
  bool valve_electronics = false;
  std::string params_file;
  std::vector<std::string> overrides;  ///< "section.key=value"
  std::string scenario_yaml;           ///< the base scenario, as YAML text
  bool random = false;
  std::int64_t samples = 0;
  std::uint64_t sample_seed = 1;
  std::vector<CampaignAxis> axes;
  AcceptanceCriteria acceptance;
  std::string digest;             ///< of the file's text: results of another spec are not mixed in
  OverrideCheck check_overrides;  ///< every run's overrides are checked with it (none: not checked)
};

/// One run of a campaign, with everything that makes it.
struct CampaignRun {
  std::int64_t index = 0;
  std::vector<std::pair<std::string, std::string>> values;  ///< axis path -> value, in axis order
  std::string profile, controller;
  bool disturbance = false;
  std::vector<std::string> overrides;
  std::string scenario_yaml;
  FaultScenario scenario;  ///< scenario_yaml, parsed and validated
  std::uint64_t seed = 1;
};

/// Parses and validates a spec: every run it names is materialized and its scenario and (with
/// `check_overrides`) its parameter overrides checked, so a bad axis value is reported before
/// anything runs. Throws ConfigError.
CampaignSpec ParseCampaignSpec(const std::string& yaml_text, const std::string& origin, const std::string& base_dir,
                               OverrideCheck check_overrides = nullptr,
                               const IntegerParameterTest& integer_parameter = nullptr);
CampaignSpec LoadCampaignSpec(const std::string& path, OverrideCheck check_overrides = nullptr,
                              const IntegerParameterTest& integer_parameter = nullptr);

std::int64_t RunCount(const CampaignSpec& spec);
/// Run `index` (0 <= index < RunCount). Throws ConfigError if its scenario or overrides are invalid.
CampaignRun MaterializeRun(const CampaignSpec& spec, std::int64_t index);

/// A run's axis values as text, "path=value, path=value", for messages.
std::string DescribeValues(const CampaignRun& run);

/// The runs that put every axis value to the test, the other axes as in run 0: on a grid each value
/// of each axis (runs v * stride), at random each end of each range and each listed value (probes,
/// with index -1: no run of the campaign). The spec's loader checks their scenarios and overrides; the
/// campaign runner sets each up as it would run before running any. Throws ConfigError.
std::vector<CampaignRun> ProbeRuns(const CampaignSpec& spec);

/// "I/N": the I-th (0-based) of N disjoint slices; run i belongs to slice i mod N.
struct Shard {
  std::int64_t index = 0;
  std::int64_t count = 1;
  bool Contains(std::int64_t run) const { return run % count == index; }
  std::string ToString() const { return std::to_string(index) + "/" + std::to_string(count); }
};
Shard ParseShard(const std::string& text);

}  // namespace hehpa::fault_injection
