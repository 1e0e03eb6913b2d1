// The joint application against a fake HAL: tick order, modes, commands, limits, faults.
#include "app/joint.hpp"
#include "fake_hal.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace {

using namespace tjc;
using app::Command;
using app::ControlMode;
using app::DriveState;

using test::FakeHal;

app::JointConfig test_config() {
  app::JointConfig c;
  c.control.compensation = control::Compensation::dob;
  c.torque_sensor.nm_per_code = 50.0 / 32768.0;
  return test::without_model_checks(c);
}

class JointTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_FALSE(joint.configure(test_config())); }
  void send(Command::Kind k) { ASSERT_TRUE(joint.submit({k})); }
  void select(ControlMode m) { ASSERT_TRUE(joint.submit({Command::Kind::select_mode, m})); }
  void torque(float nm) {
    Command c{Command::Kind::torque_setpoint};
    c.torque_nm = nm;
    c.sequence = ++sequence;
    ASSERT_TRUE(joint.submit(c));
  }
  void position(float angle, float velocity = 0) {
    Command c{Command::Kind::position_setpoint};
    c.angle_rad = angle;
    c.velocity_rad_s = velocity;
    c.sequence = ++sequence;
    ASSERT_TRUE(joint.submit(c));
  }
  void enable_torque_mode() {
    select(ControlMode::torque);
    send(Command::Kind::enable);
    joint.tick();
    ASSERT_EQ(joint.state(), DriveState::enabled);
  }
  // Sets the link velocity the firmware sees by moving the link encoder every tick.
  void move_link(double rad_per_s, int ticks) {
    for (int i = 0; i < ticks; ++i) {
      link_position += rad_per_s * 1e-3;
      hal.link_encoder.code =
          static_cast<uint32_t>(std::llround(link_position / (2 * M_PI) * (1 << 19))) &
          ((1u << 19) - 1);
      torque(0.0f);  // keep the command fresh
      joint.tick();
    }
  }
  FakeHal hal;
  app::Joint<FakeHal, float> joint{hal};
  uint8_t sequence = 0;
  double link_position = 0;
};

TEST_F(JointTest, StartsDisabledAndKeepsTheDriveOff) {
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::disabled);
  EXPECT_EQ(hal.drive.disables, 1);
  EXPECT_EQ(hal.drive.applies, 0);
  EXPECT_EQ(hal.motor_encoder.reads, 1) << "each tick reads the sensors once";
}

TEST_F(JointTest, ReadyThenEnableThenDisable) {
  send(Command::Kind::ready);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::ready);
  EXPECT_EQ(hal.drive.applies, 0) << "ready keeps the power stage off";
  send(Command::Kind::enable);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::enabled);
  EXPECT_EQ(hal.drive.applies, 0) << "a state change takes effect from the next tick";
  joint.tick();
  EXPECT_EQ(hal.drive.applies, 1);
  const int disables = hal.drive.disables;
  send(Command::Kind::disable);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::disabled);
  EXPECT_EQ(hal.drive.applies, 2) << "the tick actuated before it took the disable";
  EXPECT_EQ(hal.drive.disables, disables + 1) << "and turned the drive off at its end";
  joint.tick();
  EXPECT_EQ(hal.drive.applies, 2);
}

TEST_F(JointTest, TransitionsNotAllowedFromHereAreRejectedAndCounted) {
  send(Command::Kind::quick_stop);  // only from enabled
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::disabled);
  EXPECT_EQ(joint.command_counters().rejected, 1u);
  enable_torque_mode();
  send(Command::Kind::ready);  // enabled -> ready is not a transition
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::enabled);
  EXPECT_EQ(joint.command_counters().rejected, 2u);
}

TEST_F(JointTest, TorqueModeCommandsTheDriveTowardsTheReference) {
  enable_torque_mode();
  torque(2.0f);
  joint.tick();
  // Positive torque error with the joint at rest: kp * 2 Nm plus one tick of integral (the DOB
  // sees no motion and no applied torque, so it contributes nothing).
  const double kp = test_config().control.pi.kp, ki = test_config().control.pi.ki;
  EXPECT_NEAR(hal.drive.last, kp * 2.0 + ki * 1e-3 * 2.0, 1e-6);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 2.0f);
}

TEST_F(JointTest, CalibratesTheTorqueSensor) {
  hal.torque_sensor.code = 6554;
  joint.tick();
  EXPECT_NEAR(joint.telemetry().joint_torque_nm, 6554 * 50.0 / 32768.0, 1e-4);
}

