// Every fault of the fault table injected into the SIL joint: detected within 5 ms (ticks) of its
// onset, the reaction applied, the joint torque within the configured limit throughout, and the
// fault reported over CAN with its code (fault_report.new_faults, and its tick).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "safety_harness.hpp"

namespace {

using namespace tjc;
using safety_test::Rig;
namespace p = tjc::protocol;
using app::Reaction;

constexpr int kMaxLatencyTicks = 5;  // issue 9: within 5 ms at 1 kHz

class FaultInjection : public ::testing::Test {
 protected:
  // Enabled in `mode`, holding (torque 0 or position where the link hangs) for 200 ms.
  void start(p::Mode mode) {
    rig.enable(mode);
    for (int i = 0; i < 200; ++i) keep_alive();
    ASSERT_EQ(rig.joint().state(), app::DriveState::enabled);
    ASSERT_EQ(rig.joint().faults(), 0);
  }
  // What the host sends every tick: the setpoint, and the heartbeat when asked to.
  void send_hold() {
    if (rig.joint().mode() == app::ControlMode::position) {
      rig.position(hold_angle);
    } else {
      rig.torque(torque_nm);
    }
    if (heartbeats) rig.send(p::HostHeartbeat{});
  }
  void keep_alive() {
    send_hold();
    rig.step();
  }
  // Steps (running `each`, by default send_hold(), before every tick) until `bit` latches; the
  // ticks since `onset_tick`.
  int run_until(uint16_t bit, uint32_t onset_tick, int limit,
                const std::function<void()>& each = {}) {
    for (int i = 0; i < limit && !(rig.joint().faults() & bit); ++i) {
      if (each) {
        each();
      } else {
        send_hold();
      }
      rig.step();
    }
    return (rig.joint().faults() & bit) ? static_cast<int>(rig.tick() - onset_tick) : -1;
  }
  // The same with the onset found by `onset_when` on the plant's true state: checked before each
  // tick (the state that tick reads); the onset tick is the last one before it held.
  int run_until_onset(uint16_t bit, int limit, const std::function<bool()>& onset_when,
                      uint32_t& onset_tick, const std::function<void()>& each = {}) {
    bool seen = false;
    for (int i = 0; i < limit && !(rig.joint().faults() & bit); ++i) {
      if (!seen && onset_when()) {
        seen = true;
        onset_tick = rig.tick();
      }
      if (each) {
        each();
      } else {
        send_hold();
      }
      rig.step();
    }
    if (!seen || !(rig.joint().faults() & bit)) return -1;
    return static_cast<int>(rig.tick() - onset_tick);
  }
  // Detection, reaction, report: what every fault must show.
  void expect_detected(const char* name, uint16_t bit, uint32_t onset_tick, int latency,
                       Reaction reaction) {
    std::printf("LATENCY %-22s %d ms\n", name, latency);
    EXPECT_GE(latency, 0) << name << " not detected";
    EXPECT_LE(latency, kMaxLatencyTicks) << name;
    EXPECT_EQ(rig.joint().state(), app::DriveState::fault);
    EXPECT_EQ(rig.joint().fault_reaction(), reaction) << name;
    rig.run(2);  // the report goes out with the tick's telemetry
    const auto report = rig.report_with(bit);
    ASSERT_TRUE(report.has_value()) << name << ": no fault_report with its bit";
    EXPECT_TRUE(report->faults & bit);
    EXPECT_LE(report->tick - onset_tick, static_cast<uint32_t>(kMaxLatencyTicks)) << name;
    // The reaction for a while: zero torque keeps the drive off, the others keep it on.
    rig.run(20);
    const float motor_nm = rig.joint().telemetry().motor_torque_nm;
    if (reaction == Reaction::zero_torque) {
      EXPECT_EQ(motor_nm, 0.0f) << name;
    }
    EXPECT_EQ(rig.joint().state(), app::DriveState::fault) << "latched";
  }
  void expect_torque_bounded() {
    EXPECT_LE(rig.max_true_torque_nm, rig.joint().config().limits.max_joint_torque_nm);
  }

