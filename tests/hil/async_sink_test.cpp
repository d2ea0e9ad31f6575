// SPDX-License-Identifier: Apache-2.0
// The asynchronous trace sink delivers every row, in order, from another thread.
#include <gtest/gtest.h>

#include "hehpa/hil/async_sink.h"
#include "test_support.h"

namespace hehpa {
namespace {

struct Rows final : TraceSink {
  std::vector<std::int64_t> steps;
  void Append(const TraceRow& row) override { steps.push_back(row.k); }
};

TEST(AsyncTraceSinkTest, DeliversEveryRowInOrderThroughASmallRing) {
  Rows rows;
  {
    AsyncTraceSink sink(rows, /*capacity_rows=*/8);  // far fewer slots than rows: the producer waits
    TraceRow row;
    for (std::int64_t k = 0; k < 5000; ++k) {
      row.k = k;
      sink.Append(row);
    }
    sink.Drain();
  }
  ASSERT_EQ(rows.steps.size(), 5000u);
  for (std::int64_t k = 0; k < 5000; ++k) ASSERT_EQ(rows.steps[static_cast<std::size_t>(k)], k);
}

}  // namespace
}  // namespace hehpa
