// JointController<S> (joint_controller.hpp): the composition. Each term of the output is checked
// against its formula computed here (PAPER.md Eq. 8-12), invalid inputs and configurations are
// rejected without side effects, and the controller closes the loop on the paper's flexible joint.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "closed_loop.hpp"
#include "control/joint_controller.hpp"
#include "control/paper_gains.hpp"
#include "test_support.hpp"

namespace tjc::control {
namespace {

using test::kPiRef;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

ControllerConfig base_config(Compensation c) {
  ControllerConfig cfg;
  cfg.compensation = c;
  cfg.pd.gravity_torque_nm = 3.6 * 9.81 * 0.325;  // m g lc: exercises the feed-forward too
  return cfg;
}

// A deterministic, varied input sequence (all fields move, none saturates).
ControlInput<double> varied_input(int k) {
  ControlInput<double> in;
  const double t = k * 1e-3;
  in.torque_ref_nm = 1.5 * std::sin(2 * kPiRef * 0.7 * t) + 0.2;
  in.angle_ref_rad = 0.5 * std::sin(kPiRef * t);
  in.velocity_ref_rad_s = 0.5 * kPiRef * std::cos(kPiRef * t);
  in.joint_torque_nm = 1.4 * std::sin(2 * kPiRef * 0.7 * t - 0.1) + 0.25;
  in.link_angle_rad = 0.48 * std::sin(kPiRef * t - 0.05);
  in.link_counts_delta = static_cast<int32_t>(std::lround(60.0 * std::cos(kPiRef * t)));
  in.motor_counts_delta = static_cast<int32_t>(std::lround(40.0 * std::sin(2 * kPiRef * 3 * t)));
  in.applied_motor_torque_nm = 0.01 * std::sin(2 * kPiRef * 2 * t);
  return in;
}

// The first-order velocity filter written out: v += (1 - e^-T/tf) (counts rad/count / T - v).
struct VelocityModel {
  double gain, scale, v = 0.0;
  VelocityModel(double counts_per_rev, double period, double tf)
      : gain(tf > 0 ? 1.0 - std::exp(-period / tf) : 1.0),
        scale(2 * kPiRef / counts_per_rev / period) {}
  double update(int32_t counts) { return v += gain * (counts * scale - v); }
};

TEST(JointController, TorqueModeTracksTheTorqueReferenceWithPi) {
  const ControllerConfig cfg = base_config(Compensation::none);
  JointController<double> c;
  ASSERT_FALSE(c.configure(cfg));
  c.reset(0.0);
  double error_sum = 0.0;
  for (int k = 0; k < 500; ++k) {
    const ControlInput<double> in = varied_input(k);
    const ControlOutput<double> out = c.step(LoopMode::torque, in);
    EXPECT_EQ(out.torque_ref_nm, in.torque_ref_nm);
    EXPECT_FALSE(out.torque_ref_limited);
    EXPECT_EQ(out.compensation_nm, 0.0);
    // Eq. 8: kp e + Ki T sum(e); a few roundings of values < 1: 1e-14.
    const double e = in.torque_ref_nm - in.joint_torque_nm;
    error_sum += e;
    const double expected = cfg.pi.kp * e + cfg.pi.ki * cfg.period_s * error_sum;
    ASSERT_LT(std::fabs(expected), 0.3);  // unsaturated by construction
    ASSERT_NEAR(out.motor_torque_nm, expected, 1e-14) << k;
    EXPECT_FALSE(out.output_saturated);
  }
}

TEST(JointController, PositionModeComputesThePdReferenceWithGravityFeedForward) {
  // Friction compensation: the one that estimates the motor velocity too.
  const ControllerConfig cfg = base_config(Compensation::friction);
  JointController<double> c;
  ASSERT_FALSE(c.configure(cfg));
  c.reset(0.0);
  VelocityModel link(cfg.link_counts_per_rev, cfg.period_s, cfg.link_velocity_filter_s);
  VelocityModel motor(cfg.motor_counts_per_rev, cfg.period_s, cfg.motor_velocity_filter_s);
  for (int k = 0; k < 500; ++k) {
    const ControlInput<double> in = varied_input(k);
    const ControlOutput<double> out = c.step(LoopMode::position, in);
    const double v_link = link.update(in.link_counts_delta);
    const double v_motor = motor.update(in.motor_counts_delta);
    // The filters: a few roundings of values ~ 10 rad/s: 1e-12.
    ASSERT_NEAR(out.link_velocity_rad_s, v_link, 1e-12);
    ASSERT_NEAR(out.motor_velocity_rad_s, v_motor, 1e-12);
    // Eq. 11 plus m g lc sin(q_r): sin_approx is within 3.6e-6 of sin (math_test), times
    // m g lc = 11.5 Nm: 4.2e-5; the velocity difference above times kd is 4e-13.
    const double expected = cfg.pd.kp_nm_per_rad * (in.angle_ref_rad - in.link_angle_rad) +
                            cfg.pd.kd_nm_s_per_rad * (in.velocity_ref_rad_s - v_link) +
                            cfg.pd.gravity_torque_nm * std::sin(in.angle_ref_rad);
    ASSERT_NEAR(out.torque_ref_nm, expected, 3.6e-6 * cfg.pd.gravity_torque_nm + 1e-12) << k;
  }
}

TEST(JointController, PositionModeAddsTheTorqueFeedForwardAndTorqueModeIgnoresIt) {
  const ControllerConfig cfg = base_config(Compensation::none);
  JointController<double> pos, plain, torque;
  for (auto* c : {&pos, &plain, &torque}) {
    ASSERT_FALSE(c->configure(cfg));
    c->reset(0.0);
  }
  for (int k = 0; k < 50; ++k) {
    ControlInput<double> in = varied_input(k);
    ControlInput<double> with_ff = in;
    with_ff.torque_ff_nm = 1.5;
    const double a = pos.step(LoopMode::position, with_ff).torque_ref_nm;
    const double b = plain.step(LoopMode::position, in).torque_ref_nm;
    ASSERT_NEAR(a - b, 1.5, 1e-12) << k;
    ASSERT_EQ(torque.step(LoopMode::torque, with_ff).torque_ref_nm, in.torque_ref_nm);
  }
}

TEST(JointController, CompensationSelectsTheRightTerm) {
  for (Compensation comp : {Compensation::none, Compensation::dob, Compensation::friction}) {
    ControllerConfig cfg = base_config(comp);
    JointController<double> c;
    ASSERT_FALSE(c.configure(cfg));
    c.reset(0.0);
    EXPECT_EQ(c.compensation(), comp);
    // References: the observer and the PI run standalone on the same signals.
    DisturbanceObserver<double> dob;
    DobSignals sig;
    sig.period_s = cfg.period_s;
    sig.motor_rad_per_count = 2 * kPiRef / cfg.motor_counts_per_rev;
    sig.max_motor_torque_nm = 0.3;
    sig.max_counts_per_period =
        cfg.max_motor_velocity_rad_s * cfg.period_s / sig.motor_rad_per_count;
    dob.configure(cfg.dob, sig);
    dob.reset(0.0);
    VelocityModel motor(cfg.motor_counts_per_rev, cfg.period_s, cfg.motor_velocity_filter_s);
    double error_sum = 0.0;
    bool saw_nonzero = false;
    for (int k = 0; k < 400; ++k) {
      const ControlInput<double> in = varied_input(k);
      const ControlOutput<double> out = c.step(LoopMode::torque, in);
      const double v = motor.update(in.motor_counts_delta);
      const double tau_e = dob.update(in.applied_motor_torque_nm, in.motor_counts_delta);
      // The observer runs in every mode, so it is converged when switched in.
      ASSERT_NEAR(c.dob_estimate(), tau_e, 1e-15);
      double expected_comp = 0.0;
      double tol = 0.0;
      if (comp == Compensation::dob) expected_comp = tau_e;
      if (comp == Compensation::friction) {
        // Eq. 12 with libm's tanh: tanh_approx is within 1.1e-4 (math_test), times coulomb.
        expected_comp =
            cfg.friction.coulomb_nm * std::tanh(cfg.friction.tanh_sharpness_s_per_rad * v) +
            cfg.friction.viscous_nm_s_per_rad * v;
        tol = 1.1e-4 * cfg.friction.coulomb_nm + 1e-15;
      }
      ASSERT_NEAR(out.compensation_nm, expected_comp, tol + 1e-15) << k;
      saw_nonzero = saw_nonzero || std::fabs(expected_comp) > 1e-4;
      // Eq. 9-10: tau_m = PI + compensation (inside the limits).
      const double e = in.torque_ref_nm - in.joint_torque_nm;
      error_sum += e;
      const double pi = cfg.pi.kp * e + cfg.pi.ki * cfg.period_s * error_sum;
      ASSERT_NEAR(out.motor_torque_nm, pi + out.compensation_nm, 1e-14) << k;
    }
    EXPECT_EQ(saw_nonzero, comp != Compensation::none);
  }
}

TEST(JointController, TorqueReferenceLimitIsAppliedAndFlaggedInBothModes) {
  ControllerConfig cfg = base_config(Compensation::none);
  cfg.torque_ref_limit_nm = 5.0;
  JointController<double> c;
  ASSERT_FALSE(c.configure(cfg));
  c.reset(0.0);
  ControlInput<double> in;
  in.torque_ref_nm = 7.0;
  ControlOutput<double> out = c.step(LoopMode::torque, in);
  EXPECT_TRUE(out.torque_ref_limited);
  EXPECT_EQ(out.torque_ref_nm, 5.0);
  in.torque_ref_nm = -5.5;
  out = c.step(LoopMode::torque, in);
  EXPECT_TRUE(out.torque_ref_limited);
  EXPECT_EQ(out.torque_ref_nm, -5.0);
  in.torque_ref_nm = 4.9;
  out = c.step(LoopMode::torque, in);
  EXPECT_FALSE(out.torque_ref_limited);
  EXPECT_EQ(out.torque_ref_nm, 4.9);
  // Position mode: 8 Nm/rad * 1 rad + m g lc sin(1) = 17.7 Nm > 5.
  in = ControlInput<double>{};
  in.angle_ref_rad = 1.0;
  out = c.step(LoopMode::position, in);
  EXPECT_TRUE(out.torque_ref_limited);
  EXPECT_EQ(out.torque_ref_nm, 5.0);
}

TEST(JointController, ResetIsBumplessForEveryCompensation) {
  for (Compensation comp : {Compensation::none, Compensation::dob, Compensation::friction}) {
    JointController<double> c;
    ASSERT_FALSE(c.configure(base_config(comp)));
    c.reset(0.12);
    // At rest, holding 0.12 Nm, zero torque error: the command stays 0.12.
    ControlInput<double> in;
    in.applied_motor_torque_nm = 0.12;
    for (int k = 0; k < 20; ++k) {
      const ControlOutput<double> out = c.step(LoopMode::torque, in);
      ASSERT_NEAR(out.motor_torque_nm, 0.12, 1e-12) << static_cast<int>(comp) << " " << k;
    }
  }
}

TEST(JointController, InvalidConfigurationIsReportedAndChangesNothing) {
  ControllerConfig bad = base_config(Compensation::dob);
  bad.pi.ki = kNan;
  JointController<float> fresh;
  const ConfigError e = fresh.configure(bad);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "pi.ki");
  EXPECT_FALSE(fresh.configured());

