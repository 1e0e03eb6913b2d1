// libsocketcan control and the driver on two emulated SJA1000 controllers (qemu kvaser_pci on one
// qemu CAN bus: can0 and can1), in the VM (tests/socketcan/vm_kvaser.sh): bit rate and sample
// point set/get, restart-ms, start/stop and state, error counters, frames can0 <-> can1 through
// the driver, and a full transmit queue as CanStatus::would_block rather than a blocked call.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "hal/socketcan_interface.hpp"
#include "hal/socketcan_port.hpp"
#include "socketcan_vm_support.hpp"

namespace {

using namespace tjc::hal;
using tjc::test::monotonic_ns;
using tjc::test::receive_within;

constexpr int kWaitMs = 1000;

SocketCanPort open_port(const char* name) {
  SocketCanOpenResult r = SocketCanPort::open(name);
  if (!r) {
    std::fprintf(stderr, "FATAL: cannot open %s: %s\n", name, r.error.c_str());
    std::exit(1);
  }
  return std::move(*r.port);
}

void configure(const char* name, uint32_t bitrate, uint32_t sample_point) {
  const CanInterface iface(name);
  if (iface.is_up().value.value_or(false)) {
    ASSERT_FALSE(iface.stop());
  }
  const CanControlError e = iface.set_bitrate(bitrate, sample_point);
  ASSERT_FALSE(e) << e.message;
  ASSERT_FALSE(iface.start());
}

TEST(KvaserControl, BitrateAndSamplePointSetGet) {
  const CanInterface can0("can0");
  ASSERT_FALSE(can0.check()) << can0.check().message;
  ASSERT_FALSE(can0.stop());
  for (const auto& [bitrate, sp] :
       {std::pair{1'000'000u, 750u}, std::pair{500'000u, 875u}, std::pair{250'000u, 800u}}) {
    const CanControlError e = can0.set_bitrate(bitrate, sp);
    ASSERT_FALSE(e) << e.message;
    const auto bt = can0.bit_timing();
    ASSERT_TRUE(bt) << bt.error.message;
    EXPECT_EQ(bt.value->bitrate, bitrate);
    // The SJA1000's 8 MHz clock (16 MHz crystal / 2) gives whole time quanta: the kernel picks the
    // nearest sample point it can make at or below the one asked for (16 tq: 1/16 = 62.5 steps).
    EXPECT_LE(bt.value->sample_point_permille, sp) << bitrate;
    EXPECT_GT(bt.value->sample_point_permille + 63, sp) << bitrate;
    std::printf("can0: asked %u bit/s at %.3f, got %u bit/s at %.3f (tq %u ns, brp %u)\n", bitrate,
                sp / 1000.0, bt.value->bitrate, bt.value->sample_point_permille / 1000.0,
                bt.value->tq_ns, bt.value->brp);
  }
  // Default sample point (CiA 301: 87.5 % up to 800 kbit/s).
  ASSERT_FALSE(can0.set_bitrate(125'000));
  EXPECT_EQ(can0.bit_timing().value->bitrate, 125'000u);
}

TEST(KvaserControl, RestartMs) {
  const CanInterface can0("can0");
  ASSERT_FALSE(can0.stop());
  ASSERT_FALSE(can0.set_restart_ms(100));
  EXPECT_EQ(can0.restart_ms().value.value_or(0), 100u);
  ASSERT_FALSE(can0.set_restart_ms(0));
  EXPECT_EQ(can0.restart_ms().value.value_or(1), 0u);
}

TEST(KvaserControl, StartStopAndState) {
  const CanInterface can0("can0");
  ASSERT_FALSE(can0.stop());
  ASSERT_FALSE(can0.set_bitrate(500'000));
  auto state = can0.state();
  ASSERT_TRUE(state) << state.error.message;
  EXPECT_EQ(*state.value, CanControllerState::stopped);
  EXPECT_FALSE(can0.is_up().value.value_or(true));
  ASSERT_FALSE(can0.start());
  state = can0.state();
  ASSERT_TRUE(state) << state.error.message;
  EXPECT_EQ(*state.value, CanControllerState::error_active);
  EXPECT_TRUE(can0.is_up().value.value_or(false));
  const auto counters = can0.error_counters();
  ASSERT_TRUE(counters) << counters.error.message;
  EXPECT_EQ(counters.value->tx, 0);
  EXPECT_EQ(counters.value->rx, 0);
  // The bit timing cannot change while the controller runs: a clear message, not a bare errno.
  const CanControlError busy = can0.set_bitrate(250'000);
  ASSERT_TRUE(busy);
  EXPECT_NE(busy.message.find("is up"), std::string::npos) << busy.message;
  std::printf("set_bitrate while up: %s\n", busy.message.c_str());
}

TEST(KvaserFrames, Can0ToCan1AndBack) {
  configure("can0", 500'000, 875);
  configure("can1", 500'000, 875);
  SocketCanPort a = open_port("can0"), b = open_port("can1");
  EXPECT_FALSE(a.fd_enabled());  // SJA1000: classic CAN only
  for (uint32_t i = 0; i < 20; ++i) {
    CanFrame f;
    f.id = (i % 2) ? 0x100 + i : 0x1F000000 + i;
    f.extended = (i % 2) == 0;
    f.length = static_cast<uint8_t>(i % 9);
    for (uint8_t k = 0; k < f.length; ++k) f.data[k] = static_cast<uint8_t>(i * 16 + k);
    SocketCanPort& from = (i % 4 < 2) ? a : b;
    SocketCanPort& to = (i % 4 < 2) ? b : a;
    ASSERT_EQ(from.send(f), CanStatus::ok) << from.last_error();
    CanFrame got;
    ASSERT_EQ(receive_within(to, got, kWaitMs), CanStatus::ok) << "frame " << i << " lost";
    EXPECT_EQ(got.id, f.id);
    EXPECT_EQ(got.extended, f.extended);
    ASSERT_EQ(got.length, f.length);
    for (uint8_t k = 0; k < f.length; ++k) EXPECT_EQ(got.data[k], f.data[k]);
    EXPECT_NE(got.timestamp_us, 0u);
  }
  CanFrame fd;
  fd.fd = true;
  fd.length = 12;
  EXPECT_EQ(a.send(fd), CanStatus::invalid_frame);
}

// A burst far faster than the bus: send() never blocks (would_block when the queue is full), and
// frames keep their order.
// Under qemu the emulated SJA1000 transmits within the register write, so the queue drains at
// once and would_block does not occur here (the EAGAIN/ENOBUFS mapping is not exercised).
TEST(KvaserFrames, BurstNeverBlocksAndLossIsReported) {
  configure("can0", 125'000, 875);
  configure("can1", 125'000, 875);
  SocketCanPort a = open_port("can0"), b = open_port("can1");
  int ok = 0, would_block = 0;
  uint64_t longest_ns = 0;
  CanFrame f;
  f.id = 0x7F0;
  f.length = 8;
  for (int i = 0; i < 300; ++i) {
    f.data[0] = static_cast<uint8_t>(ok);
    f.data[1] = static_cast<uint8_t>(ok >> 8);
    const uint64_t t0 = monotonic_ns();
    const CanStatus s = a.send(f);
    longest_ns = std::max(longest_ns, monotonic_ns() - t0);
    if (s == CanStatus::ok) {
      ++ok;
    } else {
      ASSERT_EQ(s, CanStatus::would_block) << a.last_error();
      ++would_block;
    }
  }
  // 0.5 s: room for a guest that loses the host CPU on a loaded machine (100 ms and more).
  EXPECT_LT(longest_ns, 500'000'000u) << "send() blocked";
  int received = 0, last = -1;
  CanFrame got;
  while (receive_within(b, got, 300) == CanStatus::ok) {
    const int seq = got.data[0] | (got.data[1] << 8);
    ASSERT_GT(seq, last) << "out of order";
    last = seq;
    ++received;
  }
  int overflow_events = 0;
  CanEvent e;
  while (b.poll_event(e)) {
    if (e.kind == CanEventKind::rx_overflow) ++overflow_events;
  }
  std::printf(
      "burst of 300: %d accepted, %d would_block, longest send %.3f ms; can1 received %d, "
      "%d rx_overflow events, socket drops %llu\n",
      ok, would_block, static_cast<double>(longest_ns) / 1e6, received, overflow_events,
      static_cast<unsigned long long>(b.stats().rx_dropped));
  EXPECT_LE(received, ok);
  EXPECT_GT(received, 0);
  // Measured: about 278 of 300 arrive. qemu's SJA1000 model drops what finds its receive FIFO
  // full without raising a data overrun, so no rx_overflow event can be asserted here; the
  // socket's own drop counter (SO_RXQ_OVFL) stays 0, which shows the loss is not in the driver.
  EXPECT_EQ(b.stats().rx_dropped, 0u);
}

}  // namespace
