// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/dbc.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string_view>

#include "hehpa/emulator/errors.h"
#include "hehpa/emulator/number_format.h"

namespace hehpa::io_bridge {
namespace {

std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) out += c == '"' ? '\'' : c;
  return out + "\"";
}

std::string Receivers(const BusSchema& schema, const MessageSpec& m) {
  std::string out;
  for (const auto& node : schema.nodes()) {
    if (node != m.sender) out += (out.empty() ? "" : ",") + node;
  }
  return out.empty() ? "Vector__XXX" : out;
}

// Vector's value lists: a BA_ of an ENUM attribute gives the index into its list.
constexpr const char* kSendTypes =
    "\"Cyclic\",\"Spontaneous\",\"CyclicIfActive\",\"SpontaneousWithDelay\",\"CyclicAndSpontaneous\","
    "\"CyclicAndSpontaneousWithDelay\",\"SpontaneousWithRepetition\",\"CyclicIfActiveAndSpontanWD\","
    "\"CyclicIfActiveFast\",\"CyclicWithRepeatOnDemand\",\"none\"";
constexpr int kSendTypeCyclic = 0;
constexpr int kSendTypeSpontaneous = 1;
constexpr const char* kFrameFormats =
    "\"StandardCAN\",\"ExtendedCAN\",\"reserved\",\"J1939PG\",\"reserved\",\"reserved\",\"reserved\","
    "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
    "\"StandardCAN_FD\",\"ExtendedCAN_FD\"";
constexpr int kFrameFormatStandardCan = 0;
constexpr int kFrameFormatStandardCanFd = 14;

}  // namespace

std::string GenerateDbc(const BusSchema& schema, int io_us) {
  if (io_us < 0)
    throw emulator::ConfigError("DBC: the I/O cycle must be positive, not " + std::to_string(io_us) + " us");
  std::ostringstream out;
  out << "VERSION \"\"\n\n\nNS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tBA_DEF_DEF_\n\nBS_:\n\nBU_:";
  for (const auto& node : schema.nodes()) out << ' ' << node;
  out << "\n\n";
  for (const MessageSpec& m : schema.messages()) {
    out << "\nBO_ " << m.id << ' ' << m.name << ": " << m.length << ' ' << m.sender << '\n';
    for (const SignalSpec& s : m.signals) {
      out << " SG_ " << s.name << " : " << s.start_bit << '|' << s.length << '@' << (s.little_endian ? '1' : '0')
          << (s.is_signed ? '-' : '+') << " (" << emulator::FormatNumber(s.factor) << ','
          << emulator::FormatNumber(s.offset) << ") [" << emulator::FormatNumber(s.min) << '|'
          << emulator::FormatNumber(s.max) << "] " << Quoted(s.unit) << ' ' << Receivers(schema, m) << '\n';
    }
  }
  out << "\n\nCM_ "
      << Quoted(
             "HEHPA-HIL bus contract, generated from io_bridge/bus_schema.json (hehpa-emu dbc). "
             "Every message starts with E2E_CRC (byte 0) and E2E_Counter (bits 8..11).")
      << ";\n";
  for (const MessageSpec& m : schema.messages()) {
    out << "CM_ BO_ " << m.id << ' ' << Quoted(m.comment) << ";\n";
    for (const SignalSpec& s : m.signals) {
      if (!s.comment.empty()) out << "CM_ SG_ " << m.id << ' ' << s.name << ' ' << Quoted(s.comment) << ";\n";
    }
  }
  // Vector's attributes (CANoe's interaction layer, SavvyCAN, canmatrix read them) and the exact
  // cycle in microseconds, which GenMsgCycleTime (whole milliseconds) cannot always state. A contract
  // with CAN FD frames is a CAN FD bus (which carries the classic frames too).
  bool has_fd = false;
  for (const MessageSpec& m : schema.messages()) has_fd |= m.fd;
  out << "BA_DEF_  \"BusType\" STRING ;\n"
      << "BA_DEF_  \"DBName\" STRING ;\n"
      << "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n"
      << "BA_DEF_ BO_ \"GenMsgSendType\" ENUM " << kSendTypes << ";\n"
      << "BA_DEF_ BO_ \"VFrameFormat\" ENUM " << kFrameFormats << ";\n"
      << "BA_DEF_ BO_ \"CycleTime_us\" INT 0 100000000;\n"
      << "BA_DEF_ BO_ \"E2E_DataID\" INT 0 65535;\n"
      << "BA_DEF_DEF_  \"BusType\" \"CAN\";\n"
      << "BA_DEF_DEF_  \"DBName\" \"\";\n"
      << "BA_DEF_DEF_ \"GenMsgCycleTime\" 0;\n"
      << "BA_DEF_DEF_ \"GenMsgSendType\" \"Spontaneous\";\n"
      << "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n"
      << "BA_DEF_DEF_ \"CycleTime_us\" 0;\n"
      << "BA_DEF_DEF_ \"E2E_DataID\" 0;\n"
      << "BA_ \"BusType\" \"" << (has_fd ? "CAN FD" : "CAN") << "\";\n"
      << "BA_ \"DBName\" " << Quoted(schema.name()) << ";\n";
  for (const MessageSpec& m : schema.messages()) {
    const int cycle_us = schema.CycleTimeUs(m, io_us);
    if (cycle_us > 0 && cycle_us % 1000 == 0) {
      out << "BA_ \"GenMsgCycleTime\" BO_ " << m.id << ' ' << cycle_us / 1000 << ";\n";
    }
    out << "BA_ \"GenMsgSendType\" BO_ " << m.id << ' ' << (cycle_us > 0 ? kSendTypeCyclic : kSendTypeSpontaneous)
        << ";\n";
    out << "BA_ \"VFrameFormat\" BO_ " << m.id << ' ' << (m.fd ? kFrameFormatStandardCanFd : kFrameFormatStandardCan)
        << ";\n";
    out << "BA_ \"CycleTime_us\" BO_ " << m.id << ' ' << cycle_us << ";\n";
    out << "BA_ \"E2E_DataID\" BO_ " << m.id << ' ' << m.data_id << ";\n";
  }
  for (const MessageSpec& m : schema.messages()) {
    for (const SignalSpec& s : m.signals) {
      if (s.values.empty()) continue;
      out << "VAL_ " << m.id << ' ' << s.name;
      for (const auto& [raw, label] : s.values) out << ' ' << raw << ' ' << Quoted(label);
      out << " ;\n";
    }
  }
  return out.str();
}

