// SPDX-License-Identifier: Apache-2.0
#pragma once

namespace hehpa::testing {

// What a CI system reads of a JUnit file, as Python's own XML parser reads it (Jenkins and GitLab
// take the testsuite's counts and each testcase's name, time, failure or error).
inline constexpr const char* kJUnitReader = R"(
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == "testsuites", root.tag
for suite in root.findall("testsuite"):
    cases = suite.findall("testcase")
    failures = [c for c in cases if c.find("failure") is not None]
    errors = [c for c in cases if c.find("error") is not None]
    assert int(suite.get("tests")) == len(cases)
    assert int(suite.get("failures")) == len(failures) and int(suite.get("errors")) == len(errors)
    assert all(float(c.get("time")) >= 0 for c in cases) and float(suite.get("time")) > 0
    print(suite.get("name"), len(cases), len(failures), len(errors))
    for c in failures + errors:
        f = c.find("failure") if c.find("failure") is not None else c.find("error")
        print(c.get("name"), "|", f.get("type"), "|", f.get("message"), "|", f.text.splitlines()[-1])
)";

}  // namespace hehpa::testing
