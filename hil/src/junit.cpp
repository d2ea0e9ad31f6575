// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/junit.h"

#include <cstdio>
#include <sstream>

#include "hehpa/hil/output_files.h"

namespace hehpa::hil {
namespace {

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3f", s);
  return text;
}

}  // namespace

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\n': out += "&#10;"; break;
      default:
        // XML 1.0 has no other control characters, even escaped.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t') out += c;
    }
  }
  return out;
}

std::string FailureMessage(const std::string& verdict, const std::vector<std::string>& failed_criteria) {
  std::string criteria;
  for (const std::string& f : failed_criteria) criteria += (criteria.empty() ? "" : ", ") + f;
  return criteria.empty() ? verdict : verdict + ": failed " + criteria;
}

void WriteJUnitFile(const std::string& path, const std::string& suite_name, const std::vector<JUnitCase>& cases,
                    double time_s) {
  std::size_t failures = 0, errors = 0;
  double total_s = 0;
  std::ostringstream body;
  for (const JUnitCase& c : cases) {
    total_s += c.time_s;
    body << "    <testcase classname=\"" << XmlEscape(suite_name) << "\" name=\"" << XmlEscape(c.name) << "\" time=\""
         << Seconds(c.time_s) << "\"";
    if (c.outcome == JUnitCase::Outcome::kPass && c.system_out.empty()) {
      body << "/>\n";
      continue;
    }
    body << ">\n";
    if (c.outcome != JUnitCase::Outcome::kPass) {
      const bool error = c.outcome == JUnitCase::Outcome::kError;
      (error ? errors : failures) += 1;
      const char* element = error ? "error" : "failure";
      body << "      <" << element << " type=\"" << XmlEscape(c.type) << "\" message=\"" << XmlEscape(c.message)
           << "\">" << XmlEscape(c.details.empty() ? c.message : c.details) << "</" << element << ">\n";
    }
    if (!c.system_out.empty()) body << "      <system-out>" << XmlEscape(c.system_out) << "</system-out>\n";
    body << "    </testcase>\n";
  }
  const std::string time = Seconds(time_s >= 0 ? time_s : total_s);
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      << "<testsuites tests=\"" << cases.size() << "\" failures=\"" << failures << "\" errors=\"" << errors
      << "\" time=\"" << time << "\">\n"
      << "  <testsuite name=\"" << XmlEscape(suite_name) << "\" tests=\"" << cases.size() << "\" failures=\""
      << failures << "\" errors=\"" << errors << "\" skipped=\"0\" time=\"" << time << "\">\n"
      << body.str() << "  </testsuite>\n</testsuites>\n";
  WriteTextFile(path, xml.str());
}

}  // namespace hehpa::hil