namespace {

// A cursor over one line: literal text, tokens, numbers. Any mismatch makes the line unreadable.
class LineReader {
 public:
  explicit LineReader(std::string_view line) : rest_(line) {}
  bool Literal(std::string_view text) {
    if (rest_.substr(0, text.size()) != text) return false;
    rest_.remove_prefix(text.size());
    return true;
  }
  void Spaces() {
    while (!rest_.empty() && rest_.front() == ' ') rest_.remove_prefix(1);
  }
  /// Characters up to (not including) any of `stops`, or to the end.
  std::string Until(std::string_view stops) {
    const auto end = rest_.find_first_of(stops);
    std::string token(rest_.substr(0, end));
    rest_.remove_prefix(end == std::string_view::npos ? rest_.size() : end);
    return token;
  }
  bool Number(double& value) {
    const std::string token = Until(" ,|)]@;\"");
    char* end = nullptr;
    value = std::strtod(token.c_str(), &end);
    return !token.empty() && end == token.c_str() + token.size();
  }
  bool Integer(long long& value) {
    double d = 0;
    if (!Number(d) || d != std::floor(d) || std::abs(d) > 9e15) return false;
    value = static_cast<long long>(d);
    return true;
  }
  bool AtEnd() const { return rest_.empty(); }
  std::string_view rest() const { return rest_; }

 private:
  std::string_view rest_;
};

}  // namespace

std::vector<DbcMessage> ParseDbc(const std::string& text) {
  std::vector<DbcMessage> messages;
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  const auto fail = [&]() -> std::vector<DbcMessage> {
    throw emulator::ConfigError("DBC line " + std::to_string(line_number) + " cannot be read: " + line.substr(0, 200));
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    LineReader r(line);
    if (r.Literal("BO_ ")) {  // BO_ <id> <name>: <length> <sender>
      DbcMessage m;
      long long id = 0, length = 0;
      if (!r.Integer(id) || !r.Literal(" ")) return fail();
      m.name = r.Until(":");
      if (m.name.empty() || !r.Literal(": ") || !r.Integer(length) || !r.Literal(" ")) return fail();
      m.sender = r.Until(" ");
      r.Spaces();
      if (m.sender.empty() || !r.AtEnd() || id < 0 || id > 0x1FFFFFFF) return fail();
      m.id = static_cast<std::uint32_t>(id);
      m.length = static_cast<int>(length);
      messages.push_back(m);
    } else if (r.Literal(" SG_ ")) {
      // SG_ <name> : <start>|<length>@<order><sign> (<factor>,<offset>) [<min>|<max>] "<unit>" <receivers>
      if (messages.empty()) return fail();
      DbcSignal s;
      long long start = 0, length = 0;
      s.name = r.Until(" ");
      if (s.name.empty() || !r.Literal(" : ") || !r.Integer(start) || !r.Literal("|") || !r.Integer(length) ||
          !r.Literal("@")) {
        return fail();
      }
      if (r.Literal("1")) {
        s.little_endian = true;
      } else if (r.Literal("0")) {
        s.little_endian = false;
      } else {
        return fail();
      }
      if (r.Literal("-")) {
        s.is_signed = true;
      } else if (!r.Literal("+")) {
        return fail();
      }
      if (!r.Literal(" (") || !r.Number(s.factor) || !r.Literal(",") || !r.Number(s.offset) || !r.Literal(") [") ||
          !r.Number(s.min) || !r.Literal("|") || !r.Number(s.max) || !r.Literal("] \"")) {
        return fail();
      }
      s.unit = r.Until("\"");
      if (!r.Literal("\" ")) return fail();
      std::stringstream receivers{std::string(r.rest())};
      for (std::string receiver; std::getline(receivers, receiver, ',');) s.receivers.push_back(receiver);
      s.start_bit = static_cast<int>(start);
      s.length = static_cast<int>(length);
      messages.back().signals.push_back(s);
    } else if (r.Literal("BA_ \"")) {  // BA_ "<attribute>" BO_ <id> <value>;
      const std::string attribute = r.Until("\"");
      long long id = 0, value = 0;
      if (!r.Literal("\" BO_ ")) continue;  // attributes of other objects: not read here
      if (!r.Integer(id) || !r.Literal(" ") || !r.Integer(value) || !r.Literal(";")) return fail();
      DbcMessage* message = nullptr;
      for (auto& m : messages) {
        if (m.id == static_cast<std::uint32_t>(id)) message = &m;
      }
      if (message == nullptr) return fail();
      if (attribute == "CycleTime_us") message->cycle_time_us = static_cast<int>(value);
      if (attribute == "E2E_DataID") message->data_id = static_cast<int>(value);
      if (attribute == "GenMsgCycleTime") message->gen_msg_cycle_time_ms = static_cast<int>(value);
      if (attribute == "GenMsgSendType") message->send_type = static_cast<int>(value);
      if (attribute == "VFrameFormat") message->frame_format = static_cast<int>(value);
    }
  }
  return messages;
}

}  // namespace hehpa::io_bridge
