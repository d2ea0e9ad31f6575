// SPDX-License-Identifier: Apache-2.0
#pragma once
// A campaign's results.jsonl as the tests of the command line compare it, read without the project's
// reader (they check the file a user gets).

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace hehpa::testing {

/// DIR/results.jsonl by run, without the wall time (the one figure that is not deterministic). A run
/// twice fails the test.
inline std::map<std::int64_t, nlohmann::json> CampaignResultsByRun(const std::string& dir) {
  std::map<std::int64_t, nlohmann::json> out;
  std::istringstream in(ReadFile(dir + "/results.jsonl"));
  for (std::string line; std::getline(in, line);) {
    nlohmann::json j = nlohmann::json::parse(line);
    j.erase("wall_ms");
    const std::int64_t run = j["run"].get<std::int64_t>();
    EXPECT_TRUE(out.emplace(run, j).second) << "run " << run << " twice in " << dir;
  }
  return out;
}

}  // namespace hehpa::testing
