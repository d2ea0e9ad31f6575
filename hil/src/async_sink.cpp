// SPDX-License-Identifier: Apache-2.0
#include "hehpa/hil/async_sink.h"

#include <chrono>

namespace hehpa::hil {

AsyncTraceSink::AsyncTraceSink(TraceSink& inner, std::size_t capacity_rows)
    : inner_(inner), ring_(capacity_rows), worker_([this] { Work(); }) {}

AsyncTraceSink::~AsyncTraceSink() { Drain(); }

void AsyncTraceSink::Append(const TraceRow& row) {
  const std::size_t head = head_.load(std::memory_order_relaxed);
  while (head - tail_.load(std::memory_order_acquire) >= ring_.size()) std::this_thread::yield();  // full
  ring_[head % ring_.size()] = row;
  head_.store(head + 1, std::memory_order_release);
}

void AsyncTraceSink::Work() {
  while (true) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) {
      if (done_.load(std::memory_order_acquire) && tail == head_.load(std::memory_order_acquire)) return;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
      continue;
    }
    inner_.Append(ring_[tail % ring_.size()]);
    tail_.store(tail + 1, std::memory_order_release);
  }
}

void AsyncTraceSink::Drain() {
  if (!worker_.joinable()) return;
  done_.store(true, std::memory_order_release);
  worker_.join();
}

}  // namespace hehpa::hil