  Rig rig;
  float torque_nm = 0.0f;
  float hold_angle = 0.0f;
  bool heartbeats = false;
};

TEST_F(FaultInjection, TorqueSensorOutOfRange) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  rig.sim().faults().torque_sensor_offset_nm = 60.0;  // the converter saturates
  const int latency = run_until(app::kFaultTorqueSensorRange, onset, 50);
  expect_detected("torque_sensor_range", app::kFaultTorqueSensorRange, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, TorqueSensorStuckWhileTheTorqueChanges) {
  start(p::Mode::torque);
  rig.sim().faults().torque_sensor_stuck = true;
  rig.run(20);  // stuck at rest: the code repeats but nothing moves, so nothing is known yet
  EXPECT_EQ(rig.joint().faults() & app::kFaultTorqueSensorStuck, 0);
  // The torque is asked to change. Onset: the tick the true torque has left the frozen reading by
  // the rule's 0.3 Nm (before that a stuck sensor and a good one read the same).
  const double frozen = rig.sim().plant().joint_torque_nm();
  torque_nm = 5.0f;
  uint32_t onset = 0;
  const int latency = run_until_onset(
      app::kFaultTorqueSensorStuck, 50,
      [&] { return std::fabs(rig.sim().plant().joint_torque_nm() - frozen) > 0.3; }, onset);
  expect_detected("torque_sensor_stuck", app::kFaultTorqueSensorStuck, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, TorqueSensorTooNoisy) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  rig.sim().faults().torque_sensor_extra_noise_nm = 1.0;
  const int latency = run_until(app::kFaultTorqueSensorNoise, onset, 50);
  expect_detected("torque_sensor_noise", app::kFaultTorqueSensorNoise, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, TorqueSensorDriftDisagreesWithTheSpring) {
  start(p::Mode::torque);
  torque_nm = 3.0f;
  for (int i = 0; i < 300; ++i) keep_alive();
  const uint32_t onset = rig.tick();
  rig.sim().faults().torque_sensor_offset_nm = 3.0;  // drift beyond the 2 Nm threshold
  const int latency = run_until(app::kFaultDeflectionMismatch, onset, 50);
  expect_detected("deflection_mismatch", app::kFaultDeflectionMismatch, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, MotorEncoderSlip) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  rig.sim().faults().motor_encoder_slip_counts = 4000;  // a quarter turn lost at once
  const int latency = run_until(app::kFaultEncoderMismatch, onset, 50);
  expect_detected("encoder_mismatch/motor", app::kFaultEncoderMismatch, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, LinkEncoderSlip) {
  start(p::Mode::position);
  const uint32_t onset = rig.tick();
  rig.sim().faults().link_encoder_slip_counts = 2000;
  const int latency = run_until(app::kFaultEncoderMismatch, onset, 50);
  expect_detected("encoder_mismatch/link", app::kFaultEncoderMismatch, onset, latency,
                  Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, SlowLinkEncoderDriftShowsAsDeflectionMismatch) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  int32_t slip = 0;  // 500 counts per tick: below the jump limit, 2 Nm of spring after ~7 ticks
  const int latency = run_until(app::kFaultDeflectionMismatch, onset, 50, [&] {
    slip += 500;
    rig.sim().faults().link_encoder_slip_counts = slip;
    rig.torque(0.0f);
  });
  // Onset: the tick the slip passed the threshold (2 Nm = 2 / ks rad).
  const double counts_per_nm = (1 << 19) / (2 * M_PI) / 52.846;
  const int crossing = static_cast<int>(std::ceil(2.0 * counts_per_nm / 500.0));
  std::printf("LATENCY %-22s %d ms after the slip passed 2 Nm\n", "deflection/link-drift",
              latency - crossing);
  EXPECT_GE(latency, 0);
  EXPECT_LE(latency - crossing, kMaxLatencyTicks);
  EXPECT_EQ(rig.joint().fault_reaction(), Reaction::zero_torque);
}

TEST_F(FaultInjection, OverTorqueFromARunawayMotor) {
  rig.write_float(p::ParamId::torque_ref_limit_nm, 9.0f);
  rig.write_float(p::ParamId::max_joint_torque_nm, 10.0f);
  rig.write_float(p::ParamId::dob_fault_limit_nm, 0.0f);  // this test isolates the over-torque
  ASSERT_EQ(rig.joint().config().limits.max_joint_torque_nm, 10.0);
  start(p::Mode::torque);
  torque_nm = 4.0f;
  for (int i = 0; i < 300; ++i) keep_alive();
  ASSERT_EQ(rig.joint().faults(), 0) << std::hex << rig.joint().faults();
  // A motor-side torque the drive cannot overcome (a drive failure, a runaway motor): the spring
  // winds up beyond the limit in a few ms. Onset: the true torque passing 10 Nm.
  sim::DisturbanceParams d = rig.config.plant.disturbance;
  d.step_nm = 0.6;
  d.step_time_s = rig.sim().plant().time_s();
  rig.sim().plant().set_disturbance(d);
  uint32_t onset = 0;
  const int latency = run_until_onset(
      app::kFaultOverTorque, 100,
      [&] { return std::fabs(rig.sim().plant().joint_torque_nm()) > 10.0; }, onset);
  expect_detected("over_torque", app::kFaultOverTorque, onset, latency, Reaction::zero_torque);
  // (no torque bound here: the runaway keeps pushing with the drive off, which is the point)
}

TEST_F(FaultInjection, OverSpeed) {
  rig.write_float(p::ParamId::max_link_velocity_rad_s, 1.0f);
  start(p::Mode::torque);
  torque_nm = 8.0f;  // lifts the link fast
  uint32_t onset = 0;
  const int latency = run_until_onset(
      app::kFaultOverSpeed, 500,
      [&] { return std::fabs(rig.sim().plant().state().link_velocity_rad_s) > 1.0; }, onset);
  expect_detected("over_speed", app::kFaultOverSpeed, onset, latency, Reaction::zero_torque);
  expect_torque_bounded();
}

TEST_F(FaultInjection, PositionLimitWithHoldReaction) {
  rig.write_float(p::ParamId::max_angle_rad, 0.3f);
  rig.write_float(p::ParamId::angle_margin_rad, 0.05f);
  rig.write_param(p::ParamId::limit_fault_reaction, p::ParamType::uint8, 2);  // hold
  start(p::Mode::torque);
  torque_nm = 8.0f;
  uint32_t onset = 0;
  const int latency = run_until_onset(
      app::kFaultPositionLimit, 1000,
      [&] { return rig.sim().plant().state().link_angle_rad > 0.35; }, onset);
  expect_detected("position_limit", app::kFaultPositionLimit, onset, latency,
                  Reaction::hold_position);
  EXPECT_NE(rig.joint().telemetry().motor_torque_nm, 0.0f) << "hold keeps the drive on";
  expect_torque_bounded();
}

TEST_F(FaultInjection, FollowingErrorOnABlockedLink) {
  start(p::Mode::position);
  rig.sim().plant().set_link_locked(true, rig.sim().plant().state().link_angle_rad);
  float ref = 0.0f;
  uint32_t onset = 0;
  const int latency = run_until_onset(
      app::kFaultFollowingError, 1000,
      [&] {
        return static_cast<double>(ref) - rig.sim().plant().state().link_angle_rad >
               0.75;  // the ref sent last
      },
      onset,
      [&] {
        ref += 0.002f;  // 2 rad/s ramp into the obstacle
        rig.position(ref, 2.0f);
      });
  expect_detected("following_error", app::kFaultFollowingError, onset, latency, Reaction::damp);
  expect_torque_bounded();
}

TEST_F(FaultInjection, DobBeyondItsBoundOnAMotorSideLoad) {
  start(p::Mode::torque);
  sim::DisturbanceParams d = rig.config.plant.disturbance;
  d.step_nm = 0.5;  // a jam on the motor side: more than the observer's range
  d.step_time_s = rig.sim().plant().time_s();
  rig.sim().plant().set_disturbance(d);
  const uint32_t onset = rig.tick();
  const int latency = run_until(app::kFaultDobBound, onset, 100);
  expect_detected("dob_bound", app::kFaultDobBound, onset, latency, Reaction::damp);
  expect_torque_bounded();
}

TEST_F(FaultInjection, CommandTimeout) {
  start(p::Mode::torque);
  const uint32_t last = rig.tick();
  for (int i = 0; i < 50; ++i) rig.step();  // silent host, up to the 50 ms timeout
  EXPECT_EQ(rig.joint().faults(), 0);
  const int latency = run_until(app::kFaultCommandTimeout, last + 50, 20, [] {});
  expect_detected("command_timeout", app::kFaultCommandTimeout, last + 50, latency, Reaction::damp);
  expect_torque_bounded();
}

TEST_F(FaultInjection, HeartbeatLoss) {
  rig.write_float(p::ParamId::heartbeat_timeout_s, 0.05f);
  heartbeats = true;
  start(p::Mode::torque);
  heartbeats = false;  // the host's heartbeat stops, its setpoints do not
  const uint32_t last = rig.tick();
  for (int i = 0; i < 50; ++i) keep_alive();
  EXPECT_EQ(rig.joint().faults(), 0);
  const int latency = run_until(app::kFaultHeartbeatLoss, last + 50, 20);
  expect_detected("heartbeat_loss", app::kFaultHeartbeatLoss, last + 50, latency, Reaction::damp);
  expect_torque_bounded();
}

TEST_F(FaultInjection, CanBusOffQuickStopsAndReportsAfterRecovery) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  rig.port.force_state(hal::CanBusState::bus_off, {256, 0});
  const int latency = run_until(app::kFaultCanBusOff, onset, 20, [] {});
  std::printf("LATENCY %-22s %d ms\n", "can_bus_off", latency);
  EXPECT_GE(latency, 0);
  EXPECT_LE(latency, kMaxLatencyTicks);
  EXPECT_EQ(rig.joint().fault_reaction(), Reaction::quick_stop);
  EXPECT_EQ(rig.board.endpoint().bus_off_count(), 1u);
  // Nothing reaches the host while bus-off; the endpoint restarts the port after 100 ms and the
  // report (with the tick it latched at) goes out then.
  EXPECT_FALSE(rig.report_with(app::kFaultCanBusOff).has_value());
  rig.run(150);
  const auto report = rig.report_with(app::kFaultCanBusOff);
  ASSERT_TRUE(report.has_value());
  EXPECT_LE(report->tick - onset, static_cast<uint32_t>(kMaxLatencyTicks));
  EXPECT_EQ(rig.joint().state(), app::DriveState::fault);
  EXPECT_LT(std::fabs(rig.sim().plant().state().link_velocity_rad_s), 0.1) << "stopped";
  expect_torque_bounded();
}

TEST_F(FaultInjection, ControlInterruptOverrun) {
  start(p::Mode::torque);
  const uint32_t onset = rig.tick();
  rig.sim().advance();  // a control period passes without its interrupt
  const int latency = run_until(app::kFaultControlOverrun, onset, 20);
  expect_detected("control_overrun", app::kFaultControlOverrun, onset, latency,
                  Reaction::zero_torque);
  EXPECT_EQ(rig.joint().timing().overruns, 1u);
  EXPECT_GE(rig.joint().timing().jitter_max_us, 1000u);
}

TEST(FaultInjectionBoot, WatchdogResetIsReportedAtTheFirstTick) {
  Rig rig(tjc::sil::default_config(), app::ResetCause::watchdog);
  rig.step();
  EXPECT_EQ(rig.joint().state(), app::DriveState::fault);
  EXPECT_TRUE(rig.joint().faults() & app::kFaultWatchdogReset);
  EXPECT_EQ(rig.joint().fault_reaction(), Reaction::zero_torque);
  rig.run(2);
  const auto report = rig.report_with(app::kFaultWatchdogReset);
  ASSERT_TRUE(report.has_value());
  EXPECT_EQ(report->tick, 0u);
  std::printf("LATENCY %-22s first tick\n", "watchdog_reset");
  // The host clears it and the joint runs.
  rig.state(p::Command::clear_faults);
  rig.step();
  EXPECT_EQ(rig.joint().state(), app::DriveState::disabled);
  Rig normal;
  normal.step();
  EXPECT_EQ(normal.joint().faults(), 0) << "a power-on reset is no fault";
}

}  // namespace
