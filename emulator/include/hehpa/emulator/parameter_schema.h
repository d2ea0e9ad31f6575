// SPDX-License-Identifier: Apache-2.0
#pragma once
// The parameter file's machinery, for every module that declares a section of it (Drake-style:
// each parameter has a doc, a unit, a default and a range). A module owns a plain struct of its
// parameters and one function listing its fields with their keys, in file order:
//
//   void VisitFields(ControllerParameters& c, FieldVisitor& v) { v.Real("T_s", c.T_s); ... }
//
// and builds its SectionSchema from its section of the reference parameter file
// (params/hehpa_reference.json, compiled into the emulator once and parsed once): units, ranges, choices, sources,
// notes and defaults are data there, checked against the fields once at start-up. Everything a
// file or a --set override does to a section goes through the schema, with one set of checks and
// one set of error messages (file, key, value and range named; ConfigError).

#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace hehpa::emulator {

/// What the schema says of one parameter key.
struct ParameterInfo {
  enum class Kind { kReal, kInteger, kBoolean, kChoice };
  std::string section;
  std::string key;
  Kind kind = Kind::kReal;
  std::string unit;
  std::string range;                 ///< as written, e.g. "(0, 1e4]"; empty for booleans/choices
  std::vector<std::string> choices;  ///< for kChoice
  std::string source;
  std::string note;
};

/// An enumerator field seen as a choice among names (enumerator i is names[i]).
struct ChoiceField {
  std::span<const std::string_view> names;
  std::function<int()> get;
  std::function<void(int)> set;
};
template <class E>
ChoiceField MakeChoiceField(E& field, std::span<const std::string_view> names) {
  return {names, [&field] { return static_cast<int>(field); }, [&field](int i) { field = static_cast<E>(i); }};
}

/// Visits the fields of one section's struct, each with its key.
class FieldVisitor {
 public:
  virtual ~FieldVisitor() = default;
  virtual void Real(const char* key, double& field) = 0;
  virtual void Integer(const char* key, int& field) = 0;
  virtual void Boolean(const char* key, bool& field) = 0;
  virtual void Choice(const char* key, const ChoiceField& field) = 0;
};

/// The text of the reference parameter file (params/hehpa_reference.json, compiled in).
std::string_view ReferenceParameterFile();

/// A JSON document read strictly: a key given twice in one object is refused (nlohmann keeps the
/// last silently), naming the key and where. Throws ConfigError prefixed with `origin` for that and
/// for any parse error.
nlohmann::json ParseStrictJson(const std::string& text, const std::string& origin);

/// A section's fields on one instance: `[&](FieldVisitor& v) { VisitFields(instance, v); }`.
using FieldsOf = std::function<void(FieldVisitor&)>;

class SectionSchema {
 public:
  /// `fields` on a default instance, checked against the section `name` of the reference parameter
  /// file. Throws std::logic_error when the two disagree (a build defect).
  SectionSchema(std::string name, const FieldsOf& fields);
  ~SectionSchema();
  SectionSchema(const SectionSchema&) = delete;
  SectionSchema& operator=(const SectionSchema&) = delete;

  const std::string& name() const { return name_; }
  const std::vector<ParameterInfo>& infos() const { return infos_; }
  const ParameterInfo* Find(std::string_view key) const;

  /// Every field to the reference file's value.
  void SetDefaults(const FieldsOf& fields) const;
  /// One key from a JSON value: type, finiteness and range checked. `origin` names where the value
  /// came from ("parameter file 'x.json'", "--set m_P=3"). Throws ConfigError.
  void Assign(const FieldsOf& fields, const ParameterInfo& info, const nlohmann::json& value,
              const std::string& origin) const;
  /// One key from the text of a --set value, read for the key's kind. Throws ConfigError.
  void AssignText(const FieldsOf& fields, const ParameterInfo& info, const std::string& text,
                  const std::string& origin) const;
  /// A section object of a parameter file: each key a bare value or {"value", "unit", "range",
  /// "source", "note"} (unit and range must be the schema's). `other_section(key)` names the section
  /// a key unknown here belongs to, for the message. Throws ConfigError.
  void ApplyFileSection(const FieldsOf& fields, const nlohmann::json& keys, const std::string& origin,
                        const std::function<std::string(std::string_view key)>& other_section) const;
  /// {key: value} in file order, enumerators by name.
  nlohmann::ordered_json ToJson(const FieldsOf& fields) const;
  /// The real-valued field `key`, or nullptr if the section has no real key of that name.
  double* RealField(const FieldsOf& fields, std::string_view key) const;
  /// "section.key".
  std::string Qualified(const ParameterInfo& info) const { return info.section + "." + info.key; }

 private:
  struct Entry;  // the info, its parsed range and its default
  const Entry& EntryOf(const ParameterInfo& info) const;
  std::string name_;
  std::vector<Entry> entries_;
  std::vector<ParameterInfo> infos_;
};

/// The fields of `instance`, through its section's VisitFields (found by argument-dependent lookup).
template <class Section>
FieldsOf Fields(Section& instance) {
  return [&instance](FieldVisitor& v) { VisitFields(instance, v); };
}

/// The schema of a section struct, read from the reference file's section `name`.
template <class Section>
SectionSchema BuildSectionSchema(std::string name) {
  Section probe;
  return SectionSchema(std::move(name), Fields(probe));
}

/// A section struct with every field at its reference value.
template <class Section>
Section ReferenceValues(const SectionSchema& schema) {
  Section values;
  schema.SetDefaults(Fields(values));
  return values;
}

}  // namespace hehpa::emulator
