// SPDX-License-Identifier: Apache-2.0
// The trace writer never damages an earlier trace: it writes `<path>.partial` and renames it into
// place only when the run's trace is complete (Close).
#include <gtest/gtest.h>

#include <filesystem>

#include "hehpa/hil/trace_csv.h"
#include "test_support.h"

namespace hehpa::testing {
namespace {

TEST(CsvTraceWriterTest, AnEarlierTraceSurvivesAWriterThatNeverCloses) {
  TempDir dir;
  const std::string path = dir / "trace.csv";
  WriteFile(path, "the earlier run's trace\n");
  {
    // Refused before its first row (what a run refused with exit 2 does): nothing is left behind.
    const CsvTraceWriter refused(path);
  }
  EXPECT_EQ(ReadFile(path), "the earlier run's trace\n");
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  {
    // Ended by an error after some rows: the rows are kept beside, the earlier trace is untouched.
    CsvTraceWriter broken(path);
    broken.Append(TraceRow{});
  }
  EXPECT_EQ(ReadFile(path), "the earlier run's trace\n");
  EXPECT_TRUE(std::filesystem::exists(path + ".partial"));
  {
    CsvTraceWriter finished(path);
    finished.Append(TraceRow{});
    finished.Append(TraceRow{});
    EXPECT_EQ(ReadFile(path), "the earlier run's trace\n");  // nothing replaced before Close
    finished.Close();
  }
  EXPECT_EQ(ReadTrace(path).rows(), 2u);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

}  // namespace
}  // namespace hehpa::testing
