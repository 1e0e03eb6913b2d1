// The SocketCAN driver on a real kernel's vcan0, in the VM (tests/socketcan/vm_vcan.sh runs it
// with --gtest_fail_fast): classic and FD frames both ways, classic-only ports, filters, receive
// timestamps, non-blocking receive, error frames as events, and the errors for an interface that
// is down, missing or not CAN. Needs CAP_NET_ADMIN (the VM runs it as root) for start/stop.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "hal/socketcan_interface.hpp"
#include "hal/socketcan_port.hpp"
#include "socketcan_vm_support.hpp"

namespace {

using namespace tjc::hal;
using tjc::test::event_within;
using tjc::test::realtime_us;
using tjc::test::receive_within;

constexpr const char* kIface = "vcan0";
constexpr int kWaitMs = 1000;  // per frame: generous under emulation, short enough for CI

SocketCanPort open_port(const SocketCanOptions& options = {}) {
  SocketCanOpenResult r = SocketCanPort::open(kIface, options);
  if (!r) {
    std::fprintf(stderr, "FATAL: cannot open %s: %s\n", kIface, r.error.c_str());
    std::exit(1);
  }
  return std::move(*r.port);
}

CanFrame make(uint32_t id, uint8_t length, bool extended = false, bool fd = false,
              uint8_t seed = 0) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.length = length;
  for (uint8_t i = 0; i < length; ++i) f.data[i] = static_cast<uint8_t>(seed + 7 * i + 1);
  return f;
}

void expect_same(const CanFrame& got, const CanFrame& sent) {
  EXPECT_EQ(got.id, sent.id);
  EXPECT_EQ(got.extended, sent.extended);
  EXPECT_EQ(got.fd, sent.fd);
  EXPECT_EQ(got.brs, sent.brs);
  EXPECT_EQ(got.remote, sent.remote);
  ASSERT_EQ(got.length, sent.length);
  for (uint8_t i = 0; i < sent.length && !sent.remote; ++i) {
    ASSERT_EQ(got.data[i], sent.data[i]) << "byte " << int(i);
  }
}

// Sends and expects the very frame at the other port, within kWaitMs.
void pass(SocketCanPort& from, SocketCanPort& to, const CanFrame& f) {
  ASSERT_EQ(from.send(f), CanStatus::ok) << from.last_error();
  CanFrame got;
  ASSERT_EQ(receive_within(to, got, kWaitMs), CanStatus::ok)
      << "frame 0x" << std::hex << f.id << " lost: " << to.last_error();
  expect_same(got, f);
}

// A raw socket that writes error frames onto vcan0 (the kernel hands them to every socket whose
// CAN_RAW_ERR_FILTER asks for that class, exactly as a controller driver's error frames).
class ErrorInjector {
 public:
  ErrorInjector() {
    fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(if_nametoindex(kIface));
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  }
  ~ErrorInjector() { ::close(fd_); }
  void send(canid_t classes, std::array<uint8_t, 8> data = {}) {
    can_frame f{};
    f.can_id = CAN_ERR_FLAG | classes;
    f.len = CAN_ERR_DLC;
    std::memcpy(f.data, data.data(), 8);
    ASSERT_EQ(::write(fd_, &f, sizeof f), static_cast<ssize_t>(sizeof f));
  }

 private:
  int fd_ = -1;
};

// ---- Opening ------------------------------------------------------------------------------------

TEST(VcanOpen, OpensWithFdOnAnFdMtu) {
  const InterfaceQuery q = query_interface(kIface);
  ASSERT_TRUE(q) << q.error;
  EXPECT_TRUE(q.info->can);
  EXPECT_EQ(q.info->mtu, static_cast<int>(CANFD_MTU));
  SocketCanPort port = open_port();
  EXPECT_TRUE(port.is_open());
  EXPECT_GE(port.fd(), 0);
  EXPECT_TRUE(port.fd_enabled());
  SocketCanOptions classic;
  classic.fd = false;
  EXPECT_FALSE(open_port(classic).fd_enabled());
}

