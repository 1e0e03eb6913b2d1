// The memory ordering between the control tick and the contexts it shares data with (the command
// queue's producer, telemetry readers).
//
// On a single-core Cortex-M those contexts are interrupts and the code they preempt: one core
// observes its own loads and stores in program order, and exception entry and return complete the
// memory accesses before them, so only the compiler must not reorder (a signal fence). A DMB
// would cost an instruction for nothing. On hosts the contexts are threads: acquire and release.
// Nothing else shares these (no DMA, no second core).
#pragma once

#include <atomic>
#include <cstdint>

namespace tjc::app {

#if defined(__ARM_ARCH_PROFILE) && __ARM_ARCH_PROFILE == 'M'
inline constexpr bool kSingleCoreContexts = true;
#else
inline constexpr bool kSingleCoreContexts = false;
#endif

template <typename T>
T load_acquire(const std::atomic<T>& a) noexcept {
  if constexpr (kSingleCoreContexts) {
    const T v = a.load(std::memory_order_relaxed);
    std::atomic_signal_fence(std::memory_order_acquire);
    return v;
  } else {
    return a.load(std::memory_order_acquire);
  }
}

template <typename T>
void store_release(std::atomic<T>& a, T v) noexcept {
  if constexpr (kSingleCoreContexts) {
    std::atomic_signal_fence(std::memory_order_release);
    a.store(v, std::memory_order_relaxed);
  } else {
    a.store(v, std::memory_order_release);
  }
}

}  // namespace tjc::app
