// SPDX-License-Identifier: Apache-2.0
#pragma once
// Reading YAML maps key by key with the checks scenario and campaign files share: every key known,
// every value of the right type, unit and range, errors naming the file, the item, the line, the key
// and the value.

#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/input_file.h"
#include "hehpa/emulator/number_format.h"
#include "hehpa/fault_injection/scenario.h"

namespace hehpa::fault_injection::detail {

// A map's keys, each once, in every map of the tree (yaml-cpp keeps the first of two silently). A node
// reached again through an alias is looked at once (aliases of aliases would otherwise make the walk
// exponential in the file's size), and nesting deeper than any scenario or campaign needs is refused.
inline void CheckNoDuplicateKeys(const YAML::Node& node, const std::string& origin, std::set<int>& visited,
                                 int depth = 0) {
  if (!node.IsMap() && !node.IsSequence()) return;
  if (visited.size() > 100'000) throw emulator::ConfigError(origin + ": more than 100000 maps and lists");
  if (depth > 64) {
    throw emulator::ConfigError(origin + " (line " + std::to_string(node.Mark().line + 1) +
                                "): nested deeper than 64 levels");
  }
  // Identity by source position; a node without one (pos -1) still counts against the bound above.
  if (!visited.insert(node.Mark().pos >= 0 ? node.Mark().pos : -1 - static_cast<int>(visited.size())).second) return;
  if (node.IsSequence()) {
    for (const YAML::Node& item : node) CheckNoDuplicateKeys(item, origin, visited, depth + 1);
    return;
  }
  std::set<std::string> seen;
  for (const auto& entry : node) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
    if (!seen.insert(key).second) {
      throw emulator::ConfigError(origin + " (line " + std::to_string(entry.first.Mark().line + 1) + "): key '" + key +
                                  "' appears twice in one map");
    }
    CheckNoDuplicateKeys(entry.second, origin, visited, depth + 1);
  }
}

// The one document of a scenario or campaign file: a second one (after `---`) is refused, not
// ignored, and so is a key given twice in a map. Throws ConfigError naming the file and the line.
inline YAML::Node LoadStrictYaml(const std::string& text, const std::string& origin) {
  // A second document starts at a `---` line after content. Found in the text: yaml-cpp's LoadAll
  // can loop forever on malformed input (the scenario fuzzer found one), its Load reads only the first.
  emulator::CheckUtf8Text(text, origin);
  bool content = false;
  std::size_t line_number = 0;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string_view line(text.data() + start, end - start);
    ++line_number;
    const bool separator = line.substr(0, 3) == "---" && (line.size() == 3 || line[3] == ' ' || line[3] == '\r');
    if (separator && content) {
      throw emulator::ConfigError(origin + " (line " + std::to_string(line_number) +
                                  "): a second YAML document; a file holds one");
    }
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (!separator && first != std::string_view::npos && line[first] != '#') content = true;
    start = end + 1;
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw emulator::ConfigError(origin + ": not valid YAML: " + e.what());
  }
  std::set<int> visited;
  CheckNoDuplicateKeys(root, origin, visited);
  return root;
}

// The fallback of a required key.
constexpr double kRequired() { return std::numeric_limits<double>::quiet_NaN(); }