TEST_F(JointTest, OutOfRangeAndNonFiniteSetpointsAreRejectedAndCounted) {
  enable_torque_mode();
  torque(1.0f);
  joint.tick();
  torque(1e6f);
  torque(std::numeric_limits<float>::quiet_NaN());
  position(0.1f, 1.0f);  // within the limits, but torque mode takes torque setpoints only
  joint.tick();
  EXPECT_EQ(joint.command_counters().rejected, 3u);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f) << "a rejected setpoint changes nothing";
  joint.submit({Command::Kind::select_mode, ControlMode::position});
  joint.tick();
  const uint32_t accepted = joint.command_counters().accepted;
  position(100.0f);       // outside the angle limits
  position(0.1f, 50.0f);  // velocity beyond 8 rad/s
  position(0.1f, 1.0f);   // fine
  joint.tick();
  EXPECT_EQ(joint.command_counters().rejected, 5u);
  EXPECT_EQ(joint.command_counters().accepted, accepted + 1);
  EXPECT_FLOAT_EQ(joint.telemetry().angle_ref_rad, 0.1f);
}

// submit() checks a setpoint against the limits of that moment; a parameter write queued before it
// changes them by the time the tick takes the setpoint, which is then checked again.
TEST_F(JointTest, ASetpointCheckedBeforeALimitChangeIsCheckedAgain) {
  Command w{Command::Kind::write_parameter};
  w.param_id = static_cast<uint16_t>(protocol::ParamId::torque_ref_limit_nm);
  w.param_type = protocol::ParamType::float32;
  w.param_bits = std::bit_cast<uint32_t>(5.0f);
  ASSERT_TRUE(joint.submit(w));  // with the drive off
  ASSERT_TRUE(joint.submit({Command::Kind::enable}));
  torque(10.0f);  // within the 40 Nm in effect now, beyond the 5 Nm of the write before it
  torque(4.0f);   // within both
  joint.tick();   // hands the write to background(); the rest waits behind it
  joint.background();
  joint.tick();  // installs it, then the rest in order
  app::ParamResult r;
  ASSERT_TRUE(joint.take_param_result(r));
  ASSERT_EQ(r.status, protocol::ParamStatus::ok);
  EXPECT_EQ(joint.command_counters().rejected, 1u);
  EXPECT_EQ(joint.command_counters().accepted, 3u);  // the write, the enable, the 4 Nm setpoint
  torque(10.0f);  // checked at submit against the 5 Nm now in effect
  joint.tick();
  EXPECT_EQ(joint.command_counters().rejected, 2u);
}

TEST_F(JointTest, ARepeatedSequenceNumberIsStale) {
  enable_torque_mode();
  Command c{Command::Kind::torque_setpoint};
  c.sequence = 7;
  c.torque_nm = 1.0f;
  joint.submit(c);
  joint.tick();
  c.torque_nm = 3.0f;  // same sequence number, new value: a stale repeat, not applied
  joint.submit(c);
  joint.tick();
  EXPECT_EQ(joint.command_counters().stale, 1u);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f);
  EXPECT_EQ(joint.telemetry().last_sequence, 7);
  EXPECT_EQ(joint.telemetry().command_age_ticks, 2u) << "a stale repeat does not refresh the age";
}

TEST_F(JointTest, AFullQueueDropsAndCounts) {
  for (size_t i = 0; i < app::Joint<FakeHal, float>::kCommandQueueDepth; ++i) {
    ASSERT_TRUE(joint.submit({Command::Kind::heartbeat}));
  }
  EXPECT_FALSE(joint.submit({Command::Kind::heartbeat}));
  EXPECT_EQ(joint.command_counters().dropped, 1u);
}

TEST_F(JointTest, EncoderWrapAroundGivesTheTrueIncrement) {
  hal.motor_encoder.counts = std::numeric_limits<int32_t>::max() - 5;
  hal.link_encoder.code = (1u << 19) - 3;  // just below a full turn: -3 counts
  joint.tick();
  hal.motor_encoder.counts = std::numeric_limits<int32_t>::min() + 4;  // +10 counts across the wrap
  hal.link_encoder.code = 4;                                           // +7 counts across zero
  joint.tick();
  EXPECT_NEAR(joint.telemetry().motor_angle_rad, 10 * 2 * M_PI / 16384, 1e-6);
  EXPECT_NEAR(joint.telemetry().link_angle_rad, 4 * 2 * M_PI / (1 << 19), 1e-7);
}