  // A configured controller keeps its configuration and state through a rejected configure.
  JointController<float> c, twin;
  ASSERT_FALSE(c.configure(base_config(Compensation::dob)));
  ASSERT_FALSE(twin.configure(base_config(Compensation::dob)));
  EXPECT_TRUE(c.configured());
  c.reset(0.0f);
  twin.reset(0.0f);
  auto to_float = [](const ControlInput<double>& d) {
    ControlInput<float> s;
    s.torque_ref_nm = static_cast<float>(d.torque_ref_nm);
    s.joint_torque_nm = static_cast<float>(d.joint_torque_nm);
    s.motor_counts_delta = d.motor_counts_delta;
    s.applied_motor_torque_nm = static_cast<float>(d.applied_motor_torque_nm);
    return s;
  };
  for (int k = 0; k < 100; ++k) {
    c.step(LoopMode::torque, to_float(varied_input(k)));
    twin.step(LoopMode::torque, to_float(varied_input(k)));
  }
  ControllerConfig other = base_config(Compensation::friction);
  other.dob.filter_time_constant_s = 1e-4;  // below the period: rejected
  const ConfigError e2 = c.configure(other);
  ASSERT_TRUE(e2);
  EXPECT_STREQ(e2.field, "dob.filter_time_constant_s");
  EXPECT_TRUE(c.configured());
  EXPECT_EQ(c.compensation(), Compensation::dob);
  for (int k = 100; k < 300; ++k) {
    const ControlOutput<float> a = c.step(LoopMode::torque, to_float(varied_input(k)));
    const ControlOutput<float> b = twin.step(LoopMode::torque, to_float(varied_input(k)));
    ASSERT_EQ(a.motor_torque_nm, b.motor_torque_nm) << k;
  }
}

// Closed loop on the paper's joint (Eq. 1-3, Table 1, n = 100) with Table 2's gains in SI
// (paper_gains.hpp): a torque step of 2 Nm at t = 0.1 s. Returns the largest |torque error| in
// each 200 ms window.
std::vector<double> torque_step_error_envelope(Compensation comp, bool locked, bool friction,
                                               int periods) {
  const ControllerConfig cfg = test::paper_config(comp);
  JointController<double> c;
  EXPECT_FALSE(c.configure(cfg));
  test::FlexibleJoint plant = test::paper_joint(locked);
  if (!friction) plant.p.coulomb = plant.p.viscous = 0.0;
  c.reset(plant.rest_at(0.0));
  const double step = 2.0, t0 = 0.1;
  const test::LoopRecord rec = test::run_closed_loop(
      c, plant, LoopMode::torque, cfg,
      [&](double t, ControlInput<double>& in) { in.torque_ref_nm = t >= t0 ? step : 0.0; },
      periods);
  std::vector<double> envelope(static_cast<std::size_t>(periods / 200), 0.0);
  for (std::size_t k = 0; k < rec.time.size(); ++k) {
    EXPECT_FALSE(rec.outputs[k].output_saturated) << k;  // a linear-range test
    const double err = rec.outputs[k].torque_ref_nm - rec.joint_torque[k];
    envelope[k / 200] = std::fmax(envelope[k / 200], std::fabs(err));
  }
  return envelope;
}

// The paper's set-up, link free under gravity, motor friction 4 mNm coulomb + viscous. The torque
// loop holds tau while the undamped pendulum (7.1 rad/s about asin(2 / 11.5) = 0.175 rad) swings,
// so the error after the transient is the loop's rejection of that motion, not zero.
// Measured max |error| in [0.8, 1.0] s: DOB 0.085 Nm, friction compensator 0.077 Nm (RMS 0.025
// and 0.020). Bound: 0.17 Nm, twice the larger, 8.5 % of the step; the transient's first
// window exceeds it 10 times over (the step itself), so the bound does say "converged".
TEST(JointControllerClosedLoop, TorqueStepOnTheFreeLinkSettlesWithDobAndWithFrictionCompensation) {
  for (Compensation comp : {Compensation::dob, Compensation::friction}) {
    const std::vector<double> env = torque_step_error_envelope(comp, false, true, 1000);
    EXPECT_LT(env[4], 0.17) << static_cast<int>(comp);
    EXPECT_GT(env[0], 10 * 0.17);
  }
}

// Link locked (contact), no friction: the DOB turns the motor into an integrator and the loop is
// linear; the error must decay to the encoder quantisation floor (one motor count is
// ks / n * 2 pi / 16384 = 0.2 mNm of joint torque; measured floor 1.4 mNm). Measured envelope:
// 0.34, 0.10, 0.030 Nm at 0.4, 0.6, 0.8 s (x0.3 per 200 ms), 1.4 mNm from 1.4 s on. Asserted:
// at least x0.5 per window until 1 s, below 5 mNm (3.5x the floor) from 1.6 s on.
TEST(JointControllerClosedLoop, TorqueStepOnTheLockedLinkConvergesWithDob) {
  const std::vector<double> env = torque_step_error_envelope(Compensation::dob, true, false, 2000);
  for (std::size_t w = 1; w < 5; ++w) EXPECT_LT(env[w], 0.5 * env[w - 1]) << w;
  for (std::size_t w = 8; w < env.size(); ++w) EXPECT_LT(env[w], 5e-3) << w;
}

}  // namespace
}  // namespace tjc::control
