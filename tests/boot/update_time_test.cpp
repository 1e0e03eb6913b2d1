// The update time of docs/FIRMWARE.md from the project's frame-time formula: a 64 KiB image on
// classic CAN at 1 Mbit/s, one update_status answer per update_data frame, plus DS8626's erase and
// program times for the F405's sectors 1-4. With a window of W frames in flight, a frame's round
// trip (its frame, its program, its answer, the host's turn-around) overlaps the W - 1 others: a
// frame costs max(data + status, round trip / W). The worst case must stay inside the 10 s goal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "boot/image_header.hpp"
#include "hal/can_frame_time.hpp"
#include "protocol/protocol.hpp"
#include "updater.hpp"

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

// The stream's time with `window` frames in flight: each frame's program (1.25 words on classic,
// 15.25 on FD) at `word_us`, the host's turn-around `host_us` from an answer to the next frame.
double stream_s(const UpdateTime& t, uint32_t window, bool fd, double word_us, double host_us) {
  const double pair_us = t.bus_s * 1e6 / t.frames;
  const double round_trip_us = pair_us + (fd ? 61 : 5) / 4.0 * word_us + host_us;
  return t.frames * std::max(pair_us, round_trip_us / window) * 1e-6;
}

TEST(UpdateTime, SixtyFourKiBOnClassicCanIsInsideTenSeconds) {
  const uint32_t stream = kHeaderBytes + 64u * 1024u;
  const UpdateTime classic = bus_time(stream, false);
  EXPECT_EQ(classic.frames, 13210u);
  EXPECT_NEAR(classic.bus_s, 3.567, 0.001);  // 2 x 135 us a frame pair
  // DS8626 x32: sectors 1-3 (16 KiB) 250 / 500 ms, sector 4 (64 KiB) 550 / 1100 ms; a word
  // 16 / 100 us. The host: 0.2 ms typical turn-around, 1 ms worst (a USB adapter's frame).
  const uint32_t window = update::Options{}.window;
  EXPECT_EQ(window, 3u);  // bxCAN's FIFO depth: docs/FIRMWARE.md "CAN flow on bxCAN"
  const double typical = 3 * 0.25 + 0.55 + stream_s(classic, window, false, 16, 200);
  const double worst = 3 * 0.5 + 1.1 + stream_s(classic, window, false, 100, 1000);
  EXPECT_NEAR(typical, 1.3 + classic.bus_s, 0.001);                         // the bus is the limit
  EXPECT_NEAR(worst, 2.6 + 13210 * (270 + 125 + 1000) / 3.0 * 1e-6, 0.01);  // the round trip
  EXPECT_LT(worst, 10.0);
  // One frame at a time would miss the goal: the window is what keeps the bus busy.
  EXPECT_GT(3 * 0.5 + 1.1 + stream_s(classic, 1, false, 100, 1000), 10.0);
  const UpdateTime fd = bus_time(stream, true);
  EXPECT_EQ(fd.frames, 1083u);
  EXPECT_NEAR(fd.bus_s, 0.33, 0.005);
  std::printf(
      "64 KiB update, window %u: classic %u frames, bus %.2f s, total typ %.1f s, worst %.1f s; "
      "FD %u frames, bus %.2f s\n",
      window, classic.frames, classic.bus_s, typical, worst, fd.frames, fd.bus_s);
}

}  // namespace
}  // namespace tjc::boot