TEST_F(JointTest, OverTorqueFaultsLatchesAndNeedsAnExplicitClear) {
  enable_torque_mode();
  hal.torque_sensor.code = static_cast<int32_t>(46.0 / (50.0 / 32768.0));  // above 45 Nm
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultOverTorque);
  const int disables = hal.drive.disables;
  hal.torque_sensor.code = 0;
  send(Command::Kind::enable);   // refused while latched
  send(Command::Kind::disable);  // so is disable: only clear_faults leaves the fault
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_GT(hal.drive.disables, disables) << "zero-torque reaction keeps the drive off";
  EXPECT_EQ(joint.command_counters().rejected, 2u);
  send(Command::Kind::clear_faults);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::disabled);
  EXPECT_EQ(joint.faults(), 0);
  send(Command::Kind::enable);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::enabled);
}

TEST_F(JointTest, CommandTimeoutDampsAndLatches) {
  enable_torque_mode();
  move_link(1.0, 20);  // moving at 1 rad/s with fresh setpoints: no timeout
  ASSERT_EQ(joint.state(), DriveState::enabled);
  // No more setpoints: 50 ms later the command-timeout fault applies the damp reaction.
  for (int i = 0; i < 50; ++i) joint.tick();
  EXPECT_EQ(joint.state(), DriveState::enabled) << "not yet: 50 ticks is the limit itself";
  for (int i = 0; i < 2; ++i) joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultCommandTimeout);
  // Damp: the drive stays on and the torque reference opposes the motion.
  const int applies = hal.drive.applies;
  link_position += 1e-3;
  hal.link_encoder.code =
      static_cast<uint32_t>(std::llround(link_position / (2 * M_PI) * (1 << 19)));
  joint.tick();
  EXPECT_EQ(hal.drive.applies, applies + 1);
  EXPECT_LT(joint.telemetry().torque_ref_nm, 0.0f);
}

TEST_F(JointTest, StaleRepeatsDoNotKeepTheJointAlive) {
  enable_torque_mode();
  Command c{Command::Kind::torque_setpoint};
  c.sequence = 1;
  for (int i = 0; i < 60; ++i) {
    joint.submit(c);  // the same frame, over and over
    joint.tick();
  }
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultCommandTimeout);
  EXPECT_GE(joint.command_counters().stale, 50u);
}

TEST_F(JointTest, HeartbeatLossHoldsPosition) {
  app::JointConfig c = test_config();
  c.safety.heartbeat_timeout_s = 0.02;
  c.safety.heartbeat_reaction = app::Reaction::hold_position;
  c.safety.command_timeout_s = 0;  // off, so only the heartbeat matters
  ASSERT_FALSE(joint.configure(c));
  link_position = 0.3;
  hal.link_encoder.code = static_cast<uint32_t>(0.3 / (2 * M_PI) * (1 << 19));
  enable_torque_mode();
  for (int i = 0; i < 15; ++i) {
    send(Command::Kind::heartbeat);
    joint.tick();
  }
  EXPECT_EQ(joint.state(), DriveState::enabled);
  for (int i = 0; i < 25; ++i) joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultHeartbeatLoss);
  // Hold: a position loop on the angle where the fault happened; pushed away, it pulls back.
  EXPECT_NEAR(joint.telemetry().angle_ref_rad, 0.3, 1e-4);
  // (0.01 rad in one tick: a larger jump than 2 x max_link_velocity_rad_s allows is encoder slip)
  hal.link_encoder.code = static_cast<uint32_t>(0.31 / (2 * M_PI) * (1 << 19));
  joint.tick();
  EXPECT_LT(joint.telemetry().torque_ref_nm, 0.0f);
}

TEST_F(JointTest, SensorFaultsAlwaysCutTheTorque) {
  app::JointConfig c = test_config();
  c.safety.limit_fault_reaction = app::Reaction::hold_position;
  ASSERT_FALSE(joint.configure(c));
  enable_torque_mode();
  hal.torque_sensor.code = 32767;  // full scale: the sensor cannot be trusted
  const int disables = hal.drive.disables;
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultTorqueSensorRange);
  EXPECT_EQ(hal.drive.disables, disables + 1);
}