TEST(VcanOpen, MissingInterface) {
  const SocketCanOpenResult r = SocketCanPort::open("vcan9");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error.find("no network interface named 'vcan9'"), std::string::npos) << r.error;
}

TEST(VcanOpen, NotCan) {
  const SocketCanOpenResult r = SocketCanPort::open("lo");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error.find("not a CAN interface"), std::string::npos) << r.error;
}

// ---- Frames -------------------------------------------------------------------------------------

TEST(VcanFrames, ClassicBothWays) {
  SocketCanPort a = open_port(), b = open_port();
  CanFrame remote = make(0x321, 3);
  remote.remote = true;
  for (const CanFrame& f : {make(0x000, 0), make(0x123, 8), make(0x7FF, 5),
                            make(0x1ABCDEF0, 8, true), make(0x0, 1, true), remote}) {
    pass(a, b, f);
    pass(b, a, f);
  }
  EXPECT_EQ(a.stats().tx_frames, 6u);
  EXPECT_EQ(a.stats().rx_frames, 6u);
}

TEST(VcanFrames, FdBothWays) {
  SocketCanPort a = open_port(), b = open_port();
  for (int l : {0, 8, 12, 16, 20, 24, 32, 48, 64}) {
    const auto len = static_cast<uint8_t>(l);
    CanFrame f = make(0x100u + len, len, false, true, len);
    f.brs = (len % 16) == 0;
    pass(a, b, f);
    CanFrame e = make(0x10000u + len, len, true, true, len);
    pass(b, a, e);
  }
}

TEST(VcanFrames, ClassicPortRefusesAndSkipsFd) {
  SocketCanOptions classic;
  classic.fd = false;
  SocketCanPort fd_port = open_port(), c = open_port(classic);
  EXPECT_EQ(c.send(make(0x10, 12, false, true)), CanStatus::invalid_frame);
  EXPECT_EQ(c.send(make(0x10, 9)), CanStatus::invalid_frame);
  // The kernel does not give FD frames to a socket without CAN_RAW_FD_FRAMES.
  ASSERT_EQ(fd_port.send(make(0x20, 16, false, true)), CanStatus::ok);
  pass(fd_port, c, make(0x21, 4));
}

TEST(VcanFrames, OwnFramesOnlyWhenAsked) {
  SocketCanOptions own;
  own.receive_own = true;
  SocketCanPort a = open_port(own), b = open_port();
  ASSERT_EQ(a.send(make(0x55, 2)), CanStatus::ok);
  CanFrame got;
  ASSERT_EQ(receive_within(a, got, kWaitMs), CanStatus::ok);  // a's own frame
  EXPECT_EQ(got.id, 0x55u);
  ASSERT_EQ(receive_within(b, got, kWaitMs), CanStatus::ok);
  ASSERT_EQ(b.send(make(0x56, 2)), CanStatus::ok);
  ASSERT_EQ(receive_within(a, got, kWaitMs), CanStatus::ok);
  EXPECT_EQ(got.id, 0x56u);
  EXPECT_EQ(receive_within(b, got, 50), CanStatus::would_block);  // b does not see its own
}

