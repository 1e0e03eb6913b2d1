// socketcan_bench: round-trip latency and sustained frame rate through the SocketCAN driver on
// vcan0, in the VM (a benchmark, not a test: run with `cmake --build BUILD --target
// run_vm_socketcan_bench`). A responder thread with its own port echoes every frame (id + 1); the
// main thread sends one frame, waits for the echo, N times; then one port sends as fast as it can
// for a second and the other counts what arrives.
#include <poll.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "hal/socketcan_port.hpp"
#include "socketcan_vm_support.hpp"

using namespace tjc::hal;
using tjc::test::monotonic_ns;
using tjc::test::receive_within;

static SocketCanPort open_or_exit(const char* iface) {
  SocketCanOpenResult r = SocketCanPort::open(iface);
  if (!r) {
    std::fprintf(stderr, "socketcan_bench: %s\n", r.error.c_str());
    std::exit(2);
  }
  return std::move(*r.port);
}

int main(int argc, char** argv) {
  const char* iface = argc > 1 ? argv[1] : "vcan0";
  const int rounds = argc > 2 ? std::atoi(argv[2]) : 2000;
  SocketCanPort host = open_or_exit(iface);
  SocketCanPort responder = open_or_exit(iface);
  const std::array<CanFilter, 1> only_requests{CanFilter{0x100, kCanStdIdMax, false}};
  const std::array<CanFilter, 1> only_replies{CanFilter{0x101, kCanStdIdMax, false}};
  responder.set_filters(only_requests);
  host.set_filters(only_replies);

  std::atomic<bool> stop{false};
  std::thread echo([&] {
    CanFrame f;
    while (!stop.load()) {
      if (receive_within(responder, f, 100) != CanStatus::ok) continue;
      f.id = 0x101;
      while (responder.send(f) == CanStatus::would_block) {
      }
    }
  });

  std::vector<double> rtt_us;
  rtt_us.reserve(static_cast<std::size_t>(rounds));
  int lost = 0;
  for (int i = 0; i < rounds; ++i) {
    CanFrame f;
    f.id = 0x100;
    f.length = 8;
    f.data[0] = static_cast<uint8_t>(i);
    const uint64_t t0 = monotonic_ns();
    if (host.send(f) != CanStatus::ok) {
      ++lost;
      continue;
    }
    CanFrame r;
    if (receive_within(host, r, 200) != CanStatus::ok || r.data[0] != f.data[0]) {
      ++lost;
      continue;
    }
    rtt_us.push_back(static_cast<double>(monotonic_ns() - t0) / 1e3);
  }
  stop = true;
  echo.join();
  std::sort(rtt_us.begin(), rtt_us.end());
  auto pct = [&](double p) {
    return rtt_us.empty()
               ? 0.0
               : rtt_us[std::min(rtt_us.size() - 1,
                                 static_cast<std::size_t>(p * static_cast<double>(rtt_us.size())))];
  };
  std::printf(
      "round trip (send -> echo thread -> receive), %d rounds, %d lost: min %.1f us, "
      "median %.1f us, p99 %.1f us, max %.1f us\n",
      rounds, lost, pct(0.0), pct(0.5), pct(0.99), rtt_us.empty() ? 0.0 : rtt_us.back());

  // Sustained rate: one sender, one receiver (same thread, interleaved), 1 s.
  host.set_filters({});
  responder.set_filters({});
  uint64_t sent = 0, received = 0, blocked = 0;
  const uint64_t start = monotonic_ns();
  CanFrame f;
  f.id = 0x200;
  f.length = 8;
  while (monotonic_ns() - start < 1'000'000'000u) {
    for (int k = 0; k < 32; ++k) {
      if (host.send(f) == CanStatus::ok) {
        ++sent;
      } else {
        ++blocked;
      }
    }
    CanFrame r;
    while (responder.receive(r) == CanStatus::ok) ++received;
  }
  CanFrame r;
  while (receive_within(responder, r, 50) == CanStatus::ok) ++received;
  const double s = static_cast<double>(monotonic_ns() - start) / 1e9;
  std::printf(
      "sustained: %.0f frames/s sent, %.0f frames/s received (8-byte classic), %llu "
      "would_block, receiver socket drops %llu\n",
      static_cast<double>(sent) / s, static_cast<double>(received) / s,
      static_cast<unsigned long long>(blocked),
      static_cast<unsigned long long>(responder.stats().rx_dropped));
  return 0;
}