// The drive's reply is the one float from outside that reaches the control core (as the next
// tick's applied torque): a non-finite one latches invalid_input with zero torque and is not used.
TEST_F(JointTest, ANonFiniteDriveReplyFaultsAndIsNotFedBack) {
  enable_torque_mode();
  torque(0.1f);
  joint.tick();
  ASSERT_EQ(joint.state(), DriveState::enabled);
  hal.drive.broken_reply = true;
  torque(0.2f);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultInvalidInput);
  hal.drive.broken_reply = false;
  const int disables = hal.drive.disables;
  joint.tick();
  EXPECT_EQ(hal.drive.disables, disables + 1) << "zero torque: the drive is off";
  const app::Telemetry t = joint.telemetry();
  EXPECT_EQ(t.applied_motor_torque_nm, 0.0f);
  EXPECT_TRUE(std::isfinite(t.dob_estimate_nm));
  EXPECT_TRUE(std::isfinite(t.link_velocity_rad_s));
}

// With the drive off only the estimators run: the link velocity follows the encoder; the
// observer runs too, and telemetry shows no estimate while the drive is off.
TEST_F(JointTest, WithTheDriveOffTheVelocityIsEstimatedAndNoObserverEstimateIsShown) {
  ASSERT_EQ(joint.state(), DriveState::disabled);
  for (int i = 0; i < 100; ++i) {
    link_position += 2.0 * 1e-3;  // 2 rad/s, pushed by hand
    hal.link_encoder.code =
        static_cast<uint32_t>(std::llround(link_position / (2 * M_PI) * (1 << 19))) &
        ((1u << 19) - 1);
    hal.motor_encoder.counts += 300;
    joint.tick();
  }
  const app::Telemetry t = joint.telemetry();
  EXPECT_NEAR(t.link_velocity_rad_s, 2.0f, 0.05f);
  EXPECT_EQ(t.dob_estimate_nm, 0.0f);
  EXPECT_EQ(t.motor_torque_nm, 0.0f);
  EXPECT_EQ(hal.drive.applies, 0);
  EXPECT_EQ(joint.faults(), 0);
}

// The observer keeps running with the drive off (zero torque held), so it is converged when the
// drive comes on: a motor accelerated by hand at a (1 count per tick per tick) with no torque
// applied shows tau_e = -(Jm^ a + bm^ v) in the first tick with the drive on (a reset at that
// moment would start it from 0 and take the Q filter's settling time to get there).
TEST_F(JointTest, TheObserverIsConvergedWhenTheDriveComesOn) {
  const app::JointConfig config = test_config();
  const double rad_per_count = 2.0 * M_PI / config.control.motor_counts_per_rev;
  const double a = rad_per_count / (1e-3 * 1e-3);  // rad/s^2
  const double v = 301 * rad_per_count / 1e-3;     // the enable tick's increment: 301 counts
  const control::DobConfig& dob = config.control.dob;
  // Within 5 %: Q's lag (3 fc = 9 ms, 9 counts per tick less in v) is 1.5 % of it.
  const double expected = -(dob.nominal_inertia_kg_m2 * a + dob.nominal_damping_nm_s_per_rad * v);
  int32_t delta = 0;
  const auto accelerate = [&] {
    ++delta;
    hal.motor_encoder.counts += delta;
  };
  for (int i = 0; i < 300; ++i) {
    accelerate();
    joint.tick();
  }
  ASSERT_EQ(hal.drive.applies, 0);
  select(ControlMode::torque);
  send(Command::Kind::enable);
  torque(0.0f);
  accelerate();
  joint.tick();
  ASSERT_EQ(joint.state(), DriveState::enabled);
  EXPECT_NEAR(joint.telemetry().dob_estimate_nm, expected, 0.05 * std::abs(expected));
}

// A parameter write reconfigures with the drive off. The observer keeps its design and its
// state unless the write changes something it depends on; then it starts over.
class JointObserverAcrossWritesTest : public JointTest {
 protected:
  // The estimate at the enable after 300 accelerating ticks with `id` written at tick 290,
  // relative to the converged value (1 = converged).
  double estimate_after_writing(protocol::ParamId id, float value) {
    return estimate_after_writing(id, protocol::ParamType::float32, std::bit_cast<uint32_t>(value));
  }
  double estimate_after_writing(protocol::ParamId id, protocol::ParamType type, uint32_t bits) {
    const app::JointConfig config = test_config();
    const double rad_per_count = 2.0 * M_PI / config.control.motor_counts_per_rev;
    const double a = rad_per_count / (1e-3 * 1e-3);
    const double v = 301 * rad_per_count / 1e-3;
    const control::DobConfig& dob = config.control.dob;
    const double expected = -(dob.nominal_inertia_kg_m2 * a + dob.nominal_damping_nm_s_per_rad * v);
    int32_t delta = 0;
    for (int i = 0; i < 300; ++i) {
      hal.motor_encoder.counts += ++delta;
      if (i == 290) {
        Command w{Command::Kind::write_parameter};
        w.param_id = static_cast<uint16_t>(id);
        w.param_type = type;
        w.param_bits = bits;
        EXPECT_TRUE(joint.submit(w));
      }
      joint.tick();
      joint.background();  // the main loop's share of the write
    }
    app::ParamResult r;
    EXPECT_TRUE(joint.take_param_result(r));
    EXPECT_EQ(r.status, protocol::ParamStatus::ok);
    select(ControlMode::torque);
    send(Command::Kind::enable);
    torque(0.0f);
    hal.motor_encoder.counts += ++delta;
    joint.tick();
    EXPECT_EQ(joint.state(), DriveState::enabled);
    return static_cast<double>(joint.telemetry().dob_estimate_nm) / expected;
  }
};

