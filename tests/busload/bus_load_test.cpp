// The bus-load calculator against the protocol's two targets, recomputed by hand from the frame
// lengths (docs/PROTOCOL.md, "Bus load: the calculation"):
//   classic, n bytes: 47 + 8n + floor((34 + 8n - 1) / 4) bits
//     n = 1: 47 + 8 + 10 = 65   4: 47 + 32 + 16 = 95   7: 47 + 56 + 22 = 125   8: 47 + 64 + 24 =
//     135
//   CAN FD at 1/5 Mbit/s: 33 bits at 1 Mbit/s + data bits at 5 Mbit/s, data bits
//     5 + 8n + (floor((22 + 8n - 1) / 4) - 3) + 4 + 17 + 6 (n <= 16)
//     n = 1: 5 + 8 + 4 + 27 = 44 -> 41.8 us     4: 5 + 32 + 10 + 27 = 74 -> 47.8 us
//     n = 12: 5 + 96 + 26 + 27 = 154 -> 63.8 us  16: 5 + 128 + 34 + 27 = 194 -> 71.8 us
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "bus_load.hpp"

namespace {

using namespace tjc::busload;

Report must_compute(const BusConfig& c) {
  const ComputeResult r = compute(c);
  EXPECT_TRUE(r) << r.error;
  return r ? *r.report : Report{};
}

const StreamLoad& load_of(const Report& r, const std::string& message) {
  for (const StreamLoad& s : r.streams) {
    if (s.message == message) return s;
  }
  ADD_FAILURE() << "no stream " << message;
  static const StreamLoad none{};
  return none;
}

std::string error_of(const BusConfig& c) {
  const ComputeResult r = compute(c);
  EXPECT_FALSE(r);
  return r.error;
}

TEST(BusLoad, ClassicPerJointPairMeetsTheTarget) {
  // Per joint at 1 kHz: telemetry_fast (7 bytes, 125 bits) + 1/4 torque_group (8 bytes, 135
  // bits) = 158.75 bits per ms at 1 Mbit/s = 15.875 % <= 16 %.
  const Report r = must_compute(default_config(1, false));
  EXPECT_EQ(load_of(r, "telemetry_fast").bits_per_frame, 125u);
  EXPECT_EQ(load_of(r, "torque_group").bits_per_frame, 135u);
  EXPECT_EQ(load_of(r, "torque_group").joints_per_frame, 4);
  ASSERT_EQ(r.targets.size(), 1u);
  EXPECT_NEAR(r.targets[0].percent, (125.0 + 135.0 / 4.0) * 1000.0 / 1e4, 1e-9);
  EXPECT_NEAR(r.targets[0].percent, 15.875, 1e-9);
  EXPECT_DOUBLE_EQ(r.targets[0].limit_percent, 16.0);
  EXPECT_TRUE(r.targets[0].met);
  // The whole bus of one joint: a torque_group frame of its own, and the slower messages:
  // 135*1000 + host_heartbeat 65*20 + 125*1000 + telemetry_slow 135*100 + heartbeat 95*10
  // = 135000 + 1300 + 125000 + 13500 + 950 = 275750 us/s = 27.575 %.
  EXPECT_NEAR(r.total_us_per_s, 275750.0, 1e-6);
  EXPECT_NEAR(r.total_percent, 27.575, 1e-9);
  EXPECT_DOUBLE_EQ(r.total_frames_per_s, 1000 + 20 + 1000 + 100 + 10);
}

TEST(BusLoad, ClassicTargetNeedsTheGroupedFrame) {
  // One torque_setpoint (3 bytes: 47 + 24 + floor(57/4) = 85 bits) per joint instead: 21 %.
  BusConfig c = default_config(1, false);
  c.streams = {{"torque_setpoint", 1000, Scope::per_joint, 1},
               {"telemetry_fast", 1000, Scope::per_joint, 1}};
  const Report r = must_compute(c);
  EXPECT_NEAR(r.total_percent, (85.0 + 125.0) / 10.0, 1e-9);
  EXPECT_TRUE(r.targets.empty());  // the target is about the grouped command
}

TEST(BusLoad, FdSixJointsMeetTheTarget) {
  // 1 x torque_group (16 bytes, 71.8 us) + 6 x telemetry_fast (12 bytes, 63.8 us) per ms
  // = 71.8 + 382.8 = 454.6 us = 45.46 % <= 50 %.
  const Report r = must_compute(default_config(6, true));
  const StreamLoad& cmd = load_of(r, "torque_group");
  EXPECT_EQ(cmd.payload_bytes, 16u);
  EXPECT_EQ(cmd.arbitration_bits, 33u);
  EXPECT_EQ(cmd.data_bits, 194u);
  EXPECT_NEAR(cmd.us_per_frame, 71.8, 1e-9);
  EXPECT_DOUBLE_EQ(cmd.frames_per_s, 1000.0);  // 6 joints, 8 per frame: one frame
  EXPECT_NEAR(load_of(r, "telemetry_fast").us_per_frame, 63.8, 1e-9);
  ASSERT_EQ(r.targets.size(), 1u);
  EXPECT_NEAR(r.targets[0].percent, (71.8 + 6 * 63.8) / 10.0, 1e-9);
  EXPECT_NEAR(r.targets[0].percent, 45.46, 1e-9);
  EXPECT_DOUBLE_EQ(r.targets[0].limit_percent, 50.0);
  EXPECT_TRUE(r.targets[0].met);
  // Everything periodic: + host_heartbeat 41.8*20 + telemetry_slow 63.8*600 + heartbeat 47.8*60
  // = 454600 + 836 + 38280 + 2868 = 496584 us/s = 49.6584 %, still within 50 %.
  EXPECT_NEAR(r.total_us_per_s, 496584.0, 1e-6);
  EXPECT_NEAR(r.total_percent, 49.6584, 1e-9);
  EXPECT_LE(r.total_percent, 50.0);
}

TEST(BusLoad, OnlyFastIsThePair) {
  const Report r = must_compute(BusConfig{6, true, 1e6, 5e6, default_streams(true, true)});
  ASSERT_EQ(r.streams.size(), 2u);
  EXPECT_NEAR(r.total_percent, 45.46, 1e-9);
}

TEST(BusLoad, TargetsApplyOnlyToTheirConfiguration) {
  EXPECT_TRUE(must_compute(default_config(5, true)).targets.empty());  // FD target: 6 joints
  BusConfig c = default_config(1, false);
  c.arbitration_bitrate = 500000;
  EXPECT_TRUE(must_compute(c).targets.empty());
  c = default_config(1, false);
  ASSERT_FALSE(set_rate(c, "telemetry_fast", 500));
  EXPECT_TRUE(must_compute(c).targets.empty());  // the targets are at 1 kHz
}

TEST(BusLoad, ScalesLinearlyWithRate) {
  BusConfig c = default_config(4, false);
  const Report base = must_compute(c);
  for (Stream& s : c.streams) s.rate_hz *= 2.5;
  const Report faster = must_compute(c);
  EXPECT_NEAR(faster.total_us_per_s, 2.5 * base.total_us_per_s, 1e-6);
  EXPECT_NEAR(faster.total_frames_per_s, 2.5 * base.total_frames_per_s, 1e-9);
}

TEST(BusLoad, ScalesLinearlyWithJoints) {
  // Per-joint streams scale exactly; the grouped frame by whole groups (4 -> 8 joints: 1 -> 2).
  for (const bool fd : {false, true}) {
    const int group = fd ? 8 : 4;
    const Report one = must_compute(BusConfig{group, fd, 1e6, 5e6, default_streams(fd, true)});
    const Report three =
        must_compute(BusConfig{3 * group, fd, 1e6, 5e6, default_streams(fd, true)});
    EXPECT_NEAR(three.total_us_per_s, 3.0 * one.total_us_per_s, 1e-6) << fd;
  }
  // Classic, 4 joints: 135*1000 + 65*20 + 4*(125*1000 + 135*100 + 95*10) = 694100 -> 69.41 %
  // (docs/PROTOCOL.md: 69.4); 6 joints: 2*135000 + 1300 + 6*139450 = 1108000 -> 110.8 %.
  EXPECT_NEAR(must_compute(default_config(4, false)).total_percent, 69.41, 1e-9);
  EXPECT_NEAR(must_compute(default_config(6, false)).total_percent, 110.8, 1e-9);
  // The per-bus host heartbeat does not scale.
  EXPECT_DOUBLE_EQ(load_of(must_compute(default_config(12, true)), "host_heartbeat").frames_per_s,
                   20.0);
}

TEST(BusLoad, RejectsBadInputsWithAMessage) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  BusConfig c = default_config(1, false);
  c.streams.push_back({"telemetry_fats", 1000, Scope::per_joint, 1});
  EXPECT_NE(error_of(c).find("unknown message 'telemetry_fats'"), std::string::npos);

