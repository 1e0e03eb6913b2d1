// The spec's bus-load targets recomputed from the generated message table with the project's
// one frame-time formula (hal/can_frame_time.hpp; docs/PROTOCOL.md shows the arithmetic).
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>

#include "hal/can_frame_time.hpp"
#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

uint32_t classic_frame_bits(std::size_t payload_bytes) {
  return tjc::hal::worst_case_frame_bits(static_cast<uint32_t>(payload_bytes), {}).total();
}

// An FD frame with bit-rate switch, 11-bit identifier.
double fd_frame_time_us(std::size_t payload_bytes, uint32_t arbitration_bps, uint32_t data_bps) {
  const tjc::hal::CanFrameFormat fd{.extended = false, .fd = true, .brs = true};
  return tjc::hal::frame_time_us(
      tjc::hal::worst_case_frame_bits(static_cast<uint32_t>(payload_bytes), fd), arbitration_bps,
      data_bps);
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