TEST_F(JointObserverAcrossWritesTest, AWriteElsewhereKeepsTheObserverConverged) {
  EXPECT_NEAR(estimate_after_writing(protocol::ParamId::command_timeout_s, 0.1f), 1.0, 0.05);
}

TEST_F(JointObserverAcrossWritesTest, AWriteOfItsFilterRedesignsItAndItStartsOver) {
  const double r = estimate_after_writing(protocol::ParamId::dob_filter_time_constant_s, 0.004f);
  EXPECT_GT(std::abs(r - 1.0), 0.2) << "10 ticks after the restart it is not where it was";
}

// Switching the friction feed-forward changes what the observer takes out of its input (the
// applied torque minus the feed-forward): the write redesigns it and it starts over, the same as a
// write of its filter. The feed-forward's velocity band is not the observer's: a write of it keeps
// the converged estimate.
TEST_F(JointObserverAcrossWritesTest, SwitchingTheFrictionFeedForwardRedesignsIt) {
  const double r = estimate_after_writing(protocol::ParamId::friction_feedforward,
                                          protocol::ParamType::boolean, 1);
  EXPECT_GT(std::abs(r - 1.0), 0.2) << "10 ticks after the restart it is not where it was";
}

TEST_F(JointObserverAcrossWritesTest, SwitchingTheFrictionFeedForwardOffRedesignsItToo) {
  app::JointConfig on = test_config();
  on.control.friction_ff.enabled = true;
  ASSERT_FALSE(joint.configure(on));
  const double r = estimate_after_writing(protocol::ParamId::friction_feedforward,
                                          protocol::ParamType::boolean, 0);
  EXPECT_GT(std::abs(r - 1.0), 0.2);
}

TEST_F(JointObserverAcrossWritesTest, AWriteOfTheFeedForwardsBandKeepsItConverged) {
  app::JointConfig on = test_config();
  on.control.friction_ff.enabled = true;
  ASSERT_FALSE(joint.configure(on));
  EXPECT_NEAR(estimate_after_writing(protocol::ParamId::friction_ff_velocity_band_rad_s, 2.0f), 1.0,
              0.05);
}

TEST_F(JointTest, QuickStopDampsThenHoldsAndEnableResumes) {
  enable_torque_mode();
  move_link(2.0, 30);
  send(Command::Kind::quick_stop);
  torque(0.0f);
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::quick_stop);
  joint.tick();  // the first tick in quick stop
  EXPECT_LT(joint.telemetry().torque_ref_nm, 0.0f) << "damping against the motion";
  // The link comes to rest: quick stop holds where it stopped.
  for (int i = 0; i < 100; ++i) joint.tick();
  EXPECT_NEAR(joint.telemetry().angle_ref_rad, joint.telemetry().link_angle_rad, 1e-3);
  EXPECT_EQ(joint.state(), DriveState::quick_stop) << "no command timeout in quick stop";
  send(Command::Kind::enable);
  torque(0.5f);  // behind the enable: applied after it, not replaced by the enable's hold
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::enabled);
  joint.tick();
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 0.5f);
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
  select(ControlMode::position);
  send(Command::Kind::enable);
  joint.tick();
  joint.tick();  // the first tick enabled
  EXPECT_NEAR(joint.telemetry().angle_ref_rad, 0.3, 1e-4);
  EXPECT_NEAR(joint.telemetry().torque_ref_nm, 0.0, 1e-3);  // no gravity feed-forward configured
}