TEST(VcanFrames, ReceiveDoesNotBlock) {
  SocketCanPort a = open_port();
  CanFrame f;
  const uint64_t t0 = tjc::test::monotonic_ns();
  EXPECT_EQ(a.receive(f), CanStatus::would_block);
  // Blocking would wait without end (no frame comes); the bound leaves room for a guest that
  // loses the host CPU for 100 ms and more on a loaded machine.
  EXPECT_LT(tjc::test::monotonic_ns() - t0, 1'000'000'000u);
}

// ---- Filters ------------------------------------------------------------------------------------

TEST(VcanFilters, OnlyAcceptedFramesInOrder) {
  SocketCanPort a = open_port(), b = open_port();
  const std::array<CanFilter, 3> filters{CanFilter{0x123, kCanStdIdMax, false},
                                         CanFilter{0x200, 0x700, false},  // 0x200..0x2FF
                                         CanFilter{0x1000, 0x1FFFF000, true}};
  ASSERT_TRUE(b.set_filters(filters)) << b.last_error();
  const std::vector<CanFrame> sent{
      make(0x122, 1),        make(0x123, 1),       make(0x2AB, 2),
      make(0x300, 1),        make(0x123, 1, true), make(0x1ABC, 3, true),
      make(0x2000, 1, true), make(0x1FF, 1),       make(0x200, 8)};
  std::vector<CanFrame> expected;
  for (const CanFrame& f : sent) {
    ASSERT_EQ(a.send(f), CanStatus::ok);
    if (filters_accept(filters, f)) expected.push_back(f);
  }
  ASSERT_EQ(expected.size(), 4u);
  for (const CanFrame& want : expected) {
    CanFrame got;
    ASSERT_EQ(receive_within(b, got, kWaitMs), CanStatus::ok);
    expect_same(got, want);
  }
  CanFrame extra;
  EXPECT_EQ(receive_within(b, extra, 100), CanStatus::would_block)
      << "id 0x" << std::hex << extra.id;

  const std::array<CanFilter, 1> bad{CanFilter{0x800, kCanStdIdMax, false}};
  EXPECT_FALSE(b.set_filters(bad));
  EXPECT_NE(b.last_error().find("invalid"), std::string::npos);
  pass(a, b, make(0x123, 2));  // the previous list is still in force
  ASSERT_EQ(a.send(make(0x124, 2)), CanStatus::ok);
  EXPECT_EQ(receive_within(b, extra, 100), CanStatus::would_block);

  ASSERT_TRUE(b.set_filters({}));  // empty: everything again
  pass(a, b, make(0x124, 2));
}

// ---- Timestamps ---------------------------------------------------------------------------------

TEST(VcanTimestamps, MonotonicAndPlausible) {
  SocketCanPort a = open_port(), b = open_port();
  uint64_t previous = 0;
  for (int i = 0; i < 20; ++i) {
    const uint64_t before = realtime_us();
    ASSERT_EQ(a.send(make(0x42, 4)), CanStatus::ok);
    CanFrame got;
    ASSERT_EQ(receive_within(b, got, kWaitMs), CanStatus::ok);
    const uint64_t after = realtime_us();
    ASSERT_NE(got.timestamp_us, 0u) << "no kernel timestamp";
    EXPECT_GE(got.timestamp_us + 1, before);  // stamped after the send began (1 us rounding)
    EXPECT_LE(got.timestamp_us, after);       // and before we read it
    if (i > 0) {
      EXPECT_GE(got.timestamp_us, previous + 1500) << "frames sent 2 ms apart";
    }
    previous = got.timestamp_us;
    usleep(2000);
  }
}

// ---- Error frames as events ---------------------------------------------------------------------

TEST(VcanErrors, ErrorFramesBecomeEventsAndState) {
  SocketCanPort port = open_port();
  ErrorInjector inject;
  CanEvent e;

  inject.send(CAN_ERR_CRTL | CAN_ERR_CNT, {0, CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 100, 3});
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.kind, CanEventKind::state_changed);
  EXPECT_EQ(e.state, CanBusState::error_warning);
  EXPECT_EQ(port.error_counters().tx, 100);
  EXPECT_NE(e.timestamp_us, 0u);

  inject.send(CAN_ERR_CRTL | CAN_ERR_CNT, {0, CAN_ERR_CRTL_RX_PASSIVE, 0, 0, 0, 0, 100, 130});
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.state, CanBusState::error_passive);
  EXPECT_EQ(port.state(), CanBusState::error_passive);

  inject.send(CAN_ERR_LOSTARB, {5});
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.kind, CanEventKind::arbitration_lost);

  inject.send(CAN_ERR_PROT | CAN_ERR_BUSERROR, {0, 0, CAN_ERR_PROT_FORM, 0});
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.kind, CanEventKind::bus_error);
  EXPECT_EQ(e.error, CanErrorType::form);
  EXPECT_EQ(port.stats().errors, 1u);

  inject.send(CAN_ERR_BUSOFF);
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.state, CanBusState::bus_off);
  EXPECT_EQ(port.send(make(0x1, 1)), CanStatus::bus_off);
  // vcan has no controller to restart: recover() fails with a reason.
  EXPECT_FALSE(port.recover());
  EXPECT_NE(port.last_error().find("cannot restart"), std::string::npos) << port.last_error();

  inject.send(CAN_ERR_RESTARTED);
  ASSERT_TRUE(event_within(port, e, kWaitMs));
  EXPECT_EQ(e.state, CanBusState::error_active);
  EXPECT_EQ(port.send(make(0x1, 1)), CanStatus::ok);

  // Error frames between data frames do not disturb them.
  SocketCanPort other = open_port();
  ASSERT_EQ(other.send(make(0x10, 1)), CanStatus::ok);
  inject.send(CAN_ERR_ACK);
  ASSERT_EQ(other.send(make(0x11, 1)), CanStatus::ok);
  CanFrame f;
  ASSERT_EQ(receive_within(port, f, kWaitMs), CanStatus::ok);
  EXPECT_EQ(f.id, 0x10u);
  ASSERT_EQ(receive_within(port, f, kWaitMs), CanStatus::ok);
  EXPECT_EQ(f.id, 0x11u);
  ASSERT_TRUE(port.poll_event(e));
  EXPECT_EQ(e.error, CanErrorType::ack);

  SocketCanOptions quiet;
  quiet.error_frames = false;
  SocketCanPort deaf = open_port(quiet);
  inject.send(CAN_ERR_BUSOFF);
  EXPECT_FALSE(event_within(deaf, e, 100));
}