  for (const double rate : {0.0, -10.0, nan}) {
    c = default_config(1, false);
    c.streams[0].rate_hz = rate;
    EXPECT_NE(error_of(c).find("rate of torque_group must be positive"), std::string::npos);
  }
  for (const double bitrate : {0.0, -1e6, 1.5, 1e10, nan}) {
    c = default_config(1, false);
    c.arbitration_bitrate = bitrate;
    EXPECT_NE(error_of(c).find("classic bit rate must be a positive whole number"),
              std::string::npos);
    c = default_config(1, true);
    c.data_bitrate = bitrate;
    EXPECT_NE(error_of(c).find("data bit rate must be a positive whole number"), std::string::npos);
  }
  c = default_config(1, false);
  c.data_bitrate = 0;  // ignored on classic CAN
  EXPECT_TRUE(compute(c));

  for (const int joints : {0, -1, 64}) {
    EXPECT_NE(error_of(default_config(joints, false)).find("joints must be 1..63"),
              std::string::npos);
  }
  c = default_config(1, false);
  c.streams[0].group_size = 0;
  EXPECT_NE(error_of(c).find("group size of torque_group"), std::string::npos);
  c.streams = {};
  EXPECT_NE(error_of(c).find("no streams"), std::string::npos);
  c.streams = default_streams(false);
  c.streams.push_back(c.streams[0]);
  EXPECT_NE(error_of(c).find("listed twice"), std::string::npos);
}

TEST(BusLoad, SetRateChangesOrAdds) {
  BusConfig c = default_config(1, false);
  ASSERT_FALSE(set_rate(c, "telemetry_slow", 200));
  // position_setpoint (8 bytes, 135 bits) added per joint at 250 Hz: +3.375 %.
  ASSERT_FALSE(set_rate(c, "position_setpoint", 250));
  const Report r = must_compute(c);
  EXPECT_NEAR(load_of(r, "telemetry_slow").percent, 135.0 * 200 / 1e4, 1e-9);
  EXPECT_NEAR(load_of(r, "position_setpoint").percent, 3.375, 1e-9);
  EXPECT_NEAR(r.total_percent, 27.575 + 1.35 + 3.375, 1e-9);

  const auto unknown = set_rate(c, "nope", 10);
  ASSERT_TRUE(unknown);
  EXPECT_NE(unknown->find("unknown message 'nope'"), std::string::npos);
  const auto zero = set_rate(c, "heartbeat", 0);
  ASSERT_TRUE(zero);
  EXPECT_NE(zero->find("must be positive"), std::string::npos);
}

}  // namespace