TEST_F(JointTest, PositionSetpointCarriesATorqueFeedForward) {
  select(ControlMode::position);
  send(Command::Kind::enable);
  joint.tick();
  Command c{Command::Kind::position_setpoint};
  c.angle_rad = 0.0f;  // where the link is: the PD asks for nothing
  c.torque_ff_nm = 2.5f;
  c.sequence = 1;
  joint.submit(c);
  joint.tick();
  EXPECT_NEAR(joint.telemetry().torque_ref_nm, 2.5f, 1e-4);
  c.torque_ff_nm = 1e3f;  // beyond the torque reference limit: refused
  c.sequence = 2;
  joint.submit(c);
  joint.tick();
  EXPECT_EQ(joint.command_counters().rejected, 1u);
  EXPECT_NEAR(joint.telemetry().torque_ref_nm, 2.5f, 1e-4);
}

TEST_F(JointTest, FixedPointJointRunsTheSameLogic) {
  FakeHal h;
  app::Joint<FakeHal, control::Q16> fixed(h);
  ASSERT_FALSE(fixed.configure(test_config()));
  fixed.submit({Command::Kind::enable});
  Command c{Command::Kind::torque_setpoint};
  c.torque_nm = 2.0f;
  c.sequence = 1;
  fixed.submit(c);
  fixed.tick();
  fixed.tick();  // the first tick enabled
  send(Command::Kind::enable);
  joint.submit(c);
  joint.tick();
  joint.tick();
  ASSERT_GT(hal.drive.last, 0.0f);
  EXPECT_NEAR(h.drive.last, hal.drive.last, 1e-4);
}

// The order within a tick: the streamed commands before the control step, the others after the
// actuation (app::Joint::tick). A HAL bundle with a tick probe sees the moment in between.
struct ProbedHal : FakeHal {
  struct Probe {
    std::function<void()> at;
    int calls = 0;
    void actuated() {
      ++calls;
      if (at) at();
    }
  } tick_probe;
};
static_assert(hal::HasTickProbe<ProbedHal>);

class JointTickOrderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(joint.configure(test_config()));
    hal.tick_probe.at = [this] {
      state_at_actuation = joint.state();
      mode_at_actuation = joint.mode();
      applies_at_actuation = hal.drive.applies;
    };
  }
  void torque(float nm) {
    Command c{Command::Kind::torque_setpoint};
    c.torque_nm = nm;
    c.sequence = ++sequence;
    ASSERT_TRUE(joint.submit(c));
  }
  ProbedHal hal;
  app::Joint<ProbedHal, float> joint{hal};
  DriveState state_at_actuation = DriveState::fault;
  ControlMode mode_at_actuation = ControlMode::position;
  int applies_at_actuation = -1;
  uint8_t sequence = 0;
};

TEST_F(JointTickOrderTest, AnEnableIsTakenAfterTheActuationAndActsFromTheNextTick) {
  joint.submit({Command::Kind::select_mode, ControlMode::torque});
  joint.submit({Command::Kind::enable});
  torque(0.2f);
  joint.tick();
  EXPECT_EQ(hal.tick_probe.calls, 1);
  EXPECT_EQ(state_at_actuation, DriveState::disabled) << "the enable waited for the actuation";
  EXPECT_EQ(hal.drive.applies, 0);
  EXPECT_EQ(joint.state(), DriveState::enabled) << "and was taken in the same tick";
  EXPECT_EQ(joint.command_counters().accepted, 3u);
  joint.tick();
  EXPECT_EQ(state_at_actuation, DriveState::enabled);
  EXPECT_EQ(applies_at_actuation, 1);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 0.2f) << "the setpoint behind the enable";
}

TEST_F(JointTickOrderTest, SetpointsAheadOfAModeChangeActNowAndThoseBehindItAfterIt) {
  joint.submit({Command::Kind::select_mode, ControlMode::torque});
  joint.submit({Command::Kind::enable});
  joint.tick();
  torque(0.3f);
  joint.submit({Command::Kind::select_mode, ControlMode::position});
  Command p{Command::Kind::position_setpoint};
  p.angle_rad = 0.1f;
  p.sequence = ++sequence;
  joint.submit(p);
  joint.tick();
  EXPECT_EQ(mode_at_actuation, ControlMode::torque);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 0.3f) << "the torque setpoint ahead of it";
  EXPECT_EQ(joint.mode(), ControlMode::position);
  joint.tick();
  EXPECT_FLOAT_EQ(joint.telemetry().angle_ref_rad, 0.1f)
      << "the setpoint behind the mode change, not the hold it starts";
}