// ---- Interface down -----------------------------------------------------------------------------

TEST(VcanDown, SendFailsWithAReasonAndOpenRefuses) {
  const CanInterface iface(kIface);
  SocketCanPort port = open_port();
  ASSERT_FALSE(iface.stop()) << "stop";
  // The kernel reports the down event once on the socket (ENETDOWN): here to receive().
  CanFrame f;
  EXPECT_EQ(port.receive(f), CanStatus::io_error);
  EXPECT_NE(port.last_error().find("went down"), std::string::npos) << port.last_error();
  EXPECT_EQ(port.receive(f), CanStatus::would_block);
  const CanStatus s = port.send(make(0x1, 1));
  EXPECT_EQ(s, CanStatus::io_error);
  EXPECT_NE(port.last_error().find("is down"), std::string::npos) << port.last_error();

  const SocketCanOpenResult refused = SocketCanPort::open(kIface);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error.find("is down"), std::string::npos) << refused.error;
  SocketCanOptions allow;
  allow.allow_down = true;
  EXPECT_TRUE(SocketCanPort::open(kIface, allow));

  ASSERT_FALSE(iface.start()) << "start";
  ASSERT_TRUE(iface.is_up().value.value_or(false));
  SocketCanPort b = open_port();
  pass(port, b, make(0x2, 1));  // the old socket works again
}

TEST(VcanControl, BitTimingIsNotSupportedOnVcan) {
  const CanInterface iface(kIface);
  ASSERT_FALSE(iface.stop());
  const CanControlError e = iface.set_bitrate(500'000);
  EXPECT_TRUE(e);
  std::printf("vcan0 set_bitrate: %s\n", e.message.c_str());
  ASSERT_FALSE(iface.start());
  EXPECT_FALSE(iface.bit_timing());
}

}  // namespace
