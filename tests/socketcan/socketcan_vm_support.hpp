// Helpers for the SocketCAN tests that run in the VM (real kernel, vcan0 / can0 / can1): every
// wait has a short timeout, so a lost frame fails one assertion instead of hanging the VM.
#pragma once

#include <poll.h>
#include <time.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "hal/socketcan_port.hpp"

namespace tjc::test {

inline uint64_t realtime_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

inline uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<uint64_t>(ts.tv_sec) * 1'000'000'000u + static_cast<uint64_t>(ts.tv_nsec);
}

// receive() until a frame arrives or timeout_ms passes (poll() on the port's descriptor).
inline hal::CanStatus receive_within(hal::SocketCanPort& port, hal::CanFrame& frame,
                                     int timeout_ms) {
  const uint64_t deadline = monotonic_ns() + static_cast<uint64_t>(timeout_ms) * 1'000'000u;
  for (;;) {
    const hal::CanStatus s = port.receive(frame);
    if (s != hal::CanStatus::would_block) return s;
    const uint64_t now = monotonic_ns();
    if (now >= deadline) return hal::CanStatus::would_block;
    pollfd p{port.fd(), POLLIN, 0};
    const int left_ms = static_cast<int>((deadline - now + 999'999u) / 1'000'000u);
    ::poll(&p, 1, left_ms);
  }
}

// poll_event() until an event arrives or timeout_ms passes.
inline bool event_within(hal::SocketCanPort& port, hal::CanEvent& event, int timeout_ms) {
  const uint64_t deadline = monotonic_ns() + static_cast<uint64_t>(timeout_ms) * 1'000'000u;
  for (;;) {
    if (port.poll_event(event)) return true;
    const uint64_t now = monotonic_ns();
    if (now >= deadline) return false;
    pollfd p{port.fd(), POLLIN, 0};
    ::poll(&p, 1, static_cast<int>((deadline - now + 999'999u) / 1'000'000u));
  }
}

}  // namespace tjc::test