TEST_F(JointTickOrderTest, ADisableTurnsTheDriveOffInTheTickThatTakesIt) {
  joint.submit({Command::Kind::select_mode, ControlMode::torque});
  joint.submit({Command::Kind::enable});
  joint.tick();
  torque(0.2f);
  joint.tick();
  ASSERT_NE(joint.telemetry().applied_motor_torque_nm, 0.0f);
  const int disables = hal.drive.disables;
  torque(0.25f);
  joint.submit({Command::Kind::disable});
  joint.tick();
  EXPECT_EQ(applies_at_actuation, 2) << "the tick actuated the setpoint ahead of the disable";
  EXPECT_EQ(hal.drive.disables, disables + 1) << "then turned the drive off";
  EXPECT_EQ(hal.drive.last, 0.0f);
  const app::Telemetry t = joint.telemetry();
  EXPECT_EQ(t.state, DriveState::disabled);
  EXPECT_NE(t.motor_torque_nm, 0.0f) << "what the tick sent before";
  EXPECT_EQ(t.applied_motor_torque_nm, 0.0f) << "the observer's next input: nothing applied";
  joint.tick();
  EXPECT_EQ(hal.drive.applies, 2);
}

TEST_F(JointTickOrderTest, AnExternalZeroTorqueFaultTurnsTheDriveOffAtOnce) {
  joint.submit({Command::Kind::select_mode, ControlMode::torque});
  joint.submit({Command::Kind::enable});
  joint.tick();
  torque(0.2f);
  joint.tick();
  const int disables = hal.drive.disables;
  Command f{Command::Kind::raise_fault};
  f.param_bits = app::kFaultWatchdogReset;
  ASSERT_TRUE(joint.submit(f));
  joint.tick();
  EXPECT_EQ(state_at_actuation, DriveState::enabled);
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_EQ(hal.drive.disables, disables + 1);
}

TEST_F(JointTickOrderTest, TheProbeRunsOnceInEveryTick) {
  for (int i = 0; i < 5; ++i) joint.tick();
  EXPECT_EQ(hal.tick_probe.calls, 5);
}

// The tick's interval by the clock: a late tick is an overrun (a zero-torque fault) unless the
// timing checks are suspended (the board's flash erase stalls the CPU on purpose).
TEST_F(JointTest, ALateTickIsAnOverrunUnlessTheTimingChecksAreSuspended) {
  const auto tick_after = [&](uint64_t us) {
    hal.clock.us += us;
    joint.tick();
  };
  for (int i = 0; i < 3; ++i) tick_after(1000);
  ASSERT_EQ(joint.timing().overruns, 0u);
  joint.suspend_timing_checks();
  tick_after(2'000'000);  // the erase
  tick_after(1000);
  joint.resume_timing_checks();
  tick_after(1000);
  EXPECT_EQ(joint.timing().overruns, 0u);
  EXPECT_EQ(joint.timing().jitter_max_us, 0u);
  EXPECT_EQ(joint.faults(), 0);
  tick_after(2'000'000);
  EXPECT_EQ(joint.timing().overruns, 1u);
  EXPECT_EQ(joint.timing().jitter_max_us, 1'999'000u);
  EXPECT_TRUE(joint.faults() & app::kFaultControlOverrun);
}

TEST(JointTimingTest, SuspendingBeforeTheFirstTickChangesNothing) {
  FakeHal hal;
  app::Joint<FakeHal, float> joint{hal};
  ASSERT_FALSE(joint.configure(test_config()));
  joint.suspend_timing_checks();    // not running yet: the first tick still takes its references
  hal.motor_encoder.counts = 5000;  // a reference, not an increment
  hal.clock.us = 7'000'000;
  joint.tick();
  hal.clock.us += 2'000'000;
  joint.tick();
  EXPECT_EQ(joint.timing().overruns, 1u) << "running, with its checks on";
  EXPECT_FALSE(joint.faults() & app::kFaultEncoderMismatch);
}

// A clock with a cheap low word (hal::LowWordClock): the tick reads that one.
struct LowWordClockHal : FakeHal {
  struct Clock {
    uint32_t low = 0;
    uint64_t now_us() { return 0; }  // never used by the tick
    uint32_t now_us32() { return low; }
  } clock;
};
static_assert(hal::LowWordClock<LowWordClockHal::Clock>);

