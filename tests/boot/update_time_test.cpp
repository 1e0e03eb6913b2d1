// The update time of docs/FIRMWARE.md from the project's frame-time formula: a 64 KiB image on
// classic CAN at 1 Mbit/s, one update_status answer per update_data frame, plus DS8626's erase and
// program times for the F405's sectors 1-4. The worst case must stay inside the 10 s goal.
#include <gtest/gtest.h>

#include <cstdio>

#include "boot/image_header.hpp"
#include "hal/can_frame_time.hpp"
#include "protocol/protocol.hpp"

namespace tjc::boot {
namespace {

struct UpdateTime {
  uint32_t frames;
  double bus_s;
};

UpdateTime bus_time(uint32_t stream_bytes, bool fd) {
  const uint32_t per_frame = fd ? 61u : 5u;
  const uint32_t frames = (stream_bytes + per_frame - 1) / per_frame;
  const hal::CanFrameFormat format{false, fd, fd};
  const double data_us = hal::frame_time_us(
      hal::worst_case_frame_bits(
          fd ? protocol::UpdateData::kFdLength : protocol::UpdateData::kClassicLength, format),
      1'000'000, fd ? 5'000'000 : 0);
  const double status_us = hal::frame_time_us(
      hal::worst_case_frame_bits(protocol::UpdateStatus::kClassicLength, {}), 1'000'000, 0);
  return {frames, frames * (data_us + status_us) * 1e-6};
}

TEST(UpdateTime, SixtyFourKiBOnClassicCanIsInsideTenSeconds) {
  const uint32_t stream = kHeaderBytes + 64u * 1024u;
  const UpdateTime classic = bus_time(stream, false);
  EXPECT_EQ(classic.frames, 13210u);
  EXPECT_NEAR(classic.bus_s, 3.567, 0.001);  // 2 x 135 us a frame pair
  // DS8626 x32: sectors 1-3 (16 KiB) 250 / 500 ms, sector 4 (64 KiB) 550 / 1100 ms; a word
  // 16 / 100 us.
  const double words = stream / 4.0;
  const double typical = classic.bus_s + 3 * 0.25 + 0.55 + words * 16e-6;
  const double worst = classic.bus_s + 3 * 0.5 + 1.1 + words * 100e-6;
  EXPECT_LT(worst, 10.0);
  const UpdateTime fd = bus_time(stream, true);
  EXPECT_EQ(fd.frames, 1083u);
  EXPECT_NEAR(fd.bus_s, 0.33, 0.005);
  std::printf(
      "64 KiB update: classic %u frames, bus %.2f s, total typ %.1f s, worst %.1f s; "
      "FD %u frames, bus %.2f s\n",
      classic.frames, classic.bus_s, typical, worst, fd.frames, fd.bus_s);
}

}  // namespace
}  // namespace tjc::boot
