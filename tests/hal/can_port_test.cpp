// The CAN port interface's constexpr helpers: DLC <-> length at every step, FD length rounding,
// frame validation, filters, state from counters; and what the CanPort concept demands.
#include "hal/can_port.hpp"

#include <gtest/gtest.h>

#include <array>

namespace {

using namespace tjc::hal;

// ---- DLC and lengths ---------------------------------------------------------------------------

// ISO 11898-1: DLC -> bytes. Classic 9..15 mean 8; FD 9..15 mean 12..64.
constexpr std::array<uint8_t, 16> kFdLength{0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};

static_assert(dlc_to_length(0, false) == 0 && dlc_to_length(8, false) == 8);
static_assert(dlc_to_length(9, false) == 8 && dlc_to_length(15, false) == 8);
static_assert(dlc_to_length(9, true) == 12 && dlc_to_length(10, true) == 16);
static_assert(dlc_to_length(11, true) == 20 && dlc_to_length(12, true) == 24);
static_assert(dlc_to_length(13, true) == 32 && dlc_to_length(14, true) == 48);
static_assert(dlc_to_length(15, true) == 64);
static_assert(dlc_to_length(0x1F, true) == 64, "only the 4-bit field counts");
static_assert(length_to_dlc(0) == 0 && length_to_dlc(8) == 8 && length_to_dlc(9) == 9);
static_assert(length_to_dlc(12) == 9 && length_to_dlc(13) == 10 && length_to_dlc(64) == 15);
static_assert(length_to_dlc(65) == 15 && length_to_dlc(255) == 15);
static_assert(valid_fd_length(0) && valid_fd_length(8) && valid_fd_length(12));
static_assert(!valid_fd_length(9) && !valid_fd_length(63) && !valid_fd_length(65));
static_assert(round_up_fd_length(9) == 12 && round_up_fd_length(33) == 48);
static_assert(round_up_fd_length(64) == 64 && round_up_fd_length(200) == 64);

TEST(CanDlc, EveryCodeToLength) {
  for (uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(dlc_to_length(dlc, true), kFdLength[dlc]) << "FD DLC " << int{dlc};
    EXPECT_EQ(dlc_to_length(dlc, false), dlc <= 8 ? dlc : 8) << "classic DLC " << int{dlc};
  }
}

TEST(CanDlc, EveryLengthToCodeRoundsUp) {
  for (int len = 0; len <= 255; ++len) {
    const auto length = static_cast<uint8_t>(len);
    const uint8_t dlc = length_to_dlc(length);
    ASSERT_LT(dlc, 16);
    if (len > 64) {
      EXPECT_EQ(dlc, 15) << len;
      EXPECT_EQ(round_up_fd_length(length), 64) << len;
      EXPECT_FALSE(valid_fd_length(length)) << len;
      continue;
    }
    // The smallest code that holds the length.
    EXPECT_GE(kFdLength[dlc], len) << len;
    if (dlc > 0) {
      EXPECT_LT(kFdLength[dlc - 1], len) << len;
    }
    EXPECT_EQ(round_up_fd_length(length), kFdLength[dlc]) << len;
    const bool step = len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 ||
                      len == 48 || len == 64;
    EXPECT_EQ(valid_fd_length(length), step) << len;
    if (step) {
      EXPECT_EQ(dlc_to_length(dlc, true), len) << "exact at a step: " << len;
    }
  }
}

TEST(CanDlc, RoundTripAtEveryStep) {
  for (uint8_t dlc = 0; dlc < 16; ++dlc) {
    EXPECT_EQ(length_to_dlc(dlc_to_length(dlc, true)), dlc);
  }
}

// ---- Frames ------------------------------------------------------------------------------------

constexpr CanFrame frame(uint32_t id, uint8_t length, bool extended = false, bool fd = false) {
  CanFrame f;
  f.id = id;
  f.length = length;
  f.extended = extended;
  f.fd = fd;
  return f;
}

static_assert(validate_frame(frame(0x7FF, 8), false) == CanStatus::ok);
static_assert(validate_frame(frame(0x800, 8), false) == CanStatus::invalid_frame);
static_assert(validate_frame(frame(0x1FFF'FFFF, 0, true), false) == CanStatus::ok);
static_assert(validate_frame(frame(0x2000'0000, 0, true), false) == CanStatus::invalid_frame);
static_assert(validate_frame(frame(1, 9), true) == CanStatus::invalid_frame);
static_assert(validate_frame(frame(1, 12, false, true), true) == CanStatus::ok);
static_assert(validate_frame(frame(1, 12, false, true), false) == CanStatus::invalid_frame);

TEST(CanFrameValidation, ClassicLengthsAndFlags) {
  for (int len = 0; len <= 64; ++len) {
    const CanFrame f = frame(0x123, static_cast<uint8_t>(len));
    const CanStatus want = len <= 8 ? CanStatus::ok : CanStatus::invalid_frame;
    EXPECT_EQ(validate_frame(f, false), want) << len;
    EXPECT_EQ(validate_frame(f, true), want) << "a classic frame on an FD port: " << len;
  }
  CanFrame brs = frame(0x123, 8);
  brs.brs = true;
  EXPECT_EQ(validate_frame(brs, true), CanStatus::invalid_frame) << "BRS needs FD";
  CanFrame remote = frame(0x123, 8);
  remote.remote = true;
  EXPECT_EQ(validate_frame(remote, false), CanStatus::ok);
}

TEST(CanFrameValidation, FdLengthsAndFlags) {
  for (int len = 0; len <= 64; ++len) {
    const CanFrame f = frame(0x123, static_cast<uint8_t>(len), false, true);
    const CanStatus want =
        valid_fd_length(static_cast<uint8_t>(len)) ? CanStatus::ok : CanStatus::invalid_frame;
    EXPECT_EQ(validate_frame(f, true), want) << len;
    EXPECT_EQ(validate_frame(f, false), CanStatus::invalid_frame) << "FD on a classic port";
  }
  CanFrame remote = frame(0x123, 8, false, true);
  remote.remote = true;
  EXPECT_EQ(validate_frame(remote, true), CanStatus::invalid_frame) << "FD has no remote frames";
  CanFrame brs = frame(0x123, 64, true, true);
  brs.brs = true;
  brs.esi = true;  // receive-side flag, ignored on send
  EXPECT_EQ(validate_frame(brs, true), CanStatus::ok);
}

TEST(CanFrame, PayloadIsTheCarriedBytes) {
  CanFrame f = frame(1, 3);
  f.data = {1, 2, 3, 4};
  ASSERT_EQ(f.payload().size(), 3u);
  EXPECT_EQ(f.payload()[2], 3);
  f.remote = true;
  EXPECT_TRUE(f.payload().empty());
  f.remote = false;
  f.length = 200;  // invalid, but payload() stays inside the array
  EXPECT_EQ(f.payload().size(), 64u);
}

// ---- Filters -----------------------------------------------------------------------------------

static_assert(filter_accepts({0x123, kCanStdIdMax, false}, frame(0x123, 0)));
static_assert(!filter_accepts({0x123, kCanStdIdMax, false}, frame(0x123, 0, true)));

TEST(CanFilterMatch, ExactMaskedAndIdeBit) {
  const CanFilter exact{0x123, kCanStdIdMax, false};
  EXPECT_TRUE(filter_accepts(exact, frame(0x123, 8)));
  EXPECT_FALSE(filter_accepts(exact, frame(0x124, 8)));
  EXPECT_FALSE(filter_accepts(exact, frame(0x123, 8, true))) << "extended 0x123 is another id";

  const CanFilter range{0x100, 0x700, false};  // 0x100..0x1FF
  EXPECT_TRUE(filter_accepts(range, frame(0x100, 0)));
  EXPECT_TRUE(filter_accepts(range, frame(0x1FF, 0)));
  EXPECT_FALSE(filter_accepts(range, frame(0x200, 0)));
  EXPECT_FALSE(filter_accepts(range, frame(0x0FF, 0)));

  const CanFilter all_std{0, 0, false};
  EXPECT_TRUE(filter_accepts(all_std, frame(0x7FF, 0)));
  EXPECT_FALSE(filter_accepts(all_std, frame(0x7FF, 0, true)));

  const CanFilter ext{0x1800'0000, 0x1F00'0000, true};
  EXPECT_TRUE(filter_accepts(ext, frame(0x18AB'CDEF, 0, true)));
  EXPECT_FALSE(filter_accepts(ext, frame(0x19AB'CDEF, 0, true)));
  EXPECT_FALSE(filter_accepts(ext, frame(0x000, 0, false)));
}

TEST(CanFilterMatch, ListIsAnOrAndEmptyAcceptsAll) {
  const std::array<CanFilter, 2> list{CanFilter{0x10, kCanStdIdMax, false},
                                      CanFilter{0x20, kCanStdIdMax, false}};
  EXPECT_TRUE(filters_accept(list, frame(0x10, 0)));
  EXPECT_TRUE(filters_accept(list, frame(0x20, 0)));
  EXPECT_FALSE(filters_accept(list, frame(0x30, 0)));
  EXPECT_TRUE(filters_accept({}, frame(0x30, 0)));
  EXPECT_TRUE(filters_accept({}, frame(0x30, 0, true)));
}

TEST(CanFilterMatch, Validity) {
  EXPECT_TRUE(valid_filter({0x7FF, 0xFFFF'FFFF, false})) << "mask bits above the width ignored";
  EXPECT_FALSE(valid_filter({0x800, 0x7FF, false}));
  EXPECT_TRUE(valid_filter({0x1FFF'FFFF, 0, true}));
  EXPECT_FALSE(valid_filter({0x2000'0000, 0, true}));
}

// ---- State -------------------------------------------------------------------------------------

static_assert(state_from_counters({0, 0}) == CanBusState::error_active);
static_assert(state_from_counters({95, 95}) == CanBusState::error_active);
static_assert(state_from_counters({96, 0}) == CanBusState::error_warning);
static_assert(state_from_counters({0, 96}) == CanBusState::error_warning);
static_assert(state_from_counters({127, 127}) == CanBusState::error_warning);
static_assert(state_from_counters({128, 0}) == CanBusState::error_passive);
static_assert(state_from_counters({0, 128}) == CanBusState::error_passive);
static_assert(state_from_counters({255, 300}) == CanBusState::error_passive);
static_assert(state_from_counters({256, 0}) == CanBusState::bus_off);

TEST(CanNames, EveryEnumeratorHasOne) {
  EXPECT_STREQ(to_string(CanStatus::ok), "ok");
  EXPECT_STREQ(to_string(CanStatus::would_block), "would_block");
  EXPECT_STREQ(to_string(CanStatus::bus_off), "bus_off");
  EXPECT_STREQ(to_string(CanStatus::invalid_frame), "invalid_frame");
  EXPECT_STREQ(to_string(CanStatus::not_open), "not_open");
  EXPECT_STREQ(to_string(CanStatus::io_error), "io_error");
  EXPECT_STREQ(to_string(CanBusState::error_active), "error_active");
  EXPECT_STREQ(to_string(CanBusState::error_warning), "error_warning");
  EXPECT_STREQ(to_string(CanBusState::error_passive), "error_passive");
  EXPECT_STREQ(to_string(CanBusState::bus_off), "bus_off");
}

// ---- The concept -------------------------------------------------------------------------------

// The smallest thing that is a CanPort: what a fake in an application test looks like.
struct MinimalPort {
  CanStatus send(const CanFrame&) { return CanStatus::ok; }
  CanStatus receive(CanFrame&) { return CanStatus::would_block; }
  bool set_filters(std::span<const CanFilter>) { return true; }
  CanBusState state() const { return CanBusState::error_active; }
  CanErrorCounters error_counters() const { return {}; }
  bool poll_event(CanEvent&) { return false; }
  CanPortStats stats() const { return {}; }
  bool fd_enabled() const { return false; }
};
struct RecoverablePort : MinimalPort {
  bool recover() { return true; }
};
// state() not const: a const port could not report it.
struct NonConstState : MinimalPort {
  CanBusState state() { return CanBusState::error_active; }
};
// send() reporting bool instead of a CanStatus.
struct BoolSend : MinimalPort {
  bool send(const CanFrame&) { return true; }
};

static_assert(CanPort<MinimalPort>);
static_assert(!RecoverableCanPort<MinimalPort>);
static_assert(RecoverableCanPort<RecoverablePort>);
static_assert(!CanPort<NonConstState>);
static_assert(!CanPort<BoolSend>);
static_assert(!CanPort<int>);

}  // namespace