TEST(JointTimingTest, TheTickReadsTheClocksLowWordWhenItHasOne) {
  LowWordClockHal hal;
  app::Joint<LowWordClockHal, float> joint{hal};
  ASSERT_FALSE(joint.configure(test_config()));
  hal.clock.low = 0xFFFF'FC00u;  // across the 32-bit wrap
  for (int i = 0; i < 5; ++i) {
    joint.tick();
    hal.clock.low += 1000;
  }
  EXPECT_EQ(joint.timing().jitter_max_us, 0u);
  hal.clock.low += 1000;  // one period late
  joint.tick();
  EXPECT_EQ(joint.timing().jitter_last_us, 1000u);
  EXPECT_EQ(joint.timing().overruns, 1u);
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

// ---- Parameter writes: prepared by background(), off the tick --------------------------------

class JointParamWriteTest : public JointTest {
 protected:
  void write(protocol::ParamId id, float value) {
    Command w{Command::Kind::write_parameter};
    w.param_id = static_cast<uint16_t>(id);
    w.param_type = protocol::ParamType::float32;
    w.param_bits = std::bit_cast<uint32_t>(value);
    ASSERT_TRUE(joint.submit(w));
  }
  void read(protocol::ParamId id) {
    Command r{Command::Kind::read_parameter};
    r.param_id = static_cast<uint16_t>(id);
    ASSERT_TRUE(joint.submit(r));
  }
  std::vector<app::ParamResult> results() {
    std::vector<app::ParamResult> all;
    app::ParamResult r;
    while (joint.take_param_result(r)) all.push_back(r);
    return all;
  }
};

TEST_F(JointParamWriteTest, TheCommandsQueuedAroundAWriteKeepTheirOrder) {
  read(protocol::ParamId::torque_ref_limit_nm);  // before the write: the old value, at once
  write(protocol::ParamId::torque_ref_limit_nm, 5.0f);
  read(protocol::ParamId::torque_ref_limit_nm);  // behind it: the new value
  select(ControlMode::torque);
  send(Command::Kind::enable);
  torque(4.0f);
  joint.tick();
  std::vector<app::ParamResult> r = results();
  ASSERT_EQ(r.size(), 1u) << "the read before the write is answered in its tick";
  EXPECT_EQ(std::bit_cast<float>(r[0].bits), 40.0f);
  EXPECT_EQ(joint.state(), DriveState::disabled) << "the enable waits behind the write";
  joint.tick();  // background() has not run: the write and everything behind it still wait
  EXPECT_TRUE(results().empty());
  EXPECT_EQ(joint.state(), DriveState::disabled);
  joint.background();
  EXPECT_EQ(joint.config().control.torque_ref_limit_nm, 40.0) << "installed by the tick only";
  joint.tick();
  r = results();
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].status, protocol::ParamStatus::ok);  // the write's answer: ok, the new value
  EXPECT_EQ(std::bit_cast<float>(r[0].bits), 5.0f);
  EXPECT_EQ(std::bit_cast<float>(r[1].bits), 5.0f);  // the read behind it sees the write
  EXPECT_EQ(joint.state(), DriveState::enabled);
  joint.tick();
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 4.0f);
  EXPECT_EQ(joint.queued_commands(), 0u);
}

TEST_F(JointParamWriteTest, ARefusedWriteChangesNothing) {
  const app::JointConfig before = joint.config();
  // Inconsistent: the reference limit above the over-torque limit (45 Nm).
  write(protocol::ParamId::torque_ref_limit_nm, 50.0f);
  send(Command::Kind::enable);
  joint.tick();
  joint.background();
  joint.tick();
  std::vector<app::ParamResult> r = results();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].status, protocol::ParamStatus::refused);
  EXPECT_EQ(std::bit_cast<float>(r[0].bits), 40.0f) << "the value in force";
  EXPECT_EQ(joint.config().control.torque_ref_limit_nm, before.control.torque_ref_limit_nm);
  EXPECT_EQ(joint.state(), DriveState::enabled) << "the queue goes on behind a refused write";
  // With the drive on: refused when the tick would install it, though it was consistent.
  write(protocol::ParamId::torque_ref_limit_nm, 5.0f);
  joint.tick();
  joint.background();
  joint.tick();
  r = results();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].status, protocol::ParamStatus::refused);
  EXPECT_EQ(joint.config().control.torque_ref_limit_nm, 40.0);
  torque(30.0f);  // still within the limit in force
  joint.tick();
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 30.0f);
}

// A fault raised by a command (the endpoint's bus-off) refuses the setpoints queued behind it.
TEST_F(JointTest, ASetpointBehindAFaultIsRefused) {
  enable_torque_mode();
  Command f{Command::Kind::raise_fault};
  f.param_bits = app::kFaultCanBusOff;
  ASSERT_TRUE(joint.submit(f));
  torque(1.0f);
  const uint32_t rejected = joint.command_counters().rejected;
  joint.tick();
  EXPECT_EQ(joint.state(), DriveState::fault);
  EXPECT_EQ(joint.command_counters().rejected, rejected + 1);
}
