// SPDX-License-Identifier: Apache-2.0
#pragma once
// JUnit XML as CI systems read it (Jenkins' junit step, GitLab's artifacts:reports:junit, GitHub
// reporters): <testsuites> with one <testsuite> (tests, failures, errors, skipped, time) and a
// <testcase> per run (classname, name, time); a run that did not pass has a <failure> (what the
// controller under test got wrong) or an <error> (what kept the emulator from judging it), and
// <system-out> holds what the controller under test printed. Campaigns, sim and run write it.

#include <string>
#include <vector>

namespace hehpa::hil {

struct JUnitCase {
  std::string name;
  double time_s = 0;
  enum class Outcome { kPass, kFailure, kError } outcome = Outcome::kPass;
  std::string type;        ///< the verdict ("fail", "controller_crashed", ...), when not passed
  std::string message;     ///< one line: the verdict and the failed criteria
  std::string details;     ///< the element's text (the message, a replay command)
  std::string system_out;  ///< empty: none
};

/// Text for an XML attribute or element (XML 1.0: control characters but tab and newline dropped).
std::string XmlEscape(const std::string& text);

/// A failure's one-line message: "fail: failed a_error_max 3 > 2 m/s^2, ..." (the verdict alone when
/// no criterion failed, as for a crash).
std::string FailureMessage(const std::string& verdict, const std::vector<std::string>& failed_criteria);

/// Writes the file whole (temporary name, then rename). `time_s` < 0: the sum of the cases' times.
void WriteJUnitFile(const std::string& path, const std::string& suite_name, const std::vector<JUnitCase>& cases,
                    double time_s = -1);

}  // namespace hehpa::hil
