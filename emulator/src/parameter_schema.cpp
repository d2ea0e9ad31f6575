// SPDX-License-Identifier: Apache-2.0
#include "hehpa/emulator/parameter_schema.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::emulator {

nlohmann::json ParseStrictJson(const std::string& text, const std::string& origin) {
  // Per open object: its keys so far, and the key that opened it (for the message).
  std::vector<std::set<std::string>> keys;
  std::vector<std::string> path;
  std::string last_key;
  const auto callback = [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) {
      keys.emplace_back();
      path.push_back(last_key);
    } else if (event == Event::object_end) {
      keys.pop_back();
      path.pop_back();
    } else if (event == Event::key) {
      last_key = parsed.get<std::string>();
      if (!keys.back().insert(last_key).second) {
        std::string where;
        for (const std::string& p : path) where += p.empty() ? "" : (where.empty() ? "" : ".") + p;
        throw ConfigError(origin + ": key '" + last_key + "' appears twice in " +
                          (where.empty() ? std::string("the top-level object") : "'" + where + "'"));
      }
    } else if (event == Event::array_start) {
      last_key.clear();
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text, callback);
  } catch (const nlohmann::json::exception& e) {  // parse errors, and numbers that overflow a double
    throw ConfigError(origin + ": not valid JSON: " + e.what());
  }
}
namespace {

using Kind = ParameterInfo::Kind;

struct Interval {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_inclusive = true, hi_inclusive = true;
  bool Contains(double x) const { return (lo_inclusive ? x >= lo : x > lo) && (hi_inclusive ? x <= hi : x < hi); }
};

Interval ParseInterval(const std::string& text, const std::string& where) {
  const auto fail = [&]() -> Interval {
    throw std::logic_error("parameter schema: " + where + ": bad range '" + text + "'");
  };
  if (text.size() < 5) return fail();
  const char open = text.front(), close = text.back();
  const auto comma = text.find(',');
  if ((open != '[' && open != '(') || (close != ']' && close != ')') || comma == std::string::npos) return fail();
  const auto lo = ParseNumber(std::string_view(text).substr(1, comma - 1));
  const auto hi = ParseNumber(std::string_view(text).substr(comma + 1, text.size() - comma - 2));
  if (!lo || !hi || *lo > *hi) return fail();
  return Interval{*lo, *hi, open == '[', close == ']'};
}

// Calls `on_match` with the field of `key` (through a visitor of the matching kind).
class KeyVisitor final : public FieldVisitor {
 public:
  explicit KeyVisitor(std::string_view key) : key_(key) {}
  std::function<void(double&)> on_real;
  std::function<void(int&)> on_integer;
  std::function<void(bool&)> on_boolean;
  std::function<void(const ChoiceField&)> on_choice;
  void Real(const char* key, double& field) override {
    if (key_ == key && on_real) on_real(field);
  }
  void Integer(const char* key, int& field) override {
    if (key_ == key && on_integer) on_integer(field);
  }
  void Boolean(const char* key, bool& field) override {
    if (key_ == key && on_boolean) on_boolean(field);
  }
  void Choice(const char* key, const ChoiceField& field) override {
    if (key_ == key && on_choice) on_choice(field);
  }

 private:
  std::string_view key_;
};

// Lists the fields: key, kind and (for choices) the enumerator names, in visiting order.
class ListingVisitor final : public FieldVisitor {
 public:
  struct Field {
    std::string key;
    Kind kind;
    std::vector<std::string> names;
  };
  std::vector<Field> fields;
  void Real(const char* key, double&) override { fields.push_back({key, Kind::kReal, {}}); }
  void Integer(const char* key, int&) override { fields.push_back({key, Kind::kInteger, {}}); }
  void Boolean(const char* key, bool&) override { fields.push_back({key, Kind::kBoolean, {}}); }
  void Choice(const char* key, const ChoiceField& field) override {
    fields.push_back({key, Kind::kChoice, std::vector<std::string>(field.names.begin(), field.names.end())});
  }
};

}  // namespace

// NOLINTNEXTLINE(bugprone-exception-escape): clang-tidy 14 misreads nlohmann::json's noexcept move
struct SectionSchema::Entry {
  ParameterInfo info;
  Interval interval;
  nlohmann::json default_value;
};

namespace {

// The reference file, parsed once for every section that reads it.
const nlohmann::json& ReferenceDocument() {
  static const nlohmann::json document = [] {
    try {
      return nlohmann::json::parse(ReferenceParameterFile());
    } catch (const nlohmann::json::exception& e) {
      throw std::logic_error(std::string("reference parameter file is not valid JSON: ") + e.what());
    }
  }();
  return document;
}

}  // namespace