inline std::string Trim(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(s.begin());
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

// Reads the keys of one YAML map, remembering which were read so the rest can be named as unknown.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string where) : node_(node), where_(std::move(where)) {
    if (!node_.IsMap()) Fail("expects a map of keys");
  }
  [[noreturn]] void Fail(const std::string& message) const {
    throw emulator::ConfigError(where_ + LineOf(node_) + ": " + message);
  }
  // As Fail, at the line of the key's value where it is given (a block map's keys have lines of their own).
  [[noreturn]] void FailKey(const std::string& key, const std::string& message) const {
    const YAML::Node value = node_[key];
    const std::string line = value.IsDefined() ? LineOf(value) : std::string();
    throw emulator::ConfigError(where_ + (line.empty() ? LineOf(node_) : line) + ": " + message);
  }
  // " (line N)" of a node, or "" where yaml-cpp has none (a node built in memory).
  static std::string LineOf(const YAML::Node& node) {
    const auto mark = node.Mark();
    return mark.line >= 0 ? " (line " + std::to_string(mark.line + 1) + ")" : "";
  }
  bool Has(const std::string& key) {
    known_.insert(key);
    return static_cast<bool>(node_[key]);
  }
  std::string Scalar(const std::string& key) {
    const YAML::Node value = node_[key];
    known_.insert(key);
    if (!value.IsDefined()) Fail("'" + key + "' is required");
    if (!value.IsScalar()) FailKey(key, "'" + key + "' expects a value, got " + (value.IsMap() ? "a map" : "a list"));
    return value.Scalar();
  }
  // A quantity in `unit`, in [lo, hi] (open ends where asked); `fallback` if absent (NaN: required).
  double Quantity(const std::string& key, const std::string& unit, double fallback, double lo, double hi,
                  bool lo_open = false) {
    if (!Has(key)) {
      if (std::isnan(fallback)) Fail("'" + key + "' is required");
      return fallback;
    }
    const std::string text = Scalar(key);
    const double value = ParseQuantity(text, unit, where_ + LineOf(node_[key]) + ": '" + key + "'");
    if (!(lo_open ? value > lo : value >= lo) || !(value <= hi)) {
      FailKey(key, "'" + key + "' = " + text + " is out of range " + (lo_open ? "(" : "[") +
                       emulator::FormatNumber(lo) + ", " + emulator::FormatNumber(hi) + "]" +
                       (unit == "-" ? "" : " " + unit));
    }
    if (read_ != nullptr) (*read_)[key] = {value, unit};
    return value;
  }
  long long Integer(const std::string& key, long long fallback, long long lo, long long hi) {
    if (!Has(key)) return fallback;
    const std::string text = Scalar(key);
    long long value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    const bool integer = end == text.data() + text.size() && !text.empty();
    if ((ec != std::errc() && ec != std::errc::result_out_of_range) || !integer) {
      FailKey(key, "'" + key + "' expects an integer, got '" + text + "'");
    }
    if (ec == std::errc::result_out_of_range || value < lo || value > hi) {
      FailKey(key,
              "'" + key + "' = " + text + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return value;
  }
  /// Records every number read from now on (Quantity, Integer, Record) in `read`, by key.
  void RecordInto(std::map<std::string, ReadQuantity>* read) { read_ = read; }
  void Record(const std::string& key, double si, const std::string& unit) {
    if (read_ != nullptr) (*read_)[key] = {si, unit};
  }
  const YAML::Node& node() const { return node_; }
  const std::string& where() const { return where_; }
  /// A sub-node that is read by other means; marked as known.
  YAML::Node Child(const std::string& key) {
    known_.insert(key);
    return node_[key];
  }
  std::string Choice(const std::string& key, const std::string& fallback, std::initializer_list<const char*> allowed) {
    if (!Has(key)) return fallback;
    std::string text = Scalar(key);  // not const: returned by move
    std::string list;
    for (const char* a : allowed) {
      if (text == a) return text;
      list += (list.empty() ? "" : ", ") + std::string(a);
    }
    FailKey(key, "'" + key + "' = '" + text + "' is not one of: " + list);
  }
  bool Boolean(const std::string& key, bool fallback) {
    if (!Has(key)) return fallback;
    const std::string text = Scalar(key);
    if (text == "true" || text == "on" || text == "yes") return true;
    if (text == "false" || text == "off" || text == "no") return false;
    FailKey(key, "'" + key + "' expects true or false, got '" + text + "'");
  }
  void RejectUnknownKeys() const {
    for (const auto& entry : node_) {
      const std::string key = entry.first.Scalar();
      if (!known_.contains(key)) FailKey(key, "unknown key '" + key + "'");
    }
  }

 private:
  const YAML::Node node_;  // a handle: copies share the document
  std::string where_;
  std::set<std::string> known_;
  std::map<std::string, ReadQuantity>* read_ = nullptr;
};

/// The `acceptance` map of a scenario or a campaign spec.
inline AcceptanceCriteria ReadAcceptanceCriteria(const YAML::Node& node, const std::string& where) {
  MapReader a(node, where);
  AcceptanceCriteria c;
  c.settle_after_s = a.Quantity("settle_after", "s", 0.02, 0, 1e5);
  const auto optional = [&](const char* key, const char* unit, double lo, double hi) -> std::optional<double> {
    if (!a.Has(key)) return std::nullopt;
    return a.Quantity(key, unit, 0, lo, hi);
  };
  c.a_error_max = optional("a_error_max", "m/s^2", 0, 1e6);
  c.a_error_rms_max = optional("a_error_rms_max", "m/s^2", 0, 1e6);
  c.p_B_max = optional("p_B_max", "Pa", -1e9, 1e10);
  c.p_S_min = optional("p_S_min", "Pa", -1e9, 1e10);
  c.p_S_max = optional("p_S_max", "Pa", -1e9, 1e10);
  c.no_solver_failure = a.Boolean("no_solver_failure", true);
  a.RejectUnknownKeys();
  if (c.p_S_min && c.p_S_max && *c.p_S_min > *c.p_S_max) {
    a.Fail("'p_S_min' = " + emulator::FormatNumber(*c.p_S_min) +
           " Pa is above 'p_S_max' = " + emulator::FormatNumber(*c.p_S_max) + " Pa: no run could pass");
  }
  return c;
}

}  // namespace hehpa::fault_injection::detail
