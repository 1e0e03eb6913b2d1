// The SIL samples like the board: each sensor's sample delay and the drive's set-value delay,
// in whole control ticks, show up as exactly that many ticks of lag, and 0 reads the plant as it
// is (the SIL before the delays existed).

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "sim_hal/sensor_models.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::sim {
namespace {

TEST(DelayLine, HandsBackTheValueDelayPushesAgoStartingFromTheInitialValue) {
  DelayLine<int> line(-1);
  for (int d = 0; d <= DelayLine<int>::kMaxDelayTicks; ++d) EXPECT_EQ(line.at(d), -1);
  for (int k = 0; k < 40; ++k) {
    line.push(k);
    for (int d = 0; d <= DelayLine<int>::kMaxDelayTicks; ++d) {
      EXPECT_EQ(line.at(d), k >= d ? k - d : -1) << "k " << k << " delay " << d;
    }
  }
}

struct Readings {
  int32_t motor_counts;
  uint32_t link_code;
  int32_t torque_code;
};

// A joint driven by a torque that changes every tick (so every tick's readings differ), no noise.
SilJointParams moving_joint(int sensor_delay, int drive_delay) {
  SilJointParams p;
  p.torque_sensor.noise_std_nm = 0.0;
  p.motor_encoder.delay_ticks = sensor_delay;
  p.link_encoder.delay_ticks = sensor_delay;
  p.torque_sensor.delay_ticks = sensor_delay;
  p.drive.delay_ticks = drive_delay;
  return p;
}
float command_at(int k) {
  return 0.05f + 0.002f * static_cast<float>(k % 50);
}

std::vector<Readings> run(const SilJointParams& p, int ticks) {
  SilJoint joint(p);
  std::vector<Readings> r;
  for (int k = 0; k < ticks; ++k) {
    r.push_back({joint.hal.motor_encoder.read_counts(), joint.hal.link_encoder.read_code(),
                 joint.hal.torque_sensor.read_code()});
    (void)joint.hal.drive.apply(command_at(k));
    joint.advance();
  }
  return r;
}

TEST(SilSampleDelay, NTicksOfDelayAreNTicksOfLagOnEverySensor) {
  constexpr int kTicks = 200;
  const std::vector<Readings> fresh = run(moving_joint(0, 1), kTicks);
  // The run moves: readings at different ticks differ, so a lag cannot pass by accident.
  ASSERT_NE(fresh[100].motor_counts, fresh[101].motor_counts);
  ASSERT_NE(fresh[100].link_code, fresh[101].link_code);
  ASSERT_NE(fresh[100].torque_code, fresh[101].torque_code);
  for (const int n : {1, 2, 5, kMaxSampleDelayTicks}) {
    const std::vector<Readings> late = run(moving_joint(n, 1), kTicks);
    for (int k = 0; k < kTicks; ++k) {
      const Readings& want = fresh[static_cast<size_t>(k >= n ? k - n : 0)];
      const Readings& got = late[static_cast<size_t>(k)];
      EXPECT_EQ(got.motor_counts, want.motor_counts) << "delay " << n << " tick " << k;
      EXPECT_EQ(got.link_code, want.link_code) << "delay " << n << " tick " << k;
      EXPECT_EQ(got.torque_code, want.torque_code) << "delay " << n << " tick " << k;
    }
  }
}

TEST(SilSampleDelay, ZeroReadsThePlantAsItIsWithTheSensorsOwnNoise) {
  SilJointParams p;  // the defaults: no sample delay, noise on
  ASSERT_EQ(p.torque_sensor.delay_ticks, 0);
  ASSERT_GT(p.torque_sensor.noise_std_nm, 0.0);
  SilJoint joint(p);
  const MotorEncoderModel motor(p.motor_encoder);
  const LinkEncoderModel link(p.link_encoder);
  TorqueSensorModel torque(p.torque_sensor, p.seed);  // the same stream as the joint's sensor
  for (int k = 0; k < 100; ++k) {
    const PlantState& x = joint.plant().state();
    EXPECT_EQ(joint.hal.motor_encoder.read_counts(), motor.counts(x.motor_angle_rad));
    EXPECT_EQ(joint.hal.link_encoder.read_code(), link.code(x.link_angle_rad));
    EXPECT_EQ(joint.hal.torque_sensor.read_code(), torque.sample(joint.plant().joint_torque_nm()));
    (void)joint.hal.drive.apply(command_at(k));
    joint.advance();
    // Between ticks a state set from outside shows at the next read (no history in the way).
    if (k == 50) {
      PlantState moved = joint.plant().state();
      moved.motor_angle_rad += 1.0;
      joint.plant().set_state(moved);
    }
  }
}

TEST(SilSampleDelay, DriveDelayOfNTicksShiftsThePlantsResponseByN) {
  // From rest (q = 0: gravity holds no torque there), zero torque keeps the plant at rest, so a
  // drive N ticks late gives the same trajectory N ticks later.
  constexpr int kTicks = 120;
  auto trajectory = [](int drive_delay) {
    SilJoint joint(moving_joint(0, drive_delay));
    std::vector<int32_t> counts;
    for (int k = 0; k < kTicks; ++k) {
      counts.push_back(joint.hal.motor_encoder.read_counts());
      (void)joint.hal.drive.apply(command_at(k));
      joint.advance();
    }
    return counts;
  };
  const std::vector<int32_t> direct = trajectory(0);
  ASSERT_NE(direct[kTicks - 1], direct[0]);
  for (const int n : {1, 3}) {
    const std::vector<int32_t> late = trajectory(n);
    for (int k = 0; k < kTicks; ++k) {
      EXPECT_EQ(late[static_cast<size_t>(k)],
                k >= n ? direct[static_cast<size_t>(k - n)] : direct[0])
          << "drive delay " << n << " tick " << k;
    }
  }
}

TEST(SilSampleDelay, ValidatedOnEverySensor) {
  for (const int bad : {-1, kMaxSampleDelayTicks + 1}) {
    MotorEncoderParams m;
    m.delay_ticks = bad;
    LinkEncoderParams l;
    l.delay_ticks = bad;
    TorqueSensorParams t;
    t.delay_ticks = bad;
    for (const ParamErrors& e : {validate(m), validate(l), validate(t)}) {
      ASSERT_EQ(e.size(), 1u) << bad;
      EXPECT_EQ(e[0].field, "delay_ticks");
      EXPECT_EQ(e[0].value, bad);
    }
  }
  MotorEncoderParams m;
  m.delay_ticks = kMaxSampleDelayTicks;
  EXPECT_TRUE(validate(m).empty());
}

}  // namespace
}  // namespace tjc::sim
