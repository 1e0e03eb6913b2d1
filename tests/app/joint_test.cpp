// The joint application against a fake HAL: tick order, modes, commands, limits, faults.
#include "app/joint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using namespace tjc;
using app::Command;
using app::Mode;

// Devices that return what the test sets and record what the firmware does.
struct FakeHal {
  struct MotorEncoder {
    int32_t counts = 0;
    int reads = 0;
    int32_t read_counts() {
      ++reads;
      return counts;
    }
  } motor_encoder;
  struct LinkEncoder {
    uint32_t code = 0;
    uint32_t cpr = 1u << 19;
    uint32_t read_code() { return code; }
    uint32_t counts_per_rev() const { return cpr; }
  } link_encoder;
  struct TorqueSensor {
    int32_t code = 0;
    int32_t read_code() { return code; }
    int32_t full_scale_code() const { return 32767; }
  } torque_sensor;
  struct Drive {
    float last = 0;
    int applies = 0, disables = 0;
    float max = 0.3f;
    float apply(float nm) {
      ++applies;
      last = nm;
      return nm > max ? max : (nm < -max ? -max : nm);
    }
    void disable() {
      ++disables;
      last = 0;
    }
  } drive;
  struct Clock {
    uint64_t us = 0;
    uint64_t now_us() { return us; }
  } clock;
};
static_assert(hal::JointHal<FakeHal>);

app::JointConfig test_config() {
  app::JointConfig c;
  c.control.compensation = control::Compensation::dob;
  c.torque_sensor.nm_per_code = 50.0 / 32768.0;
  return c;
}

class JointTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(joint.configure(test_config())); }
  void command_mode(Mode m) { ASSERT_TRUE(joint.submit({Command::Kind::set_mode, m})); }
  FakeHal hal;
  app::Joint<FakeHal, float> joint{hal};
};

TEST_F(JointTest, StartsDisabledAndKeepsTheDriveOff) {
  joint.tick();
  EXPECT_EQ(joint.mode(), Mode::disabled);
  EXPECT_EQ(hal.drive.disables, 1);
  EXPECT_EQ(hal.drive.applies, 0);
  EXPECT_EQ(hal.motor_encoder.reads, 1) << "each tick reads the sensors once";
}

TEST_F(JointTest, TorqueModeCommandsTheDriveTowardsTheReference) {
  command_mode(Mode::torque);
  ASSERT_TRUE(joint.submit({Command::Kind::torque_setpoint, Mode::torque, 2.0f}));
  joint.tick();
  EXPECT_EQ(joint.mode(), Mode::torque);
  EXPECT_EQ(hal.drive.applies, 1);
  // Positive torque error with the joint at rest: a positive motor torque, kp * 2 Nm in the first
  // tick (plus one tick of integral), and the DOB at zero.
  const double kp = test_config().control.pi.kp, ki = test_config().control.pi.ki;
  EXPECT_NEAR(hal.drive.last, kp * 2.0 + ki * 1e-3 * 2.0, 1e-6);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 2.0f);
}

TEST_F(JointTest, CalibratesTheTorqueSensor) {
  hal.torque_sensor.code = 6554;  // 6554 * 50/32768 Nm
  joint.tick();
  EXPECT_NEAR(joint.telemetry().joint_torque_nm, 6554 * 50.0 / 32768.0, 1e-4);
}

TEST_F(JointTest, OutOfRangeAndNonFiniteSetpointsAreRejectedAndCounted) {
  command_mode(Mode::torque);
  joint.submit({Command::Kind::torque_setpoint, Mode::torque, 1.0f});
  joint.tick();
  joint.submit({Command::Kind::torque_setpoint, Mode::torque, 1e6f});
  joint.submit(
      {Command::Kind::torque_setpoint, Mode::torque, std::numeric_limits<float>::quiet_NaN()});
  joint.submit({Command::Kind::position_setpoint, Mode::position, 0, 100.0f, 0});
  joint.submit({Command::Kind::position_setpoint, Mode::position, 0, 0.1f, 50.0f});  // > 8 rad/s
  joint.submit({Command::Kind::position_setpoint, Mode::position, 0, 0.1f, 1.0f});   // fine
  joint.tick();
  EXPECT_EQ(joint.command_counters().accepted, 3u);
  EXPECT_EQ(joint.command_counters().rejected, 4u);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f) << "a rejected setpoint changes nothing";
}

TEST_F(JointTest, AFullQueueDropsAndCounts) {
  for (size_t i = 0; i < app::Joint<FakeHal, float>::kCommandQueueDepth; ++i) {
    ASSERT_TRUE(joint.submit({Command::Kind::torque_setpoint, Mode::torque, 0.5f}));
  }
  EXPECT_FALSE(joint.submit({Command::Kind::torque_setpoint, Mode::torque, 0.5f}));
  EXPECT_EQ(joint.command_counters().dropped, 1u);
}

