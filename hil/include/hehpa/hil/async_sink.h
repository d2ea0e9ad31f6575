// SPDX-License-Identifier: Apache-2.0
#pragma once
// Runs a TraceSink on a thread of its own, so formatting and writing the trace stays out of the
// real-time loop: Append copies the row into a single-producer single-consumer ring (no lock, no
// allocation); the worker drains it into the wrapped sink. A full ring makes Append wait for the
// worker, so no row is ever lost.

#include <atomic>
#include <thread>
#include <vector>

#include "hehpa/hil/session.h"

namespace hehpa::hil {

class AsyncTraceSink final : public TraceSink {
 public:
  explicit AsyncTraceSink(TraceSink& inner, std::size_t capacity_rows = 1 << 14);
  ~AsyncTraceSink() override;  // drains and joins
  AsyncTraceSink(const AsyncTraceSink&) = delete;
  AsyncTraceSink& operator=(const AsyncTraceSink&) = delete;

  void Append(const TraceRow& row) override;
  /// Blocks until every row appended so far has reached the wrapped sink, then stops the worker.
  void Drain();

 private:
  void Work();
  TraceSink& inner_;
  std::vector<TraceRow> ring_;
  std::atomic<std::size_t> head_{0};  // next slot the producer writes
  std::atomic<std::size_t> tail_{0};  // next slot the consumer reads
  std::atomic<bool> done_{false};
  std::thread worker_;
};

}  // namespace hehpa::hil
