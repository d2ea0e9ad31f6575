// SPDX-License-Identifier: Apache-2.0
// Golden outputs: every run listed in tests/golden/digests.txt must write files with the recorded
// sha256, so a change that is meant to leave behaviour alone (a restructuring, a clean-up) proves it
// did. Wall times, paths and other machine-dependent fields are taken out of JSON files before
// hashing; traces are hashed as written.
//
// HEHPA_GOLDEN_RECORD=FILE writes the digests of the current build to FILE instead of checking them
// (scripts/golden-digests.sh). Digests are of floating-point results: they hold for one compiler,
// libm and CPU family, which CI shares with the machines that recorded them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "test_support.h"

namespace hehpa {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

struct GoldenCase {
  std::string name;
  std::vector<std::string> args;                           ///< {out}, {src} and {case:NAME} replaced
  std::vector<std::pair<std::string, std::string>> files;  ///< file under {out} -> sha256 ("-" unknown)
};

std::vector<std::string> Words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// name | args... | file=sha256 ...
std::vector<GoldenCase> ReadCases(const std::string& path) {
  std::ifstream in(path);
  std::vector<GoldenCase> cases;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto bar1 = line.find(" | "), bar2 = line.find(" | ", bar1 + 3);
    if (bar1 == std::string::npos || bar2 == std::string::npos) throw std::runtime_error(path + ": bad line: " + line);
    GoldenCase c;
    c.name = line.substr(0, bar1);
    c.args = Words(line.substr(bar1 + 3, bar2 - bar1 - 3));
    for (const std::string& f : Words(line.substr(bar2 + 3))) {
      const auto eq = f.find('=');
      c.files.emplace_back(f.substr(0, eq), eq == std::string::npos ? "-" : f.substr(eq + 1));
    }
    cases.push_back(std::move(c));
  }
  return cases;
}

void ReplaceAll(std::string& s, const std::string& from, const std::string& to) {
  if (from.empty()) return;
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
}

// Machine- and time-dependent fields out; paths relative to placeholders.
void Normalize(json& j, const std::string& src, const std::string& out) {
  if (j.is_object()) {
    for (const char* key : {"wall_time_s", "wall_ms", "wall_s", "out_dir", "tool"}) j.erase(key);
    for (auto& [key, value] : j.items()) Normalize(value, src, out);
  } else if (j.is_array()) {
    for (auto& value : j) Normalize(value, src, out);
  } else if (j.is_string()) {
    std::string s = j.get<std::string>();
    ReplaceAll(s, out, "{out}");
    ReplaceAll(s, src, "{src}");
    j = s;
  }
}

std::string Sha256(const std::string& text) {
  testing::TempDir dir;
  testing::WriteFile(dir / "data", text);
  const std::string command = "sha256sum '" + (dir / "data") + "'";
  std::FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) throw std::runtime_error("cannot run sha256sum");
  char digest[65] = {};
  const std::size_t n = std::fread(digest, 1, 64, pipe);
  pclose(pipe);
  if (n != 64) throw std::runtime_error("sha256sum gave no digest");
  return digest;
}

// What is hashed of a file: a trace as written; JSON normalized; JSON lines normalized and by run.
std::string Canonical(const fs::path& file, const std::string& src, const std::string& out) {
  std::string text = testing::ReadFile(file.string());  // not const: returned by move
  if (file.extension() == ".json") {
    json j = json::parse(text);
    Normalize(j, src, out);
    return j.dump(1);
  }
  if (file.extension() == ".jsonl") {
    std::vector<std::pair<std::int64_t, std::string>> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      json j = json::parse(line);
      Normalize(j, src, out);
      lines.emplace_back(j.value("run", std::int64_t{-1}), j.dump());
    }
    std::sort(lines.begin(), lines.end());
    std::string joined;
    for (const auto& [run, l] : lines) joined += l + "\n";
    return joined;
  }
  return text;
}

TEST(GoldenTest, EveryListedRunWritesTheRecordedBytes) {
  const std::string digests_path = testing::SourcePath("tests/golden/digests.txt");
  const std::vector<GoldenCase> cases = ReadCases(digests_path);
  ASSERT_GE(cases.size(), 10u);
  const char* record = std::getenv("HEHPA_GOLDEN_RECORD");
  testing::TempDir dir;
  const std::string src = fs::path(testing::SourcePath("")).lexically_normal().string();
  std::ostringstream recorded;
  recorded << "# name | hehpa-emu arguments | file=sha256 (written by HEHPA_GOLDEN_RECORD, see golden_test.cpp)\n";
  for (const GoldenCase& c : cases) {
    const std::string out = (dir.path() / c.name).string();
    std::vector<std::string> args;
    std::string args_text;
    for (std::string a : c.args) {
      args_text += (args_text.empty() ? "" : " ") + a;
      ReplaceAll(a, "{out}", out);
      ReplaceAll(a, "{src}/", src);
      ReplaceAll(a, "{src}", src);
      for (const GoldenCase& other : cases)
        ReplaceAll(a, "{case:" + other.name + "}", (dir.path() / other.name).string());
      args.push_back(a);
    }
    const testing::ProcessResult r = testing::RunHehpaEmu(args);
    ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 6) << c.name << ": exit " << r.exit_code << "\n" << r.err;
    recorded << c.name << " | " << args_text << " |";
    for (const auto& [file, expected] : c.files) {
      const fs::path path = fs::path(out) / file;
      ASSERT_TRUE(fs::exists(path)) << c.name << ": no " << file;
      const std::string digest = Sha256(Canonical(path, src, out));
      recorded << " " << file << "=" << digest;
      if (record == nullptr) {
        EXPECT_EQ(digest, expected) << c.name << ": " << file << " changed";
      }
    }
    recorded << "\n";
  }
  if (record != nullptr) testing::WriteFile(record, recorded.str());
}

}  // namespace
}  // namespace hehpa
