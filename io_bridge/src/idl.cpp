// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/idl.h"

#include <cctype>
#include <sstream>

namespace hehpa::io_bridge {
namespace {

bool IsE2e(const SignalSpec& s) { return s.name == "E2E_CRC" || s.name == "E2E_Counter"; }

struct Field {
  std::string idl_type, ros_type, name, comment;
};

struct Struct {
  std::string name;  // "Sensors_"
  std::string comment;
  std::vector<Field> fields;
};

Field FieldOf(const SignalSpec& s) {
  Field f;
  f.name = DdsFieldName(s.name);
  f.comment = s.unit.empty() ? s.comment : "[" + s.unit + "] " + s.comment;
  for (char& c : f.comment) {
    if (c == '\n') c = ' ';
  }
  if (IsPhysicalSignal(s)) {
    f.idl_type = "double";
    f.ros_type = "float64";
  } else if (s.length == 1) {
    f.idl_type = "boolean";
    f.ros_type = "bool";
  } else {
    const int bits = s.length <= 8 ? 8 : s.length <= 16 ? 16 : s.length <= 32 ? 32 : 64;
    // uint8, not octet: ROS 2 maps its uint8 to IDL uint8, and a type with octet would not match it.
    static const char* const kIdl[2][4] = {{"uint8", "unsigned short", "unsigned long", "unsigned long long"},
                                           {"int8", "short", "long", "long long"}};
    const int index = bits == 8 ? 0 : bits == 16 ? 1 : bits == 32 ? 2 : 3;
    f.idl_type = kIdl[s.is_signed ? 1 : 0][index];
    f.ros_type = std::string(s.is_signed ? "int" : "uint") + std::to_string(bits);
  }
  return f;
}

// Messages that DDS carries as one sample of a sample's data (several CAN frames, one struct with the
// step, since DDS keeps no order between topics).
struct Group {
  const char* prefix;
  const char* struct_name;
  const char* comment;
  const char* step_comment;
};
constexpr Group kGroups[] = {
    {"Sensors", "Sensors_", "the sensor readings of one sample", "the sample the readings belong to (Status_.step)"},
    {"Reference", "Reference_",
     "the reference of the coming control sample from the run's profile, sent every control period before its "
     "sensors",
     "the sample it is the reference of (Status_.step, whose reference_sent is set)"},
};

const Group* GroupOf(const MessageSpec& m) {
  for (const Group& g : kGroups) {
    if (m.name.rfind(g.prefix, 0) == 0) return &g;
  }
  return nullptr;
}

// The messages grouped by struct, in schema order, with the fields every struct carries.
std::vector<Struct> Structs(const BusSchema& schema) {
  std::vector<Struct> out;
  for (const MessageSpec& m : schema.messages()) {
    if (m.fd) continue;  // a CAN FD packing of messages a struct already carries: DDS has its own framing
    const std::string name = IdlStructName(m);
    auto it = out.begin();
    while (it != out.end() && it->name != name) ++it;
    if (it == out.end()) {
      Struct s;
      s.name = name;
      const Group* group = GroupOf(m);
      s.comment = group != nullptr ? group->comment : m.comment;
      s.fields.push_back({"unsigned long", "uint32", "counter",
                          "sequence number of the sample, +1 each (a repeated one is rejected)"});
      if (group != nullptr) s.fields.push_back({"unsigned long", "uint32", "step", group->step_comment});
      out.push_back(std::move(s));
      it = out.end() - 1;
    }
    for (const SignalSpec& signal : m.signals) {
      if (!IsE2e(signal)) it->fields.push_back(FieldOf(signal));
    }
  }
  return out;
}

}  // namespace

std::string IdlStructName(const MessageSpec& message) {
  const Group* group = GroupOf(message);
  return group != nullptr ? group->struct_name : message.name + "_";
}

std::string DdsFieldName(std::string_view signal_name) {
  std::string name(signal_name);
  for (char& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return name;
}

bool IsPhysicalSignal(const SignalSpec& s) { return s.factor != 1 || s.offset != 0 || !s.unit.empty(); }

std::string GenerateIdl(const BusSchema& schema) {
  std::ostringstream out;
  out << "// HEHPA-HIL bus contract for DDS, generated from io_bridge/bus_schema.json (hehpa-emu idl). Do not edit.\n"
      << "// Physical quantities are doubles in SI units holding the CAN signal's value (its resolution and\n"
      << "// range); see the schema for each signal's range.\n"
      << "module hehpa { module msg { module dds_ {\n";
  for (const Struct& s : Structs(schema)) {
    out << "\n  // " << s.comment << "\n  @final struct " << s.name << " {\n";
    for (const Field& f : s.fields) out << "    " << f.idl_type << ' ' << f.name << ";  // " << f.comment << '\n';
    out << "  };\n";
  }
  out << "\n}; }; };\n";
  return out.str();
}

std::vector<std::pair<std::string, std::string>> GenerateRos2Messages(const BusSchema& schema) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const Struct& s : Structs(schema)) {
    std::ostringstream out;
    out << "# HEHPA-HIL " << s.comment << ".\n"
        << "# Generated from io_bridge/bus_schema.json (hehpa-emu idl --ros2-dir). Do not edit.\n";
    for (const Field& f : s.fields) out << f.ros_type << ' ' << f.name << "  # " << f.comment << '\n';
    files.emplace_back(s.name.substr(0, s.name.size() - 1) + ".msg", out.str());
  }
  return files;
}

}  // namespace hehpa::io_bridge
