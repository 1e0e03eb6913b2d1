// Frame-time helpers against values computed by hand (docs/PROTOCOL.md shows the arithmetic),
// and the spec's bus-load targets recomputed from the generated message table.
#include <gtest/gtest.h>

#include <array>
#include <cstddef>

#include "protocol/bus_timing.hpp"
#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

TEST(BusTiming, ClassicFrameBitsWithWorstCaseStuffing) {
  // 47 + 8n + floor((34 + 8n - 1) / 4)
  constexpr std::array<unsigned, 9> kBits = {55, 65, 75, 85, 95, 105, 115, 125, 135};
  for (std::size_t n = 0; n <= 8; ++n) EXPECT_EQ(classic_frame_bits(n), kBits[n]) << n;
  EXPECT_EQ(classic_frame_bits(9), 0u);
  EXPECT_DOUBLE_EQ(classic_frame_time_us(8, 1'000'000), 135.0);
  EXPECT_DOUBLE_EQ(classic_frame_time_us(8, 500'000), 270.0);
  EXPECT_DOUBLE_EQ(classic_frame_time_us(0, 250'000), 220.0);
  EXPECT_DOUBLE_EQ(classic_frame_time_us(8, 0), 0.0);
  static_assert(classic_frame_bits(8) == 135);
}

TEST(BusTiming, FdFrameTimeSplitsArbitrationAndDataPhase) {
  // Arbitration phase 33 bits; data phase 5 + 8n + (floor((22 + 8n - 1) / 4) - 3) + 4 + CRC + FSB.
  EXPECT_EQ(fd_arbitration_bits(12), 33u);
  EXPECT_EQ(fd_data_bits(0), 34u);               // 5 + 0 + 2 + 4 + 17 + 6
  EXPECT_EQ(fd_data_bits(8), 114u);              // 5 + 64 + 18 + 4 + 17 + 6
  EXPECT_EQ(fd_data_bits(12), 154u);             // 5 + 96 + 26 + 4 + 17 + 6
  EXPECT_EQ(fd_data_bits(16), 194u);             // 5 + 128 + 34 + 4 + 17 + 6
  EXPECT_EQ(fd_data_bits(20), 239u);             // 5 + 160 + 42 + 4 + 21 + 7
  EXPECT_EQ(fd_data_bits(32), 359u);             // 5 + 256 + 66 + 4 + 21 + 7
  EXPECT_EQ(fd_data_bits(64), 679u);             // 5 + 512 + 130 + 4 + 21 + 7
  EXPECT_EQ(fd_data_bits(9), fd_data_bits(12));  // padded to the next FD length
  EXPECT_EQ(fd_data_bits(33), fd_data_bits(48));
  EXPECT_EQ(fd_data_bits(65), 0u);
  EXPECT_NEAR(fd_frame_time_us(0, 1'000'000, 5'000'000), 39.8, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(8, 1'000'000, 5'000'000), 55.8, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(12, 1'000'000, 5'000'000), 63.8, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(32, 1'000'000, 5'000'000), 104.8, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(64, 1'000'000, 5'000'000), 168.8, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(64, 1'000'000, 2'000'000), 372.5, 1e-9);
  EXPECT_NEAR(fd_frame_time_us(20, 500'000, 2'000'000), 185.5, 1e-9);
  EXPECT_EQ(fd_frame_time_us(65, 1'000'000, 5'000'000), 0.0);
  EXPECT_EQ(fd_frame_time_us(8, 0, 5'000'000), 0.0);
}

TEST(BusTiming, FdLengths) {
  for (std::size_t n = 0; n <= 64; ++n) {
    const std::size_t p = fd_padded_length(n);
    EXPECT_GE(p, n);
    EXPECT_TRUE(is_fd_length(p)) << n;
    EXPECT_EQ(is_fd_length(n), p == n) << n;
  }
  EXPECT_EQ(fd_padded_length(29), 32u);
  EXPECT_EQ(fd_padded_length(65), 0u);
}

double percent_per_period(double us) {
  return 100.0 * us * kBusLoadTargets.rate_hz / 1e6;
}

TEST(BusLoad, ClassicPerJointMeetsTheTarget) {
  // Per joint at 1 kHz: its telemetry_fast frame + its share of one torque_group frame.
  const MessageInfo* cmd = find_message(kBusLoadTargets.command_function);
  const MessageInfo* tel = find_message(kBusLoadTargets.telemetry_function);
  ASSERT_NE(cmd, nullptr);
  ASSERT_NE(tel, nullptr);
  EXPECT_EQ(cmd->function, TorqueGroup::kFunction);
  const double bits = classic_frame_bits(tel->classic_length) +
                      classic_frame_bits(cmd->classic_length) /
                          static_cast<double>(TorqueGroup::kTorqueNmClassicCount);
  const double load = percent_per_period(bits * 1e6 / kBusLoadTargets.classic_bitrate);
  EXPECT_DOUBLE_EQ(bits, 125.0 + 135.0 / 4.0);
  EXPECT_NEAR(load, 15.875, 1e-9);
  EXPECT_LE(load, kBusLoadTargets.classic_target_percent);
  // Without the grouped frame the target is out of reach: a torque_setpoint per joint.
  const double single =
      classic_frame_bits(tel->classic_length) + classic_frame_bits(TorqueSetpoint::kClassicLength);
  EXPECT_GT(percent_per_period(single), kBusLoadTargets.classic_target_percent);
}

TEST(BusLoad, FdSixJointsMeetTheTarget) {
  const MessageInfo* cmd = find_message(kBusLoadTargets.command_function);
  const MessageInfo* tel = find_message(kBusLoadTargets.telemetry_function);
  const unsigned joints = kBusLoadTargets.fd_joints;
  const std::size_t frames =
      (joints + TorqueGroup::kTorqueNmCount - 1) / TorqueGroup::kTorqueNmCount;
  const uint32_t arb = kBusLoadTargets.fd_arbitration_bitrate;
  const uint32_t data = kBusLoadTargets.fd_data_bitrate;
  const double us = static_cast<double>(frames) * fd_frame_time_us(cmd->fd_length, arb, data) +
                    joints * fd_frame_time_us(tel->fd_length, arb, data);
  EXPECT_EQ(frames, 1u);
  EXPECT_NEAR(us, 71.8 + 6 * 63.8, 1e-9);
  EXPECT_NEAR(percent_per_period(us), 45.46, 1e-9);
  EXPECT_LE(percent_per_period(us), kBusLoadTargets.fd_target_percent);
}

TEST(BusLoad, FdSixJointsWithEverythingPeriodicStayWithinTheTarget) {
  // Also telemetry_slow, the joints' heartbeats and the host's, at their nominal rates.
  const uint32_t arb = kBusLoadTargets.fd_arbitration_bitrate;
  const uint32_t data = kBusLoadTargets.fd_data_bitrate;
  const double joints = kBusLoadTargets.fd_joints;
  const auto us_per_s = [&](std::size_t length, double frames_per_s) {
    return fd_frame_time_us(length, arb, data) * frames_per_s;
  };
  const double us = us_per_s(TorqueGroup::kFdLength, TorqueGroup::kRateHz) +
                    us_per_s(HostHeartbeat::kFdLength, HostHeartbeat::kRateHz) +
                    us_per_s(TelemetryFast::kFdLength, joints * TelemetryFast::kRateHz) +
                    us_per_s(TelemetrySlow::kFdLength, joints * TelemetrySlow::kRateHz) +
                    us_per_s(Heartbeat::kFdLength, joints * Heartbeat::kRateHz);
  EXPECT_LE(100.0 * us / 1e6, kBusLoadTargets.fd_target_percent);
}

}  // namespace
