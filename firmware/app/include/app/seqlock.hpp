// The reader's half of a sequence lock: a writer (the control tick) makes the count odd while it
// changes the data and even again after; a reader in a context the writer interrupts repeats its
// copy until it saw an even count that did not move.
#pragma once

#include <atomic>
#include <cstdint>

#include "app/context_order.hpp"

namespace tjc::app {

template <typename Read>
auto read_consistent(const std::atomic<uint32_t>& sequence, Read&& read) noexcept {
  for (;;) {
    const uint32_t before = load_acquire(sequence);
    std::atomic_signal_fence(std::memory_order_seq_cst);
    const auto value = read();
    std::atomic_signal_fence(std::memory_order_seq_cst);
    if ((before & 1u) == 0 && load_acquire(sequence) == before) return value;
  }
}

}  // namespace tjc::app
