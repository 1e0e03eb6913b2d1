// Lock-free single-producer / single-consumer ring for interrupt <-> main-loop hand-over (the
// bxCAN receive interrupt produces, the main loop consumes). 32-bit indices with acquire/release:
// lock-free on Cortex-M3/M4 (plain loads and stores plus barriers), no critical sections.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace tjc::hal::stm32f4 {

template <class T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");

 public:
  bool push(const T& v) noexcept {
    const uint32_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_.load(std::memory_order_acquire) >= N) return false;
    items_[head & (N - 1)] = v;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  bool pop(T& v) noexcept {
    const uint32_t tail = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == tail) return false;
    v = items_[tail & (N - 1)];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }
  std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }

 private:
  std::array<T, N> items_{};
  std::atomic<uint32_t> head_{0};
  std::atomic<uint32_t> tail_{0};
  static_assert(std::atomic<uint32_t>::is_always_lock_free);
};

}  // namespace tjc::hal::stm32f4