SectionSchema::SectionSchema(std::string name, const FieldsOf& fields) : name_(std::move(name)) {
  const nlohmann::json& document = ReferenceDocument();
  const auto section = document.find(name_);
  if (section == document.end() || !section->is_object()) {
    throw std::logic_error("reference parameter file has no section '" + name_ + "'");
  }
  ListingVisitor listing;
  fields(listing);
  for (const ListingVisitor::Field& f : listing.fields) {
    const std::string where = name_ + "." + f.key;
    if (!section->contains(f.key)) throw std::logic_error("parameter schema has no entry " + where);
    const nlohmann::json& json_entry = section->at(f.key);
    Entry e;
    e.info.section = name_;
    e.info.key = f.key;
    e.info.kind = f.kind;
    e.info.unit = json_entry.value("unit", "");
    e.info.range = json_entry.value("range", "");
    e.info.source = json_entry.value("source", "");
    e.info.note = json_entry.value("note", "");
    if (json_entry.contains("choices")) e.info.choices = json_entry.at("choices").get<std::vector<std::string>>();
    const bool needs_range = f.kind == Kind::kReal || f.kind == Kind::kInteger;
    if (needs_range == e.info.range.empty() || (f.kind == Kind::kChoice) == e.info.choices.empty() ||
        (f.kind == Kind::kChoice && e.info.choices != f.names)) {
      throw std::logic_error("parameter schema: " + where + ": range/choices do not fit its type");
    }
    if (!e.info.range.empty()) e.interval = ParseInterval(e.info.range, where);
    e.default_value = json_entry.at("value");
    entries_.push_back(std::move(e));
  }
  if (entries_.size() != section->size()) {
    for (const auto& [key, value] : section->items()) {
      if (Find(key) == nullptr)
        throw std::logic_error("parameter schema entry " + name_ + "." + key + " is bound to no field");
    }
  }
  for (const Entry& e : entries_) infos_.push_back(e.info);
  SetDefaults(fields);  // every default must pass its own checks
}

SectionSchema::~SectionSchema() = default;

const ParameterInfo* SectionSchema::Find(std::string_view key) const {
  for (const ParameterInfo& info : infos_) {
    if (info.key == key) return &info;
  }
  return nullptr;
}

const SectionSchema::Entry& SectionSchema::EntryOf(const ParameterInfo& info) const {
  for (const Entry& e : entries_) {
    if (e.info.key == info.key) return e;
  }
  throw std::logic_error("parameter schema: " + info.key + " is not in section " + name_);
}

void SectionSchema::SetDefaults(const FieldsOf& fields) const {
  for (const Entry& e : entries_) Assign(fields, e.info, e.default_value, "reference parameter file");
}

void SectionSchema::Assign(const FieldsOf& fields, const ParameterInfo& info, const nlohmann::json& value,
                           const std::string& origin) const {
  const Entry& e = EntryOf(info);
  const std::string name = "'" + Qualified(info) + "'";
  const std::string range_text = info.range + (info.unit.empty() || info.unit == "-" ? "" : " " + info.unit);
  const auto bad_type = [&](const char* expected) {
    throw ConfigError(origin + ": " + name + " expects " + expected + ", got " + value.dump());
  };
  KeyVisitor v(info.key);
  v.on_real = [&](double& field) {
    if (!value.is_number()) bad_type("a number");
    const double x = value.get<double>();
    if (!std::isfinite(x)) throw ConfigError(origin + ": " + name + " = " + value.dump() + " is not finite");
    if (!e.interval.Contains(x)) {
      throw ConfigError(origin + ": " + name + " = " + FormatNumber(x) + " is out of range " + range_text);
    }
    field = x;
  };
  v.on_integer = [&](int& field) {
    if (!value.is_number_integer()) bad_type("an integer");
    const auto x = value.get<long long>();
    if (!e.interval.Contains(static_cast<double>(x))) {
      throw ConfigError(origin + ": " + name + " = " + std::to_string(x) + " is out of range " + range_text);
    }
    field = static_cast<int>(x);
  };
  v.on_boolean = [&](bool& field) {
    if (!value.is_boolean()) bad_type("true or false");
    field = value.get<bool>();
  };
  v.on_choice = [&](const ChoiceField& field) {
    if (!value.is_string()) bad_type("a string");
    const auto text = value.get<std::string>();
    for (std::size_t i = 0; i < field.names.size(); ++i) {
      if (text == field.names[i]) {
        field.set(static_cast<int>(i));
        return;
      }
    }
    std::string choices;
    for (const auto& c : info.choices) choices += (choices.empty() ? "" : ", ") + c;
    throw ConfigError(origin + ": " + name + " = '" + text + "' is not one of: " + choices);
  };
  fields(v);
}

