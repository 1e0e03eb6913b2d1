// The SocketCAN driver's parts that need no CAN in the kernel: error messages for a missing,
// non-CAN or unsupported interface (the host kernel has no AF_CAN: EAFNOSUPPORT), frame
// conversion to and from struct can_frame / canfd_frame, filter translation (checked against the
// kernel's matching rule), and error-frame decoding. The real socket runs in the VM (tests/vm).
#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <string>

#include "hal/socketcan_interface.hpp"
#include "hal/socketcan_port.hpp"

namespace {

using namespace tjc::hal;

bool host_has_af_can() {
  const int s = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (s >= 0) {
    ::close(s);
    return true;
  }
  return errno != EAFNOSUPPORT;
}

// ---- Error messages
// ------------------------------------------------------------------------------

TEST(SocketCanErrors, NoAfCanSaysSoAndNamesEafnosupport) {
  const std::string m = can_socket_error(EAFNOSUPPORT);
  EXPECT_NE(m.find("no SocketCAN support"), std::string::npos) << m;
  EXPECT_NE(m.find("EAFNOSUPPORT"), std::string::npos) << m;
  EXPECT_NE(m.find("modprobe"), std::string::npos) << m;
}

TEST(SocketCanErrors, OpenOnAKernelWithoutCanReportsEafnosupport) {
  if (host_has_af_can()) GTEST_SKIP() << "this kernel has AF_CAN (the VM tests cover open)";
  const SocketCanOpenResult r = SocketCanPort::open("vcan0");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error.find("EAFNOSUPPORT"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("no SocketCAN support"), std::string::npos) << r.error;
}

TEST(SocketCanErrors, MissingInterfaceIsNamed) {
  const InterfaceQuery q = query_interface("tjcnosuch0");
  ASSERT_FALSE(q);
  EXPECT_NE(q.error.find("no network interface named 'tjcnosuch0'"), std::string::npos) << q.error;
  const std::string m = check_can_interface("tjcnosuch0", true);
  EXPECT_NE(m.find("tjcnosuch0"), std::string::npos) << m;
}

TEST(SocketCanErrors, BadNames) {
  EXPECT_NE(query_interface("").error.find("no CAN interface given"), std::string::npos);
  EXPECT_NE(query_interface("a_name_far_too_long_for_linux").error.find("too long"),
            std::string::npos);
  EXPECT_NE(query_interface("can/0").error.find("not a valid interface name"), std::string::npos);
  EXPECT_FALSE(SocketCanPort::open(""));
}

TEST(SocketCanErrors, LoopbackIsNotCan) {
  const InterfaceQuery q = query_interface("lo");
  ASSERT_TRUE(q) << q.error;
  EXPECT_FALSE(q.info->can);
  const std::string m = check_can_interface("lo", false);
  EXPECT_NE(m.find("'lo' is not a CAN interface (link type loopback"), std::string::npos) << m;
}

TEST(SocketCanErrors, InterfaceControlChecksTheInterfaceFirst) {
  const CanInterface missing("tjcnosuch0");
  EXPECT_NE(missing.set_bitrate(500'000).message.find("no network interface"), std::string::npos);
  EXPECT_NE(missing.state().error.message.find("no network interface"), std::string::npos);
  const CanInterface lo("lo");
  EXPECT_NE(lo.start().message.find("not a CAN interface"), std::string::npos);
  EXPECT_NE(lo.error_counters().error.message.find("not a CAN interface"), std::string::npos);
  EXPECT_FALSE(lo.bit_timing());
}

// ---- Frames
// --------------------------------------------------------------------------------------

CanFrame frame_of(uint32_t id, uint8_t length, bool extended = false, bool fd = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.fd = fd;
  f.length = length;
  for (uint8_t i = 0; i < length; ++i) f.data[i] = static_cast<uint8_t>(0xA0 + i);
  return f;
}

TEST(SocketCanFrames, ClassicStandardToCanFrame) {
  canfd_frame raw;
  const CanFrame f = frame_of(0x123, 8);
  ASSERT_EQ(to_socketcan(f, raw), CAN_MTU);
  can_frame c;
  std::memcpy(&c, &raw, sizeof c);  // struct can_frame is the first CAN_MTU bytes
  EXPECT_EQ(c.can_id, 0x123u);
  EXPECT_EQ(c.len, 8);
  EXPECT_EQ(c.len8_dlc, 0);
  EXPECT_EQ(c.data[0], 0xA0);
  EXPECT_EQ(c.data[7], 0xA7);
}

TEST(SocketCanFrames, ExtendedAndRemoteFlags) {
  canfd_frame raw;
  to_socketcan(frame_of(0x1ABCDE01, 2, true), raw);
  EXPECT_EQ(raw.can_id, 0x1ABCDE01u | CAN_EFF_FLAG);
  CanFrame r = frame_of(0x7FF, 4);
  r.remote = true;
  to_socketcan(r, raw);
  EXPECT_EQ(raw.can_id, 0x7FFu | CAN_RTR_FLAG);
  EXPECT_EQ(raw.len, 4);
  EXPECT_EQ(raw.data[0], 0);  // no data in a remote frame
}

TEST(SocketCanFrames, FdWithBitRateSwitch) {
  CanFrame f = frame_of(0x42, 64, false, true);
  f.brs = true;
  f.esi = true;  // ignored on send
  canfd_frame raw;
  ASSERT_EQ(to_socketcan(f, raw), CANFD_MTU);
  EXPECT_EQ(raw.len, 64);
  EXPECT_EQ(raw.flags, CANFD_BRS);
  EXPECT_EQ(raw.data[63], static_cast<uint8_t>(0xA0 + 63));
}

TEST(SocketCanFrames, RoundTrips) {
  std::array<CanFrame, 5> frames{frame_of(0, 0), frame_of(0x7FF, 8),
                                 frame_of(kCanExtIdMax, 3, true), frame_of(0x10, 12, false, true),
                                 frame_of(0x11, 48, true, true)};
  frames[3].brs = true;
  for (const CanFrame& f : frames) {
    canfd_frame raw;
    const std::size_t n = to_socketcan(f, raw);
    CanFrame back;
    back.timestamp_us = 77;
    ASSERT_TRUE(from_socketcan(raw, n, back));
    EXPECT_EQ(back.id, f.id);
    EXPECT_EQ(back.extended, f.extended);
    EXPECT_EQ(back.fd, f.fd);
    EXPECT_EQ(back.brs, f.brs);
    EXPECT_EQ(back.length, f.length);
    EXPECT_EQ(back.timestamp_us, 77u);
    for (uint8_t i = 0; i < f.length; ++i) EXPECT_EQ(back.data[i], f.data[i]);
  }
}

TEST(SocketCanFrames, ReceivedEsiAndRemote) {
  canfd_frame raw{};
  raw.can_id = 0x55;
  raw.len = 16;
  raw.flags = CANFD_ESI;
  CanFrame f;
  ASSERT_TRUE(from_socketcan(raw, CANFD_MTU, f));
  EXPECT_TRUE(f.esi);
  EXPECT_FALSE(f.brs);
  raw = {};
  raw.can_id = 0x66 | CAN_RTR_FLAG;
  raw.len = 2;
  ASSERT_TRUE(from_socketcan(raw, CAN_MTU, f));
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.length, 2);
  EXPECT_TRUE(f.payload().empty());
}

TEST(SocketCanFrames, FdLengthBetweenStepsIsPadded) {
  canfd_frame raw{};
  raw.can_id = 0x1;
  raw.len = 9;
  raw.data[8] = 0x99;
  raw.data[9] = 0x77;  // beyond len: must not leak into the frame
  CanFrame f;
  ASSERT_TRUE(from_socketcan(raw, CANFD_MTU, f));
  EXPECT_EQ(f.length, 12);
  EXPECT_EQ(f.data[8], 0x99);
  EXPECT_EQ(f.data[9], 0);
}

TEST(SocketCanFrames, RejectsWhatIsNotAFrame) {
  canfd_frame raw{};
  CanFrame f;
  raw.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  raw.len = CAN_ERR_DLC;
  EXPECT_FALSE(from_socketcan(raw, CAN_MTU, f));  // error frames become events
  raw = {};
  raw.len = 9;
  EXPECT_FALSE(from_socketcan(raw, CAN_MTU, f));  // classic > 8
  raw.len = 65;
  EXPECT_FALSE(from_socketcan(raw, CANFD_MTU, f));  // beyond 64
  raw.len = 8;
  EXPECT_FALSE(from_socketcan(raw, 10, f));  // neither MTU
}

// ---- Filters
// -------------------------------------------------------------------------------------

// The kernel's rule (net/can/af_can.c): (frame.can_id & mask) == (filter.can_id & mask).
bool kernel_accepts(const can_filter& k, const CanFrame& f) {
  canfd_frame raw;
  to_socketcan(f, raw);
  return (raw.can_id & k.can_mask) == (k.can_id & k.can_mask);
}

TEST(SocketCanFilters, Translation) {
  can_filter k{};
  ASSERT_TRUE(to_socketcan(CanFilter{0x123, kCanStdIdMax, false}, k));
  EXPECT_EQ(k.can_id, 0x123u);
  EXPECT_EQ(k.can_mask, kCanStdIdMax | CAN_EFF_FLAG);
  ASSERT_TRUE(to_socketcan(CanFilter{0x1000, 0xFFFFFFFF, true}, k));
  EXPECT_EQ(k.can_id, 0x1000u | CAN_EFF_FLAG);
  EXPECT_EQ(k.can_mask, kCanExtIdMax | CAN_EFF_FLAG);  // mask bits above 29 ignored
  EXPECT_FALSE(to_socketcan(CanFilter{0x800, kCanStdIdMax, false}, k));
  EXPECT_FALSE(to_socketcan(CanFilter{kCanExtIdMax + 1, 0, true}, k));
}

TEST(SocketCanFilters, KernelRuleMatchesTheConcept) {
  const std::array<CanFilter, 5> filters{
      CanFilter{0x123, kCanStdIdMax, false}, CanFilter{0x100, 0x700, false}, CanFilter{0, 0, false},
      CanFilter{0x123, kCanExtIdMax, true}, CanFilter{0, 0, true}};
  int checked = 0;
  for (const CanFilter& flt : filters) {
    can_filter k{};
    ASSERT_TRUE(to_socketcan(flt, k));
    for (uint32_t id : {0x000u, 0x100u, 0x123u, 0x1FFu, 0x223u, 0x7FFu}) {
      for (bool ext : {false, true}) {
        for (bool remote : {false, true}) {
          CanFrame f = frame_of(id, 1, ext);
          f.remote = remote;
          EXPECT_EQ(kernel_accepts(k, f), filter_accepts(flt, f))
              << "filter " << flt.id << "/" << flt.mask << (flt.extended ? " ext" : "") << " frame "
              << id << (ext ? " ext" : "") << (remote ? " rtr" : "");
          ++checked;
        }
      }
    }
  }
  EXPECT_EQ(checked, 5 * 6 * 4);
}

// ---- Error frames
// ---------------------------------------------------------------------------------

can_frame error_frame(canid_t classes, std::array<uint8_t, 8> data = {}) {
  can_frame f{};
  f.can_id = CAN_ERR_FLAG | classes;
  f.len = CAN_ERR_DLC;
  std::memcpy(f.data, data.data(), 8);
  return f;
}

TEST(SocketCanErrorFrames, PassiveWithCounters) {
  CanBusState state = CanBusState::error_active;
  CanErrorCounters counters{};
  std::array<CanEvent, kMaxEventsPerErrorFrame> ev{};
  const std::size_t n = decode_error_frame(
      error_frame(CAN_ERR_CRTL | CAN_ERR_CNT, {0, CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 130, 5}), 9,
      state, counters, ev);
  ASSERT_EQ(n, 1u);
  EXPECT_EQ(ev[0].kind, CanEventKind::state_changed);
  EXPECT_EQ(ev[0].state, CanBusState::error_passive);
  EXPECT_EQ(ev[0].counters.tx, 130);
  EXPECT_EQ(ev[0].counters.rx, 5);
  EXPECT_EQ(ev[0].timestamp_us, 9u);
  EXPECT_EQ(state, CanBusState::error_passive);
}

TEST(SocketCanErrorFrames, BusOffThenRestarted) {
  CanBusState state = CanBusState::error_passive;
  CanErrorCounters counters{200, 0};
  std::array<CanEvent, kMaxEventsPerErrorFrame> ev{};
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_BUSOFF), 1, state, counters, ev), 1u);
  EXPECT_EQ(ev[0].state, CanBusState::bus_off);
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_RESTARTED), 2, state, counters, ev), 1u);
  EXPECT_EQ(ev[0].kind, CanEventKind::state_changed);
  EXPECT_EQ(ev[0].state, CanBusState::error_active);
  EXPECT_EQ(counters.tx, 0);
}

