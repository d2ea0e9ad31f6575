// SPDX-License-Identifier: Apache-2.0
#include "hehpa/fault_injection/campaign_spec.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "hehpa/emulator/parameters.h"
#include "hehpa/emulator/random.h"
#include "hehpa/fault_injection/injector.h"
#include "yaml_reader.h"

namespace hehpa::fault_injection {
namespace {

using detail::MapReader;
namespace fs = std::filesystem;

constexpr std::int64_t kMaxRuns = 10'000'000;

// FNV-1a 64 of the spec's text: a run index means the same run only under the same spec.
std::string Digest(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::string Resolve(const std::string& base_dir, const std::string& file) {
  if (file.empty() || fs::path(file).is_absolute() || base_dir.empty()) return file;
  return (fs::path(base_dir) / file).lexically_normal().string();
}

// "30 ms" -> (30, "ms"); "0.3" -> (0.3, "").
std::pair<double, std::string> SplitNumber(const std::string& raw, const MapReader& r, const std::string& what) {
  const std::string text = detail::Trim(raw);
  std::size_t split = 0;
  while (split < text.size() && !std::isspace(static_cast<unsigned char>(text[split]))) ++split;
  const auto number = emulator::ParseNumber(std::string_view(text).substr(0, split));
  if (!number || !std::isfinite(*number)) r.Fail(what + ": '" + text + "' is not a finite number");
  return {*number, detail::Trim(text.substr(split))};
}

std::string NumberText(double value, const std::string& unit) {
  return emulator::FormatNumber(value) + (unit.empty() ? "" : " " + unit);
}

// Whether an axis path takes whole numbers: the scenario's seed, a fault's count or burst, an
// integer parameter. Only there are a range's values rounded; elsewhere they stay real however the
// range's ends are written.
bool TakesWholeNumbers(const std::string& path, const IntegerParameterTest& integer_parameter) {
  if (path == "seed") return true;
  if (path.rfind("set.", 0) == 0) return integer_parameter && integer_parameter(path.substr(4));
  if (const auto close = path.find("]."); path.rfind("faults[", 0) == 0 && close != std::string::npos) {
    const std::string key = path.substr(close + 2);
    return std::find(kIntegerFaultKeys.begin(), kIntegerFaultKeys.end(), key) != kIntegerFaultKeys.end();
  }
  return false;
}

CampaignAxis ReadAxis(const YAML::Node& node, const std::string& where, bool random,
                      const IntegerParameterTest& integer_parameter) {
  MapReader r(node, where);
  CampaignAxis axis;
  axis.path = r.Scalar("path");
  const bool has_values = r.Has("values"), has_range = r.Has("range");
  if (has_values == has_range) r.Fail("give exactly one of 'values' and 'range'");
  if (has_values) {
    const YAML::Node values = r.Child("values");
    if (!values.IsSequence() || values.size() == 0) r.Fail("'values' expects a non-empty list");
    for (const auto& v : values) {
      if (!v.IsScalar()) r.Fail("'values' expects plain values");
      if (std::find(axis.values.begin(), axis.values.end(), v.Scalar()) != axis.values.end()) {
        r.FailKey("values", "'values' lists '" + v.Scalar() + "' twice: every run would be run twice");
      }
      axis.values.push_back(v.Scalar());
    }
  } else {
    const YAML::Node range = r.Child("range");
    if (!range.IsSequence() || range.size() != 2 || !range[0].IsScalar() || !range[1].IsScalar()) {
      r.Fail("'range' expects [low, high]");
    }
    auto [lo, lo_unit] = SplitNumber(range[0].Scalar(), r, "'range'");
    auto [hi, hi_unit] = SplitNumber(range[1].Scalar(), r, "'range'");
    if (lo_unit != hi_unit) r.Fail("'range' ends in different units ('" + lo_unit + "', '" + hi_unit + "')");
    if (!(lo <= hi)) r.Fail("'range' = [" + range[0].Scalar() + ", " + range[1].Scalar() + "]: low above high");
    axis.integer = TakesWholeNumbers(axis.path, integer_parameter);
    const std::string ends = "[" + range[0].Scalar() + ", " + range[1].Scalar() + "]";
    if (axis.integer && (lo != std::floor(lo) || hi != std::floor(hi) || std::abs(lo) > 1e15 || std::abs(hi) > 1e15)) {
      r.Fail("'range' = " + ends + ": '" + axis.path + "' takes whole numbers, so the ends must be whole numbers");
    }
    axis.is_range = true;
    axis.lo = lo;
    axis.hi = hi;
    axis.unit = lo_unit;
    if (!random) axis.steps = static_cast<int>(r.Integer("steps", 0, 1, 100000));
    if (!random && axis.steps == 0) r.Fail("a range on a grid needs 'steps'");
    if (random && r.Has("steps")) r.Fail("'steps' applies to grids only");
    if (axis.integer && axis.steps > 1 && static_cast<double>(axis.steps) > hi - lo + 1) {
      r.Fail("'steps' = " + std::to_string(axis.steps) + " over " + ends + ": '" + axis.path +
             "' takes whole numbers, and the range holds only " + emulator::FormatNumber(hi - lo + 1) +
             " (the grid would repeat runs)");
    }
    if (!axis.integer && axis.steps > 1 && lo == hi) r.Fail("'range' = " + ends + " has one value: give 'steps: 1'");
  }
  r.RejectUnknownKeys();
  const std::string& p = axis.path;
  const bool known = p == "seed" || p == "controller" || p == "profile" || p == "disturbance" ||
                     p.rfind("set.", 0) == 0 || (p.rfind("faults[", 0) == 0 && p.find("].") != std::string::npos);
  if (!known) {
    r.Fail("'path' = '" + p +
           "' is not one of: faults[I].KEY, seed, controller, profile, disturbance, set.SECTION.KEY");
  }
  return axis;
}

// A range axis's value as text: whole numbers as integers (to_chars would write 1000000 as "1e+06",
// which an integer key refuses), the rest as the shortest round-trip form.
std::string RangeValueText(const CampaignAxis& a, double value) {
  if (a.integer) return std::to_string(static_cast<long long>(value)) + (a.unit.empty() ? "" : " " + a.unit);
  return NumberText(value + 0.0, a.unit);
}

std::size_t AxisSize(const CampaignAxis& a) { return a.is_range ? static_cast<std::size_t>(a.steps) : a.values.size(); }

// Grid point i of a range axis (whole numbers, evenly spread, for an integer axis). "+ 0.0" makes
// -0 into 0: the same value is written one way.
std::string AxisValue(const CampaignAxis& a, std::size_t i) {
  if (!a.is_range) return a.values[i];
  const double u = a.steps == 1 ? 0.0 : static_cast<double>(i) / (a.steps - 1);
  const double v = a.lo + (a.hi - a.lo) * u;
  return RangeValueText(a, a.integer ? std::round(v) : v);
}

// A value of a range axis drawn from u in [0, 1): uniform over the range, or over its whole numbers.
std::string RandomRangeValue(const CampaignAxis& a, double u) {
  const double v = a.integer ? std::min(a.hi, std::floor(a.lo + (a.hi - a.lo + 1) * u)) : a.lo + (a.hi - a.lo) * u;
  return RangeValueText(a, v);
}

}  // namespace

// ParseCampaignSpec without the net that catches yaml-cpp's own exceptions.
static CampaignSpec ParseCampaignDocument(const std::string& yaml_text, const std::string& origin,
                                          const std::string& base_dir, OverrideCheck check_overrides,
                                          const IntegerParameterTest& integer_parameter) {
  const YAML::Node root = detail::LoadStrictYaml(yaml_text, origin);
  if (!root || root.IsNull()) throw emulator::ConfigError(origin + ": empty campaign spec");
  CampaignSpec spec;
  spec.origin = origin;
  spec.base_dir = base_dir;
  spec.digest = Digest(yaml_text);
  spec.check_overrides = std::move(check_overrides);
  MapReader r(root, origin);
  spec.name = r.Has("name") ? r.Scalar("name") : "campaign";
  spec.profile = r.Has("profile") ? r.Scalar("profile") : "sine";
  if (r.Has("controller") && r.Child("controller").IsMap()) {
    MapReader c(r.Child("controller"), origin + ": controller");
    BusControllerSpec bus;
    bus.command = c.Scalar("command");
    if (bus.command.find_first_not_of(" \t") == std::string::npos) c.Fail("'command' is empty");
    bus.transport = c.Choice("transport", "", {"can", "dds"});
    if (bus.transport.empty()) c.Fail("'transport' is required: can or dds");
    if (c.Has("mode")) bus.mode = c.Choice("mode", "lockstep", {"lockstep", "realtime"});
    if (c.Has("timeout")) bus.timeout_s = c.Quantity("timeout", "s", 0, 0, 3600, true);
    c.RejectUnknownKeys();
    spec.bus_controller = std::move(bus);
  } else {
    spec.controller = r.Choice("controller", "ftsmc", {"ftsmc", "smc"});
  }
  spec.disturbance = r.Boolean("disturbance", false);
  if (r.Has("duration")) spec.duration_s = r.Quantity("duration", "s", 0, 0, 1e5, true);
  spec.step_us = static_cast<int>(r.Integer("step_us", 100, 1, 1000000));
  spec.io_us = static_cast<int>(r.Integer("io_us", 0, 1, 1000000));
  if (spec.io_us % spec.step_us != 0) {
    r.Fail("'io_us' = " + std::to_string(spec.io_us) + " is not a whole multiple of step_us " +
           std::to_string(spec.step_us));
  }
  spec.valve_electronics = r.Boolean("valve_electronics", false);
  if (r.Has("params")) spec.params_file = Resolve(base_dir, r.Scalar("params"));
  if (r.Has("set")) {
    const YAML::Node set = r.Child("set");
    if (!set.IsMap()) r.Fail("'set' expects a map of parameter keys to values");
    for (const auto& entry : set) spec.overrides.push_back(entry.first.Scalar() + "=" + entry.second.Scalar());
  }
  const bool has_file = r.Has("scenario"), has_inline = r.Has("faults");
  if (has_file && has_inline) r.Fail("give 'scenario' (a file) or 'faults' (inline), not both");
  if (has_file) {
    const std::string file = Resolve(base_dir, r.Scalar("scenario"));
    spec.scenario_yaml = emulator::ReadInputFile(file, "scenario");
    // Its own errors, named by its file; its criteria stand when the spec gives none.
    spec.acceptance =
        ParseFaultScenario(spec.scenario_yaml, "scenario '" + file + "'").acceptance.value_or(spec.acceptance);
  } else {
    YAML::Node scenario;
    if (has_inline) scenario["faults"] = r.Child("faults");
    if (r.Has("seed")) scenario["seed"] = r.Child("seed");
    YAML::Emitter out;
    out << scenario;
    spec.scenario_yaml = out.c_str();
  }
  if (r.Has("vary")) {
    MapReader vary(r.Child("vary"), origin + ": vary");
    spec.random = vary.Choice("mode", "grid", {"grid", "random"}) == "random";
    if (spec.random) {
      spec.samples = vary.Integer("samples", 0, 1, kMaxRuns);
      if (spec.samples == 0) vary.Fail("mode random needs 'samples'");
      spec.sample_seed = static_cast<std::uint64_t>(vary.Integer("seed", 1, 0, std::numeric_limits<long long>::max()));
    }
    const YAML::Node axes = vary.Child("axes");
    if (!axes.IsSequence() || axes.size() == 0) vary.Fail("'axes' expects a non-empty list");
    for (std::size_t i = 0; i < axes.size(); ++i) {
      const std::string where = origin + ": vary.axes[" + std::to_string(i) + "]";
      spec.axes.push_back(ReadAxis(axes[i], where, spec.random, integer_parameter));
      for (std::size_t j = 0; j + 1 < spec.axes.size(); ++j) {
        if (spec.axes[j].path == spec.axes.back().path) {
          throw emulator::ConfigError(where + ": 'path' = '" + spec.axes.back().path + "' is vary.axes[" +
                                      std::to_string(j) + "]'s path too: one axis per path");
        }
      }
    }
    vary.RejectUnknownKeys();
  }
  if (r.Has("acceptance")) {
    spec.acceptance = detail::ReadAcceptanceCriteria(r.Child("acceptance"), origin + ": acceptance");
  }
  r.RejectUnknownKeys();

  // Every value of every axis (a random axis: its ends and listed values), materialized and checked
  // now with the other axes as in run 0: a bad value fails the spec, not run 731 at 3 a.m.
  // Combinations that only fail together are recorded as that run's "invalid" verdict.
  const std::int64_t runs = RunCount(spec);
  if (runs > kMaxRuns)
    throw emulator::ConfigError(origin + ": " + std::to_string(runs) + " runs; at most " + std::to_string(kMaxRuns));
  if (spec.check_overrides) spec.check_overrides(spec.overrides);
  ProbeRuns(spec);
  if (spec.random) {
    for (std::int64_t i = 1; i < std::min<std::int64_t>(runs, 1000); ++i) MaterializeRun(spec, i);
  }
  return spec;
}

CampaignSpec ParseCampaignSpec(const std::string& yaml_text, const std::string& origin, const std::string& base_dir,
                               OverrideCheck check_overrides, const IntegerParameterTest& integer_parameter) {
  try {
    return ParseCampaignDocument(yaml_text, origin, base_dir, std::move(check_overrides), integer_parameter);
  } catch (const YAML::Exception& e) {
    throw emulator::ConfigError(origin + ": " + e.what());  // a node of an unexpected kind the checks missed
  }
}

CampaignSpec LoadCampaignSpec(const std::string& path, OverrideCheck check_overrides,
                              const IntegerParameterTest& integer_parameter) {
  const std::string text = emulator::ReadInputFile(path, "campaign spec");
  CampaignSpec spec = ParseCampaignSpec(text, "campaign spec '" + path + "'", fs::path(path).parent_path().string(),
                                        std::move(check_overrides), integer_parameter);
  spec.path = path;
  return spec;
}

std::int64_t RunCount(const CampaignSpec& spec) {
  if (spec.random) return spec.samples;
  std::int64_t n = 1;
  for (const CampaignAxis& a : spec.axes) {
    n *= static_cast<std::int64_t>(AxisSize(a));
    if (n > kMaxRuns) return n;
  }
  return n;
}

// The value of each axis in run `index`.
static std::vector<std::string> ValuesOfRun(const CampaignSpec& spec, std::int64_t index) {
  // Grid: the index in mixed radix, the last axis fastest. Random: a stream of its own per run, so
  // run i is the same whichever runs come before it.
  std::mt19937_64 rng(emulator::StreamSeed(spec.sample_seed, static_cast<std::uint64_t>(index)));
  std::int64_t rest = index;
  std::vector<std::string> chosen(spec.axes.size());
  for (std::size_t a = spec.axes.size(); a-- > 0;) {
    const CampaignAxis& axis = spec.axes[a];
    if (spec.random) continue;
    const auto size = static_cast<std::int64_t>(AxisSize(axis));
    chosen[a] = AxisValue(axis, static_cast<std::size_t>(rest % size));
    rest /= size;
  }
  if (spec.random) {
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      const CampaignAxis& axis = spec.axes[a];
      const double u = emulator::UniformDouble(rng);
      chosen[a] = axis.is_range
                      ? RandomRangeValue(axis, u)
                      : axis.values[std::min(axis.values.size() - 1, static_cast<std::size_t>(u * axis.values.size()))];
    }
  }
  return chosen;
}

// A run with the given axis values, without the net that catches yaml-cpp's own exceptions. A probe
// (index < 0) is no run of the campaign: it puts axis values together to check them.
static CampaignRun MaterializeValues(const CampaignSpec& spec, std::int64_t index,
                                     const std::vector<std::string>& chosen) {
  CampaignRun run;
  run.index = index;
  run.profile = spec.profile;
  run.controller = spec.controller;
  run.disturbance = spec.disturbance;
  run.overrides = spec.overrides;
  YAML::Node scenario = YAML::Load(spec.scenario_yaml);
  if (!scenario.IsMap()) scenario = YAML::Node(YAML::NodeType::Map);
  const std::string where = spec.origin + (index >= 0 ? ": run " + std::to_string(index) : ": the axes' bounds");
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    const std::string& path = spec.axes[a].path;
    const std::string& value = chosen[a];
    run.values.emplace_back(path, value);
    if (path == "controller") {
      if (value != "ftsmc" && value != "smc")
        throw emulator::ConfigError(where + ": controller = '" + value + "' is not one of: ftsmc, smc");
      run.controller = value;
    } else if (path == "profile") {
      run.profile = value;
    } else if (path == "disturbance") {
      if (value != "on" && value != "off" && value != "true" && value != "false") {
        throw emulator::ConfigError(where + ": disturbance = '" + value + "' is not one of: on, off");
      }
      run.disturbance = value == "on" || value == "true";
    } else if (path == "seed") {
      scenario["seed"] = value;
    } else if (path.rfind("set.", 0) == 0) {
      run.overrides.push_back(path.substr(4) + "=" + value);
    } else {
      const auto close = path.find("].");
      std::size_t fault = 0;
      const std::string number = path.substr(7, close - 7);
      const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), fault);
      const YAML::Node list = scenario["faults"];
      if (ec != std::errc() || end != number.data() + number.size() || !list.IsSequence() || fault >= list.size()) {
        throw emulator::ConfigError(where + ": axis '" + path + "': the scenario has no fault " + number);
      }
      YAML::Node target = list[fault];
      target[path.substr(close + 2)] = value;
    }
  }
  YAML::Emitter out;
  out << scenario;
  run.scenario_yaml = out.c_str();
  run.scenario = ParseFaultScenario(run.scenario_yaml, where + " (" + DescribeValues(run) + ")");
  run.seed = run.scenario.seed;
  if (spec.check_overrides) {
    try {
      spec.check_overrides(std::vector<std::string>(
          run.overrides.begin() + static_cast<std::ptrdiff_t>(spec.overrides.size()), run.overrides.end()));
    } catch (const emulator::ConfigError& e) {
      throw emulator::ConfigError(where + " (" + DescribeValues(run) + "): " + e.what());
    }
  }
  return run;
}

