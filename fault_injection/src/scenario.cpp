// SPDX-License-Identifier: Apache-2.0
#include "hehpa/fault_injection/scenario.h"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <optional>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "yaml_reader.h"

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/emulator/parameters.h"

namespace hehpa::fault_injection {
namespace {

constexpr double kNoValueForRequired() { return detail::kRequired(); }

template <class E>
struct Names;
template <>
struct Names<Shape> {
  static constexpr std::pair<Shape, std::string_view> kNames[] = {
      {Shape::kStep, "step"},    {Shape::kRamp, "ramp"},          {Shape::kTrapezoid, "trapezoid"},
      {Shape::kPulse, "pulse"},  {Shape::kHalfSine, "half_sine"}, {Shape::kTrain, "train"},
      {Shape::kRandom, "random"}};
};
template <>
struct Names<SensorFaultMode> {
  static constexpr std::pair<SensorFaultMode, std::string_view> kNames[] = {
      {SensorFaultMode::kBias, "bias"},      {SensorFaultMode::kDrift, "drift"}, {SensorFaultMode::kScale, "scale"},
      {SensorFaultMode::kStuck, "stuck"},    {SensorFaultMode::kNoise, "noise"}, {SensorFaultMode::kSpikes, "spikes"},
      {SensorFaultMode::kDropout, "dropout"}};
};
template <>
struct Names<BusMessage> {
  static constexpr std::pair<BusMessage, std::string_view> kNames[] = {{BusMessage::kSensors, "sensors"},
                                                                       {BusMessage::kStatus, "status"},
                                                                       {BusMessage::kCommand, "command"},
                                                                       {BusMessage::kAll, "all"}};
};
template <>
struct Names<BusFaultMode> {
  static constexpr std::pair<BusFaultMode, std::string_view> kNames[] = {
      {BusFaultMode::kDrop, "drop"},           {BusFaultMode::kDelay, "delay"},
      {BusFaultMode::kDuplicate, "duplicate"}, {BusFaultMode::kReorder, "reorder"},
      {BusFaultMode::kCorrupt, "corrupt"},     {BusFaultMode::kErrorFrames, "error_frames"},
      {BusFaultMode::kBusOff, "bus_off"}};
};

template <class E>
std::string_view NameOf(E value) {
  for (const auto& [e, name] : Names<E>::kNames) {
    if (e == value) return name;
  }
  return "?";
}

// Units a scenario may write, by the SI unit they measure, with their factor to it.
const std::map<std::string, std::pair<std::string, double>>& UnitTable() {
  static const std::map<std::string, std::pair<std::string, double>> table = {
      {"s", {"s", 1}},         {"ms", {"s", 1e-3}},     {"us", {"s", 1e-6}},       {"N", {"N", 1}},
      {"kN", {"N", 1e3}},      {"Pa", {"Pa", 1}},       {"kPa", {"Pa", 1e3}},      {"MPa", {"Pa", 1e6}},
      {"bar", {"Pa", 1e5}},    {"m", {"m", 1}},         {"mm", {"m", 1e-3}},       {"um", {"m", 1e-6}},
      {"m/s", {"m/s", 1}},     {"mm/s", {"m/s", 1e-3}}, {"m/s^2", {"m/s^2", 1}},   {"g", {"m/s^2", 9.80665}},
      {"m/s^3", {"m/s^3", 1}}, {"Pa s", {"Pa s", 1}},   {"mPa s", {"Pa s", 1e-3}}, {"cP", {"Pa s", 1e-3}},
      {"m^3", {"m^3", 1}},     {"cm^3", {"m^3", 1e-6}}, {"Hz", {"Hz", 1}},         {"kHz", {"Hz", 1e3}},
      {"degC", {"degC", 1}},   {"K", {"K", 1}},         {"-", {"-", 1}},
  };
  return table;
}

using detail::MapReader;
using detail::Trim;

template <class E>
E Choice(MapReader& r, const std::string& key, std::optional<E> fallback, std::initializer_list<E> allowed) {
  if (!r.Has(key)) {
    if (!fallback) r.Fail("'" + key + "' is required");
    return *fallback;
  }
  const std::string text = r.Scalar(key);
  std::string list;
  for (E e : allowed) {
    if (text == NameOf(e)) return e;
    list += (list.empty() ? "" : ", ") + std::string(NameOf(e));
  }
  r.FailKey(key, "'" + key + "' = '" + text + "' is not one of: " + list);
}

Shape ReadShape(MapReader& r, std::optional<Shape> fallback, std::initializer_list<Shape> allowed) {
  return Choice<Shape>(r, "shape", fallback, allowed);
}

double ReadRamp(MapReader& r, Shape shape, const Fault& f) {
  if (shape != Shape::kRamp) {
    if (r.Has("ramp")) r.FailKey("ramp", "'ramp' applies to shape ramp only");
    return 0;
  }
  const double ramp = r.Quantity("ramp", "s", f.end_s - f.start_s, 0, 1e6, /*lo_open=*/true);
  if (!std::isfinite(ramp)) r.Fail("shape ramp needs 'ramp' (its length) or an end");
  return ramp;
}

DisturbanceFault ReadDisturbance(MapReader& r, const Fault& f) {
  DisturbanceFault d;
  d.shape =
      ReadShape(r, Shape::kTrapezoid,
                {Shape::kTrapezoid, Shape::kPulse, Shape::kHalfSine, Shape::kTrain, Shape::kRandom, Shape::kStep});
  d.amplitude_N = r.Quantity("amplitude", "N", kNoValueForRequired(), -1e6, 1e6);
  const bool windowed = d.shape != Shape::kStep;
  if (windowed && !std::isfinite(f.end_s))
    r.Fail("shape " + std::string(NameOf(d.shape)) + " needs 'duration' or 'end'");
  const double window = f.end_s - f.start_s;
  if (d.shape == Shape::kTrapezoid || d.shape == Shape::kTrain || d.shape == Shape::kRandom) {
    d.rise_s = r.Quantity("rise", "s", 0, 0, 1e6);
  }
  if (d.shape == Shape::kTrain || d.shape == Shape::kRandom) {
    d.width_s = r.Quantity("width", "s", kNoValueForRequired(), 0, 1e6, true);
    if (d.width_s > window)
      r.FailKey("width", "'width' = " + emulator::FormatNumber(d.width_s) + " s is longer than the window");
  }
  if (d.shape == Shape::kTrain) {
    d.period_s = r.Quantity("period", "s", kNoValueForRequired(), 0, 1e6, true);
    if (d.period_s < d.width_s) r.FailKey("period", "'period' must not be shorter than 'width'");
  }
  if (d.shape == Shape::kRandom) {
    d.count = static_cast<int>(r.Integer(std::string(kIntegerFaultKeys[0]), 1, 1, 10000));
    d.amplitude_min_N = r.Quantity("amplitude_min", "N", 0, -1e6, 1e6);
  }
  const double edge_room = d.shape == Shape::kTrapezoid ? window : d.width_s;
  if (2 * d.rise_s > edge_room + 1e-15)
    r.FailKey("rise", "'rise' = " + emulator::FormatNumber(d.rise_s) + " s: two edges do not fit the pulse");
  return d;
}

ParameterFault ReadParameter(MapReader& r, const Fault& f) {
  ParameterFault p;
  p.key = r.Scalar("key");
  if (p.key.rfind("plant.", 0) != 0 && p.key.find('.') != std::string::npos) {
    r.FailKey("key", "'key' = '" + p.key + "': only plant parameters can be faulted");
  }
  if (p.key.rfind("plant.", 0) == 0) p.key = p.key.substr(6);
  emulator::PlantParameters probe = emulator::ReferencePlantParameters();
  try {
    emulator::RealPlantParameter(probe, "plant." + p.key, "'key'");
  } catch (const emulator::ConfigError& e) {
    r.FailKey("key", e.what());
  }
  p.shape = ReadShape(r, Shape::kStep, {Shape::kStep, Shape::kRamp});
  p.ramp_s = ReadRamp(r, p.shape, f);
  const bool has_value = r.Has("value"), has_factor = r.Has("factor");
  if (has_value == has_factor) r.Fail("give exactly one of 'value' and 'factor'");
  if (has_factor) {
    p.relative = true;
    p.value = r.Quantity("factor", "-", 1, 0, 1e6);
  } else {
    const emulator::ParameterInfo* info = emulator::PlantSection().Find(p.key);
    const std::string unit = info != nullptr ? info->unit : "-";
    const std::string text = r.Scalar("value");
    try {
      p.value = ParseQuantity(text, UnitTable().contains(unit) ? unit : "-", "'value'");
      r.Record("value", p.value, unit);
      emulator::SetRealPlantParameter(probe, "plant." + p.key, p.value, "'value'");  // within the parameter's own range
    } catch (const emulator::ConfigError& e) {
      r.FailKey("value", e.what());
    }
  }
  return p;
}

ViscosityFault ReadViscosity(MapReader& r, const Fault& f) {
  ViscosityFault v;
  v.shape = ReadShape(r, Shape::kRamp, {Shape::kStep, Shape::kRamp});
  v.ramp_s = ReadRamp(r, v.shape, f);
  const bool by_value = r.Has("mu_visc"), by_temperature = r.Has("temperature_to");
  if (by_value == by_temperature) r.Fail("give exactly one of 'mu_visc' (the target) and 'temperature_to'");
  if (by_value) {
    v.mu_visc = r.Quantity("mu_visc", "Pa s", 0, 0, 10, true);
  } else {
    v.by_temperature = true;
    v.temperature_to_C = r.Quantity("temperature_to", "degC", 0, -40, 150);
    v.temperature_from_C = r.Quantity("temperature_from", "degC", 40, -40, 150);
    v.reference_temperature_C = r.Quantity("reference_temperature", "degC", 40, -40, 150);
    v.andrade_B_K = r.Quantity("andrade_B", "K", 3466, 0, 1e5, true);
  }
  return v;
}

PadWearFault ReadPadWear(MapReader& r, const Fault& f) {
  PadWearFault w;
  w.shape = ReadShape(r, Shape::kRamp, {Shape::kStep, Shape::kRamp});
  w.ramp_s = ReadRamp(r, w.shape, f);
  w.mu_d = r.Quantity("mu_d", "-", kNoValueForRequired(), 0, 2);
  w.volume_factor = r.Quantity("volume_factor", "-", 1, 1, 10);
  return w;
}

// The unit of a signal's rate of change: "Pa/s", "m/s", "m/s^2", "m/s^3".
std::string DriftUnit(const std::string& unit) {
  if (unit == "m") return "m/s";
  if (unit == "m/s") return "m/s^2";
  if (unit == "m/s^2") return "m/s^3";
  return unit + "/s";
}

SensorFault ReadSensor(MapReader& r) {
  SensorFault s;
  const std::string signal = r.Scalar("signal");
  std::string list;
  s.channel = -1;
  for (std::size_t i = 0; i < emulator::kSensorChannelCount; ++i) {
    if (signal == emulator::kSensorChannels[i].name) s.channel = static_cast<int>(i);
    list += (list.empty() ? "" : ", ") + std::string(emulator::kSensorChannels[i].name);
  }
  if (s.channel < 0) r.FailKey("signal", "'signal' = '" + signal + "' is not one of: " + list);
  const std::string unit = emulator::kSensorChannels[static_cast<std::size_t>(s.channel)].unit;
  s.mode = Choice<SensorFaultMode>(
      r, "mode", std::nullopt,
      {SensorFaultMode::kBias, SensorFaultMode::kDrift, SensorFaultMode::kScale, SensorFaultMode::kStuck,
       SensorFaultMode::kNoise, SensorFaultMode::kSpikes, SensorFaultMode::kDropout});
  constexpr double kBig = 1e12;
  switch (s.mode) {
    case SensorFaultMode::kBias: s.value = r.Quantity("value", unit, kNoValueForRequired(), -kBig, kBig); break;
    case SensorFaultMode::kDrift:
      s.rate = r.Quantity("rate", DriftUnit(unit), kNoValueForRequired(), -kBig, kBig);
      break;
    case SensorFaultMode::kScale: s.factor = r.Quantity("factor", "-", kNoValueForRequired(), -1e3, 1e3); break;
    case SensorFaultMode::kStuck:
      s.value = r.Quantity("value", unit, std::numeric_limits<double>::infinity(), -kBig, kBig);
      if (std::isinf(s.value)) s.value = std::numeric_limits<double>::quiet_NaN();
      break;
    case SensorFaultMode::kNoise: s.sigma = r.Quantity("sigma", unit, kNoValueForRequired(), 0, kBig, true); break;
    case SensorFaultMode::kSpikes:
      s.amplitude = r.Quantity("amplitude", unit, kNoValueForRequired(), 0, kBig, true);
      s.probability = r.Quantity("probability", "-", kNoValueForRequired(), 0, 1, true);
      break;
    case SensorFaultMode::kDropout: break;
  }
  return s;
}

BusFault ReadBus(MapReader& r) {
  BusFault b;
  b.message = Choice<BusMessage>(r, "message", BusMessage::kAll,
                                 {BusMessage::kSensors, BusMessage::kStatus, BusMessage::kCommand, BusMessage::kAll});
  b.mode =
      Choice<BusFaultMode>(r, "mode", std::nullopt,
                           {BusFaultMode::kDrop, BusFaultMode::kDelay, BusFaultMode::kDuplicate, BusFaultMode::kReorder,
                            BusFaultMode::kCorrupt, BusFaultMode::kErrorFrames, BusFaultMode::kBusOff});
  switch (b.mode) {
    case BusFaultMode::kDrop:
      b.probability = r.Quantity("probability", "-", 1, 0, 1, true);
      b.burst = static_cast<int>(r.Integer(std::string(kIntegerFaultKeys[1]), 1, 1, 1000000));
      break;
    case BusFaultMode::kDuplicate:
    case BusFaultMode::kReorder:
    case BusFaultMode::kCorrupt: b.probability = r.Quantity("probability", "-", 1, 0, 1, true); break;
    case BusFaultMode::kDelay:
      b.delay_s = r.Quantity("delay", "s", 0, 0, 10);
      b.jitter_s = r.Quantity("jitter", "s", 0, 0, 10);
      if (b.delay_s == 0 && b.jitter_s == 0) r.Fail("mode delay needs 'delay' or 'jitter'");
      break;
    case BusFaultMode::kErrorFrames: b.rate_hz = r.Quantity("rate", "Hz", kNoValueForRequired(), 0, 1e5, true); break;
    case BusFaultMode::kBusOff: break;
  }
  return b;
}

}  // namespace

std::string Fault::Kind() const {
  static constexpr const char* kKinds[] = {"disturbance", "parameter", "viscosity", "pad_wear", "sensor", "bus"};
  return kKinds[what.index()];
}

bool FaultScenario::HasBusFaults() const {
  for (const Fault& f : faults) {
    if (std::holds_alternative<BusFault>(f.what)) return true;
  }
  return false;
}

void CheckAcceptanceFitsRun(const AcceptanceCriteria& criteria, double duration_s, const std::string& origin) {
  if (criteria.settle_after_s >= duration_s) {
    throw emulator::ConfigError(
        origin + ": acceptance 'settle_after' = " + emulator::FormatNumber(criteria.settle_after_s) +
        " s is not before the run's end at " + emulator::FormatNumber(duration_s) + " s: nothing would be judged");
  }
}

void CheckScenarioFitsRun(const FaultScenario& scenario, double duration_s, bool controller_on_bus) {
  for (const Fault& f : scenario.faults) {
    const std::string where = scenario.origin + ": " + f.name;
    if (f.bus_trigger && !controller_on_bus) {
      throw emulator::ConfigError(where +
                                  ": 'trigger: bus' waits for a FaultCommand from a controller on the bus, "
                                  "or from a live client (sim --mode realtime --live), and this run has "
                                  "neither: the fault could never act");
    }
    if (!f.bus_trigger && f.start_s >= duration_s) {
      throw emulator::ConfigError(where + ": 'start' = " + emulator::FormatNumber(f.start_s) +
                                  " s is not before the run's end at " + emulator::FormatNumber(duration_s) +
                                  " s: the fault could never act");
    }
  }
  if (scenario.acceptance) CheckAcceptanceFitsRun(*scenario.acceptance, duration_s, scenario.origin);
}

double ParseQuantity(const std::string& raw, const std::string& si_unit, const std::string& where) {
  const std::string text = Trim(raw);
  if (text == "nan" || text == "NaN" || text == ".nan" || text == ".NaN" || text == "inf" || text == ".inf" ||
      text == "-.inf") {
    throw emulator::ConfigError(where + " = " + text + " is not finite");
  }
  std::size_t split = 0;
  while (split < text.size() && !std::isspace(static_cast<unsigned char>(text[split]))) ++split;
  const auto number = emulator::ParseNumber(std::string_view(text).substr(0, split));
  if (!number) throw emulator::ConfigError(where + " expects a number with an optional unit, got '" + text + "'");
  if (!std::isfinite(*number)) throw emulator::ConfigError(where + " = " + text + " is not finite");
  std::string unit = Trim(text.substr(split));
  if (unit.empty()) return *number;
  const auto& table = UnitTable();
  auto it = table.find(unit);
  if (it == table.end() || it->second.first != si_unit) {
    // "bar/s": a rate of a tabled unit.
    const bool rate = unit.size() > 2 && unit.compare(unit.size() - 2, 2, "/s") == 0;
    it = rate ? table.find(unit.substr(0, unit.size() - 2)) : table.end();
    if (it == table.end() || it->second.first + "/s" != si_unit) {
      throw emulator::ConfigError(where + " = '" + text + "': unit '" + unit + "' does not measure " +
                                  (si_unit == "-" ? std::string("a plain number") : si_unit));
    }
  }
  const double value = *number * it->second.second;
  if (!std::isfinite(value)) throw emulator::ConfigError(where + " = " + text + " is not finite");
  return value;
}

// ParseFaultScenario without the net that catches yaml-cpp's own exceptions.
static FaultScenario ParseScenarioDocument(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = detail::LoadStrictYaml(yaml_text, origin);
  FaultScenario scenario;
  scenario.origin = origin;
  if (!root || root.IsNull()) throw emulator::ConfigError(origin + ": empty scenario (expects 'seed' and 'faults')");
  MapReader top(root, origin);
  scenario.seed = static_cast<std::uint64_t>(top.Integer("seed", 1, 0, std::numeric_limits<long long>::max()));
  if (top.Has("faults")) {
    const YAML::Node list = root["faults"];
    if (!list.IsSequence() && !list.IsNull()) top.Fail("'faults' expects a list");
    if (list.IsSequence() && list.size() > kMaxFaults) {
      top.Fail("'faults' has " + std::to_string(list.size()) + " faults; at most " + std::to_string(kMaxFaults) +
               " per scenario (the trace's faults column has a bit for each)");
    }
    for (std::size_t i = 0; list.IsSequence() && i < list.size(); ++i) {
      const YAML::Node node = list[i];
      std::string where = origin + ": faults[" + std::to_string(i) + "]";
      MapReader r(node, where);
      Fault f;
      f.name = r.Has("name") ? r.Scalar("name") : "faults[" + std::to_string(i) + "]";
      const std::string kind = r.Scalar("kind");
      where += " (" + kind + ")";
      MapReader reader(node, where);
      reader.RecordInto(&f.numbers);
      reader.Has("name");
      reader.Has("kind");
      f.bus_trigger = reader.Choice("trigger", "time", {"time", "bus"}) == "bus";
      if (f.bus_trigger && (reader.Has("start") || reader.Has("end"))) {
        reader.Fail(
            "a fault with trigger: bus starts when its FaultCommand arrives: give 'duration' (or nothing), "
            "not 'start' or 'end'");
      }
      f.start_s = reader.Quantity("start", "s", 0, 0, 1e6);
      const bool has_end = reader.Has("end"), has_duration = reader.Has("duration");
      if (has_end && has_duration) reader.Fail("give 'end' or 'duration', not both");
      if (has_end) f.end_s = reader.Quantity("end", "s", 0, f.start_s, 1e6, true);
      if (has_duration) f.end_s = f.start_s + reader.Quantity("duration", "s", 0, 0, 1e6, true);
      if (f.end_s <= f.start_s) reader.Fail("the fault ends before it starts");
      if (kind == "disturbance") {
        f.what = ReadDisturbance(reader, f);
      } else if (kind == "parameter") {
        f.what = ReadParameter(reader, f);
      } else if (kind == "viscosity") {
        f.what = ReadViscosity(reader, f);
      } else if (kind == "pad_wear") {
        f.what = ReadPadWear(reader, f);
      } else if (kind == "sensor") {
        f.what = ReadSensor(reader);
      } else if (kind == "bus") {
        f.what = ReadBus(reader);
      } else {
        r.FailKey("kind",
                  "'kind' = '" + kind + "' is not one of: disturbance, parameter, viscosity, pad_wear, sensor, bus");
      }
      reader.RejectUnknownKeys();
      for (const Fault& earlier : scenario.faults) {
        if (earlier.name == f.name)
          reader.FailKey("name", "'name' = '" + f.name + "' is the name of an earlier fault too");
      }
      scenario.faults.push_back(std::move(f));
    }
  }
  if (top.Has("acceptance"))
    scenario.acceptance = detail::ReadAcceptanceCriteria(root["acceptance"], origin + ": acceptance");
  top.RejectUnknownKeys();
  return scenario;
}

FaultScenario ParseFaultScenario(const std::string& yaml_text, const std::string& origin) {
  try {
    return ParseScenarioDocument(yaml_text, origin);
  } catch (const YAML::Exception& e) {
    throw emulator::ConfigError(origin + ": " + e.what());  // a node of an unexpected kind the checks missed
  }
}

FaultScenario LoadFaultScenario(const std::string& path) {
  return ParseFaultScenario(emulator::ReadInputFile(path, "scenario file"), "scenario '" + path + "'");
}

std::string_view ToString(Shape shape) { return NameOf(shape); }
std::string_view ToString(SensorFaultMode mode) { return NameOf(mode); }
std::string_view ToString(BusMessage message) { return NameOf(message); }
std::string_view ToString(BusFaultMode mode) { return NameOf(mode); }

}  // namespace hehpa::fault_injection