TEST(SocketCanErrorFrames, ProtocolErrorsAndLostArbitration) {
  CanBusState state = CanBusState::error_active;
  CanErrorCounters counters{};
  std::array<CanEvent, kMaxEventsPerErrorFrame> ev{};
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR,
                                           {0, 0, CAN_ERR_PROT_STUFF, 0, 0, 0, 0, 0}),
                               0, state, counters, ev),
            1u);
  EXPECT_EQ(ev[0].kind, CanEventKind::bus_error);
  EXPECT_EQ(ev[0].error, CanErrorType::stuff);
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_PROT, {0, 0, 0, CAN_ERR_PROT_LOC_CRC_SEQ}), 0,
                               state, counters, ev),
            1u);
  EXPECT_EQ(ev[0].error, CanErrorType::crc);
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_ACK), 0, state, counters, ev), 1u);
  EXPECT_EQ(ev[0].error, CanErrorType::ack);
  ASSERT_EQ(decode_error_frame(error_frame(CAN_ERR_LOSTARB | CAN_ERR_CRTL,
                                           {3, CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_RX_WARNING}),
                               0, state, counters, ev),
            3u);
  EXPECT_EQ(ev[0].kind, CanEventKind::state_changed);
  EXPECT_EQ(ev[0].state, CanBusState::error_warning);
  EXPECT_EQ(ev[1].kind, CanEventKind::arbitration_lost);
  EXPECT_EQ(ev[2].kind, CanEventKind::rx_overflow);
}

}  // namespace
