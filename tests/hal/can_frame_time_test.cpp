// Worst-case CAN frame lengths in bits and times, worked by hand (the bit layout is in
// hal/can_frame_time.hpp).
#include "hal/can_frame_time.hpp"

#include <gtest/gtest.h>

namespace {

using namespace tjc::hal;

constexpr CanFrame frame(uint8_t length, bool extended = false, bool fd = false, bool brs = false) {
  CanFrame f;
  f.id = extended ? 0x1234567u : 0x123u;
  f.length = length;
  f.extended = extended;
  f.fd = fd;
  f.brs = brs;
  return f;
}

// Standard data frame, 8 bytes: 44 + 64 = 108 bits before stuffing; the stuffable region SOF..CRC
// is 34 + 64 = 98 bits, worst case floor(97 / 4) = 24 stuff bits; plus 3 interframe: 135.
static_assert(worst_case_frame_bits(frame(8)).total() == 135);
// Standard, 0 bytes: 34 + floor(33 / 4) = 8 + 13 = 55.
static_assert(worst_case_frame_bits(frame(0)).total() == 55);
// Extended, 8 bytes: stuffable 54 + 64 = 118, floor(117 / 4) = 29, + 13 = 160.
static_assert(worst_case_frame_bits(frame(8, true)).total() == 160);
// Extended, 0 bytes: 54 + floor(53 / 4) = 13 + 13 = 80.
static_assert(worst_case_frame_bits(frame(0, true)).total() == 80);
// At 1 Mbit/s a bit is 1 us.
static_assert(frame_time_ns(frame(8), 1'000'000, 0) == 135'000);
static_assert(frame_time_ns(frame(8), 500'000, 0) == 270'000);
static_assert(frame_time_ns(frame(8), 125'000, 0) == 1'080'000);
static_assert(frame_time_ns(frame(8), 0, 0) == 0, "ideal bus");

TEST(CanFrameTime, ClassicStandardEveryLength) {
  for (uint8_t n = 0; n <= 8; ++n) {
    // 44 + 8n + 3 bits plus floor((34 + 8n - 1) / 4) worst-case stuff bits.
    const uint32_t expected = 44u + 8u * n + 3u + (34u + 8u * n - 1u) / 4u;
    const CanFrameBits bits = worst_case_frame_bits(frame(n));
    EXPECT_EQ(bits.nominal, expected) << int{n};
    EXPECT_EQ(bits.data, 0u);
  }
}

TEST(CanFrameTime, ClassicExtendedEveryLength) {
  for (uint8_t n = 0; n <= 8; ++n) {
    // 64 + 8n + 3 bits plus floor((54 + 8n - 1) / 4).
    const uint32_t expected = 64u + 8u * n + 3u + (54u + 8u * n - 1u) / 4u;
    EXPECT_EQ(worst_case_frame_bits(frame(n, true)).total(), expected) << int{n};
  }
}

TEST(CanFrameTime, RemoteFrameCarriesNoData) {
  CanFrame r = frame(8);
  r.remote = true;
  EXPECT_EQ(worst_case_frame_bits(r).total(), 55u);
}

TEST(CanFrameTime, FdWithAndWithoutBitRateSwitch) {
  // Standard FD, 8 bytes, BRS: arbitration 17 + 3 stuff bits (after bits 5, 9, 13; one after
  // bit 17, the BRS bit, is sent at the data rate) + tail 13 = 33 nominal; data phase 5 + 64 =
  // 69, dynamic stuff floor((17 + 69 - 1) / 4) = 21 of which 3 nominal, so 18; CRC field
  // 4 + 17 + 6 = 27: 69 + 18 + 27 = 114 at the data rate.
  EXPECT_EQ(worst_case_frame_bits(frame(8, false, true, true)).nominal, 33u);
  EXPECT_EQ(worst_case_frame_bits(frame(8, false, true, true)).data, 114u);
  // 16 bytes still has CRC17: data 133, stuff floor(149 / 4) - 3 = 34, CRC 27: 194.
  EXPECT_EQ(worst_case_frame_bits(frame(16, false, true, true)).data, 194u);
  // 20 bytes switches to CRC21: data 165, stuff floor(181 / 4) - 3 = 42, CRC 4 + 21 + 7 = 32: 239.
  EXPECT_EQ(worst_case_frame_bits(frame(20, false, true, true)).data, 239u);
  // 64 bytes: data 517, stuff floor(533 / 4) - 3 = 130, CRC 32: 679.
  const CanFrameBits fd64 = worst_case_frame_bits(frame(64, false, true, true));
  EXPECT_EQ(fd64.nominal, 33u);
  EXPECT_EQ(fd64.data, 679u);
  // Extended FD, 64 bytes: arbitration 36 + floor(34 / 4) = 8 + 13 = 57; data 517 +
  // (floor(552 / 4) - 8 = 130) + 32 = 679.
  const CanFrameBits ext64 = worst_case_frame_bits(frame(64, true, true, true));
  EXPECT_EQ(ext64.nominal, 57u);
  EXPECT_EQ(ext64.data, 679u);
  // Without BRS everything is nominal.
  const CanFrameBits slow = worst_case_frame_bits(frame(64, false, true, false));
  EXPECT_EQ(slow.nominal, 33u + 679u);
  EXPECT_EQ(slow.data, 0u);
  // 1 Mbit/s arbitration, 5 Mbit/s data: 33 us + 679 * 200 ns.
  EXPECT_EQ(frame_time_ns(frame(64, false, true, true), 1'000'000, 5'000'000), 168'800u);
  // No data bitrate configured: the data phase runs at the nominal rate.
  EXPECT_EQ(frame_time_ns(frame(64, false, true, true), 1'000'000, 0), 712'000u);
  EXPECT_EQ(frame_time_ns(frame(64, false, true, false), 1'000'000, 5'000'000), 712'000u);
}

TEST(CanFrameTime, FdDataBitsEveryPayloadLength) {
  // Data phase 5 + 8n + (floor((22 + 8n - 1) / 4) - 3) + 4 + CRC + fixed stuff bits, n padded.
  const CanFrameFormat fd{.extended = false, .fd = true, .brs = true};
  EXPECT_EQ(worst_case_frame_bits(0, fd).data, 34u);    // 5 + 0 + 2 + 4 + 17 + 6
  EXPECT_EQ(worst_case_frame_bits(12, fd).data, 154u);  // 5 + 96 + 26 + 4 + 17 + 6
  EXPECT_EQ(worst_case_frame_bits(32, fd).data, 359u);  // 5 + 256 + 66 + 4 + 21 + 7
  EXPECT_EQ(worst_case_frame_bits(9, fd).data, worst_case_frame_bits(12, fd).data);  // padded
  EXPECT_EQ(worst_case_frame_bits(33, fd).data, worst_case_frame_bits(48, fd).data);
  EXPECT_EQ(worst_case_frame_bits(65, fd).data, worst_case_frame_bits(64, fd).data);
  for (uint32_t n = 0; n <= 64; ++n) EXPECT_EQ(worst_case_frame_bits(n, fd).nominal, 33u) << n;
  // The payload-length form and the frame form agree.
  for (const int n : {0, 1, 8, 12, 16, 20, 24, 32, 48, 64}) {
    const auto length = static_cast<uint8_t>(n);
    EXPECT_EQ(worst_case_frame_bits(frame(length, false, true, true)).data,
              worst_case_frame_bits(length, fd).data)
        << n;
  }
}

TEST(CanFrameTime, MicrosecondsForBusLoad) {
  const CanFrameFormat fd{.extended = false, .fd = true, .brs = true};
  EXPECT_DOUBLE_EQ(frame_time_us(worst_case_frame_bits(8, {}), 1'000'000, 0), 135.0);
  EXPECT_DOUBLE_EQ(frame_time_us(worst_case_frame_bits(8, {}), 500'000, 0), 270.0);
  EXPECT_DOUBLE_EQ(frame_time_us(worst_case_frame_bits(0, {}), 250'000, 0), 220.0);
  EXPECT_DOUBLE_EQ(frame_time_us(worst_case_frame_bits(8, {}), 0, 0), 0.0);
  EXPECT_NEAR(frame_time_us(worst_case_frame_bits(0, fd), 1'000'000, 5'000'000), 39.8, 1e-9);
  EXPECT_NEAR(frame_time_us(worst_case_frame_bits(8, fd), 1'000'000, 5'000'000), 55.8, 1e-9);
  EXPECT_NEAR(frame_time_us(worst_case_frame_bits(64, fd), 1'000'000, 5'000'000), 168.8, 1e-9);
  EXPECT_NEAR(frame_time_us(worst_case_frame_bits(64, fd), 1'000'000, 2'000'000), 372.5, 1e-9);
  EXPECT_NEAR(frame_time_us(worst_case_frame_bits(20, fd), 500'000, 2'000'000), 185.5, 1e-9);
}

TEST(CanFrameTime, RoundsUpToWholeNanoseconds) {
  // 135 bits at 833 333 bit/s = 162 000.06 ns.
  EXPECT_EQ(frame_time_ns(frame(8), 833'333, 0), 162'001u);
}

}  // namespace