void SectionSchema::AssignText(const FieldsOf& fields, const ParameterInfo& info, const std::string& text,
                               const std::string& origin) const {
  const std::string name = "'" + Qualified(info) + "'";
  nlohmann::json value;
  switch (info.kind) {
    case Kind::kReal: {
      const auto x = ParseNumber(text);
      if (!x) {
        if (text == "nan" || text == "NaN" || text == "-nan") {
          throw ConfigError(origin + ": " + name + " = " + text + " is not finite");
        }
        throw ConfigError(origin + ": " + name + " expects a number, got '" + text + "'");
      }
      if (!std::isfinite(*x)) throw ConfigError(origin + ": " + name + " = " + text + " is not finite");
      value = *x;
      break;
    }
    case Kind::kInteger: {
      long long x = 0;
      const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
      if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
        throw ConfigError(origin + ": " + name + " expects an integer, got '" + text + "'");
      }
      value = x;
      break;
    }
    case Kind::kBoolean:
      if (text == "true" || text == "on" || text == "1") {
        value = true;
      } else if (text == "false" || text == "off" || text == "0") {
        value = false;
      } else {
        throw ConfigError(origin + ": " + name + " expects true or false (or on/off, 1/0), got '" + text + "'");
      }
      break;
    case Kind::kChoice: value = text; break;
  }
  Assign(fields, info, value, origin);
}

void SectionSchema::ApplyFileSection(const FieldsOf& fields, const nlohmann::json& keys, const std::string& origin,
                                     const std::function<std::string(std::string_view key)>& other_section) const {
  if (!keys.is_object()) throw ConfigError(origin + ": section '" + name_ + "' must be an object");
  for (const auto& [key, entry] : keys.items()) {
    const ParameterInfo* info = Find(key);
    if (info == nullptr) {
      const std::string elsewhere = other_section ? other_section(key) : std::string();
      throw ConfigError(origin + ": unknown key '" + name_ + "." + key + "'" +
                        (elsewhere.empty() ? "" : " (it belongs to section '" + elsewhere + "')"));
    }
    const std::string name = "'" + Qualified(*info) + "'";
    if (!entry.is_object()) {
      Assign(fields, *info, entry, origin);
      continue;
    }
    if (!entry.contains("value")) throw ConfigError(origin + ": " + name + " has no \"value\"");
    for (const auto& [field, field_value] : entry.items()) {
      if (field == "value" || field == "source" || field == "note" || field == "choices") continue;
      if (field == "unit") {
        if (!field_value.is_string() || field_value.get<std::string>() != info->unit) {
          throw ConfigError(origin + ": " + name + " has unit " + field_value.dump() + ", expected \"" + info->unit +
                            "\" (values are SI)");
        }
      } else if (field == "range") {
        if (!field_value.is_string() || field_value.get<std::string>() != info->range) {
          throw ConfigError(origin + ": " + name + " has range " + field_value.dump() +
                            ", but its valid range is fixed at \"" + info->range + "\"");
        }
      } else {
        throw ConfigError(origin + ": " + name + " has unknown field '" + field +
                          "' (fields: value, unit, range, source, note)");
      }
    }
    Assign(fields, *info, entry.at("value"), origin);
  }
}

nlohmann::ordered_json SectionSchema::ToJson(const FieldsOf& fields) const {
  class Exporter final : public FieldVisitor {
   public:
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    void Real(const char* key, double& field) override { out[key] = field; }
    void Integer(const char* key, int& field) override { out[key] = field; }
    void Boolean(const char* key, bool& field) override { out[key] = field; }
    void Choice(const char* key, const ChoiceField& field) override {
      const int i = field.get();
      out[key] = i >= 0 && static_cast<std::size_t>(i) < field.names.size()
                     ? std::string(field.names[static_cast<std::size_t>(i)])
                     : std::string("?");
    }
  } exporter;
  fields(exporter);
  return exporter.out;
}

double* SectionSchema::RealField(const FieldsOf& fields, std::string_view key) const {
  double* found = nullptr;
  KeyVisitor v(key);
  v.on_real = [&](double& field) { found = &field; };
  fields(v);
  return found;
}

}  // namespace hehpa::emulator
