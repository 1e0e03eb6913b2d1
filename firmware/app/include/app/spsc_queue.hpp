// Lock-free single-producer / single-consumer ring: the CAN receive interrupt (or a host thread)
// pushes commands, the control tick pops them. No allocation, no locks; capacity a power of two.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "app/context_order.hpp"

namespace tjc::app {

template <typename T, std::size_t Capacity>
class SpscQueue {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity: a power of two");

 public:
  // Producer side. Returns false when full (the caller counts the rejection).
  bool push(const T& item) noexcept {
    const uint32_t head = head_.load(std::memory_order_relaxed);
    const uint32_t tail = load_acquire(tail_);
    if (head - tail == Capacity) return false;
    slots_[head & (Capacity - 1)] = item;
    store_release(head_, head + 1);
    return true;
  }
  // Consumer side.
  bool pop(T& out) noexcept {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    const uint32_t head = load_acquire(head_);
    if (head == tail) return false;
    out = slots_[tail & (Capacity - 1)];
    store_release(tail_, tail + 1);
    return true;
  }
  // Consumer side without copies: f(item) in place for every item queued when the call starts,
  // oldest first; their slots are freed together at the end (one acquire, one release).
  template <typename F>
  void consume_all(F&& f) noexcept {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    const uint32_t head = load_acquire(head_);
    if (head == tail) return;
    for (uint32_t i = tail; i != head; ++i) f(static_cast<const T&>(slots_[i & (Capacity - 1)]));
    store_release(tail_, head);
  }
  // Consumer side: like consume_all(), but stops at the first item for which f returns false
  // (that item and the ones after it stay queued). Returns whether it stopped there.
  template <typename F>
  bool consume_while(F&& f) noexcept {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    const uint32_t head = load_acquire(head_);
    uint32_t i = tail;
    while (i != head) {
      if (!f(static_cast<const T&>(slots_[i & (Capacity - 1)]))) [[unlikely]] {
        store_release(tail_, i);
        return true;
      }
      ++i;
    }
    store_release(tail_, i);  // unchanged if nothing was queued: the producer sees the same
    return false;
  }
  std::size_t size() const noexcept { return load_acquire(head_) - load_acquire(tail_); }

 private:
  std::array<T, Capacity> slots_{};
  std::atomic<uint32_t> head_{0};
  std::atomic<uint32_t> tail_{0};
};

}  // namespace tjc::app
