// SPDX-License-Identifier: Apache-2.0
#pragma once
// A campaign's axis values as its results give them: a number in SI where the axis sets a number
// (the scenario's own reading of "500 N" or "20 ms", a parameter in its schema's unit, the seed),
// the text where it names a thing (a controller, a profile, a sensor mode). campaign.json describes
// the axes (path, kind, SI unit), so results.jsonl holds plain numbers that pandas reads as such.

#include <cstddef>
#include <string>

#include <nlohmann/json.hpp>

#include "hehpa/fault_injection/campaign_spec.h"

namespace hehpa::campaign {

struct AxisResult {
  nlohmann::ordered_json value;  ///< a number in SI (the seed as an integer), or the text
  std::string unit;              ///< the SI unit of a number ("-": a plain number); empty for text
  bool number = false;
};

/// Axis `axis` of `run`.
AxisResult AxisValueOf(const fault_injection::CampaignRun& run, std::size_t axis);

/// campaign.json's "axes": [{path, kind: "number" | "category", unit (numbers), values | range}], the
/// kind and unit as the spec's run 0 gives them.
nlohmann::ordered_json AxesJson(const fault_injection::CampaignSpec& spec);

}  // namespace hehpa::campaign