std::string DescribeValues(const CampaignRun& run) {
  std::string text;
  for (const auto& [path, value] : run.values) text += (text.empty() ? "" : ", ") + path + "=" + value;
  return text;
}

CampaignRun MaterializeRun(const CampaignSpec& spec, std::int64_t index) {
  try {
    return MaterializeValues(spec, index, ValuesOfRun(spec, index));
  } catch (const YAML::Exception& e) {
    throw emulator::ConfigError(spec.origin + ": run " + std::to_string(index) + ": " + e.what());
  }
}

std::vector<CampaignRun> ProbeRuns(const CampaignSpec& spec) {
  std::vector<CampaignRun> probes;
  try {
    probes.push_back(MaterializeRun(spec, 0));
    if (!spec.random) {
      // Each value of each axis, the others at their first: run v * stride of the mixed radix.
      std::int64_t stride = 1;
      for (std::size_t a = spec.axes.size(); a-- > 0;) {
        const auto size = static_cast<std::int64_t>(AxisSize(spec.axes[a]));
        for (std::int64_t v = 1; v < size; ++v) probes.push_back(MaterializeRun(spec, v * stride));
        stride *= size;
      }
      return probes;
    }
    // Random: each end of each range and each listed value, the other axes as in run 0.
    const std::vector<std::string> first = ValuesOfRun(spec, 0);
    for (std::size_t a = 0; a < spec.axes.size(); ++a) {
      const CampaignAxis& axis = spec.axes[a];
      std::vector<std::string> values = axis.values;
      if (axis.is_range) values = {RangeValueText(axis, axis.lo), RangeValueText(axis, axis.hi)};
      for (const std::string& value : values) {
        std::vector<std::string> chosen = first;
        chosen[a] = value;
        probes.push_back(MaterializeValues(spec, -1, chosen));
      }
    }
  } catch (const YAML::Exception& e) {
    throw emulator::ConfigError(spec.origin + ": " + e.what());
  }
  return probes;
}

Shard ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  const auto parse = [&](std::string_view part, std::int64_t& out) {
    const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), out);
    return ec == std::errc() && end == part.data() + part.size() && !part.empty();
  };
  if (slash == std::string::npos || !parse(std::string_view(text).substr(0, slash), s.index) ||
      !parse(std::string_view(text).substr(slash + 1), s.count) || s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw emulator::ConfigError("--shard '" + text + "' expects I/N with 0 <= I < N (the I-th of N slices, from 0)");
  }
  return s;
}

}  // namespace hehpa::fault_injection