TEST_F(JointTest, EncoderWrapAroundGivesTheTrueIncrement) {
  hal.motor_encoder.counts = std::numeric_limits<int32_t>::max() - 5;
  hal.link_encoder.code = (1u << 19) - 3;  // just below a full turn: -3 counts
  joint.tick();
  hal.motor_encoder.counts = std::numeric_limits<int32_t>::min() + 4;  // +10 counts across the wrap
  hal.link_encoder.code = 4;                                           // +7 counts across zero
  joint.tick();
  const double motor_rad = 10 * 2 * M_PI / 16384;
  EXPECT_NEAR(joint.telemetry().motor_angle_rad, motor_rad, 1e-6);
  EXPECT_NEAR(joint.telemetry().link_angle_rad, 4 * 2 * M_PI / (1 << 19), 1e-7);
}

TEST_F(JointTest, OverTorqueFaultsLatchesAndNeedsAnExplicitClear) {
  command_mode(Mode::torque);
  joint.tick();
  ASSERT_EQ(joint.mode(), Mode::torque);
  hal.torque_sensor.code = static_cast<int32_t>(46.0 / (50.0 / 32768.0));  // above 45 Nm
  joint.tick();
  EXPECT_EQ(joint.mode(), Mode::disabled);
  EXPECT_TRUE(joint.faults() & app::kFaultOverTorque);
  const int disables = hal.drive.disables;
  hal.torque_sensor.code = 0;
  command_mode(Mode::torque);  // refused while the fault is latched
  joint.tick();
  EXPECT_EQ(joint.mode(), Mode::disabled);
  EXPECT_GT(hal.drive.disables, disables);
  EXPECT_EQ(joint.command_counters().rejected, 1u);
  joint.submit({Command::Kind::clear_faults});
  command_mode(Mode::torque);
  joint.tick();
  EXPECT_EQ(joint.faults(), 0);
  EXPECT_EQ(joint.mode(), Mode::torque);
}

TEST_F(JointTest, TorqueSensorAtFullScaleIsAFault) {
  hal.torque_sensor.code = 32767;
  joint.tick();
  EXPECT_TRUE(joint.faults() & app::kFaultTorqueSensorRange);
}

TEST_F(JointTest, LinkBeyondTheAngleLimitsFaults) {
  app::JointConfig c = test_config();
  c.limits.max_angle_rad = 2.0;
  ASSERT_FALSE(joint.configure(c));
  hal.link_encoder.code = static_cast<uint32_t>(2.1 / (2 * M_PI) * (1 << 19));  // inside the margin
  joint.tick();
  EXPECT_EQ(joint.faults(), 0);
  hal.link_encoder.code = static_cast<uint32_t>(2.5 / (2 * M_PI) * (1 << 19));  // 2.5 > 2 + 0.2
  joint.tick();
  EXPECT_TRUE(joint.faults() & app::kFaultPositionLimit);
}

TEST_F(JointTest, PositionModeStartsHoldingWhereTheLinkIs) {
  hal.link_encoder.code = static_cast<uint32_t>(0.3 / (2 * M_PI) * (1 << 19));
  joint.tick();
  command_mode(Mode::position);
  joint.tick();
  EXPECT_NEAR(joint.telemetry().angle_ref_rad, 0.3, 1e-4);
  // Holding there with no gravity feed-forward: the PD asks for ~0 Nm.
  EXPECT_NEAR(joint.telemetry().torque_ref_nm, 0.0, 1e-3);
}

TEST_F(JointTest, FixedPointJointRunsTheSameLogic) {
  FakeHal h;
  app::Joint<FakeHal, control::Q16> fixed(h);
  ASSERT_FALSE(fixed.configure(test_config()));
  fixed.submit({Command::Kind::set_mode, Mode::torque});
  fixed.submit({Command::Kind::torque_setpoint, Mode::torque, 2.0f});
  fixed.tick();
  command_mode(Mode::torque);
  joint.submit({Command::Kind::torque_setpoint, Mode::torque, 2.0f});
  joint.tick();
  EXPECT_NEAR(h.drive.last, hal.drive.last, 1e-4);
}

TEST(JointConfigTest, InvalidConfigIsRejectedAndNamed) {
  FakeHal hal;
  app::Joint<FakeHal, float> joint(hal);
  app::JointConfig c = test_config();
  c.limits.max_angle_rad = -5;  // below min
  const control::ConfigError e = joint.configure(c);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "limits.max_angle_rad");
  joint.tick();  // an unconfigured joint does nothing at all
  EXPECT_EQ(hal.motor_encoder.reads, 0);
  c = test_config();
  c.control.dob.filter_time_constant_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_STREQ(joint.configure(c).field, "dob.filter_time_constant_s");
}

}  // namespace
