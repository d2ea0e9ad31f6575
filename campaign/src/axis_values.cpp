// SPDX-License-Identifier: Apache-2.0
#include "axis_values.h"

#include <charconv>

#include "hehpa/emulator/number_format.h"
#include "hehpa/hil/parameter_set.h"

namespace hehpa::campaign {

AxisResult AxisValueOf(const fault_injection::CampaignRun& run, std::size_t axis) {
  const auto& [path, text] = run.values.at(axis);
  if (path == "seed") return {run.seed, "-", true};
  if (path.rfind("set.", 0) == 0) {
    const emulator::ParameterInfo* info = hil::FindParameter(path.substr(4));
    const bool numeric = info != nullptr && (info->kind == emulator::ParameterInfo::Kind::kReal ||
                                             info->kind == emulator::ParameterInfo::Kind::kInteger);
    if (const auto x = emulator::ParseNumber(text); numeric && x)
      return {*x, info->unit.empty() ? "-" : info->unit, true};
  } else if (path.rfind("faults[", 0) == 0) {
    // The spec's loader has checked the path: "faults[I].KEY" with fault I in the scenario.
    const auto close = path.find("].");
    std::size_t fault = 0;
    if (close != std::string::npos) std::from_chars(path.data() + 7, path.data() + close, fault);
    if (close != std::string::npos && fault < run.scenario.faults.size()) {
      const auto& numbers = run.scenario.faults[fault].numbers;
      if (const auto it = numbers.find(path.substr(close + 2)); it != numbers.end()) {
        return {it->second.si, it->second.unit, true};
      }
    }
  }
  return {text, "", false};
}

nlohmann::ordered_json AxesJson(const fault_injection::CampaignSpec& spec) {
  nlohmann::ordered_json axes = nlohmann::ordered_json::array();
  if (spec.axes.empty()) return axes;
  const fault_injection::CampaignRun first = fault_injection::MaterializeRun(spec, 0);
  for (std::size_t a = 0; a < spec.axes.size(); ++a) {
    const fault_injection::CampaignAxis& axis = spec.axes[a];
    const AxisResult value = AxisValueOf(first, a);
    nlohmann::ordered_json entry = {{"path", axis.path}, {"kind", value.number ? "number" : "category"}};
    if (value.number) entry["unit"] = value.unit;
    if (axis.is_range) {
      const std::string unit = axis.unit.empty() ? "" : " " + axis.unit;
      entry["range_text"] = {emulator::FormatNumber(axis.lo) + unit, emulator::FormatNumber(axis.hi) + unit};
      if (axis.steps > 0) entry["steps"] = axis.steps;
    } else {
      entry["values_text"] = axis.values;
    }
    axes.push_back(std::move(entry));
  }
  return axes;
}

}  // namespace hehpa::campaign
