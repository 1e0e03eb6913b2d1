// The reference feed-forward (2-DOF, reference_feedforward.hpp and its paths in
// joint_controller.hpp): off it changes nothing, on it drives the locked joint's nominal model
// through the prefiltered reference without the feedback, the observer does not cancel it, and
// float and Q16 agree with double.
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include <gtest/gtest.h>

#include "closed_loop.hpp"
#include "control/fixed_point.hpp"
#include "control/joint_controller.hpp"

namespace tjc::control {
namespace {

using test::kPiRef;

ControlInput<double> varied_input(int k) {
  ControlInput<double> in;
  const double t = k * 1e-3;
  in.torque_ref_nm = 1.5 * std::sin(2 * kPiRef * 7 * t) + 0.2;
  in.angle_ref_rad = 0.5 * std::sin(kPiRef * t);
  in.velocity_ref_rad_s = 0.5 * kPiRef * std::cos(kPiRef * t);
  in.joint_torque_nm = 1.4 * std::sin(2 * kPiRef * 7 * t - 0.1) + 0.25;
  in.link_angle_rad = 0.48 * std::sin(kPiRef * t - 0.05);
  in.link_counts_delta = static_cast<int32_t>(std::lround(60.0 * std::cos(kPiRef * t)));
  in.motor_counts_delta = static_cast<int32_t>(std::lround(40.0 * std::sin(2 * kPiRef * 3 * t)));
  in.applied_motor_torque_nm = 0.01 * std::sin(2 * kPiRef * 2 * t);
  return in;
}

// The paper's joint model (n 100, ks 52.846, kd 1.312: kd / ks = 25 ms).
const SpringGear kSpring{};

template <typename S>
bool same_bits(S a, S b) {
  return std::memcmp(&a, &b, sizeof(S)) == 0;
}

template <typename S>
class ReferenceFeedforwardScalars : public ::testing::Test {};
using Scalars = ::testing::Types<float, Q16>;
TYPED_TEST_SUITE(ReferenceFeedforwardScalars, Scalars);

// Off, its own setting does not matter: every compensation (and the DOB with the friction
// feed-forward) is the controller without it, bit for bit, outputs and telemetry accessors alike.
TYPED_TEST(ReferenceFeedforwardScalars, OffIsTheControllerWithoutItBitForBit) {
  using S = TypeParam;
  for (const Compensation comp : {Compensation::dob, Compensation::friction, Compensation::none}) {
    for (const bool friction_ff : {false, true}) {
      ControllerConfig plain = test::paper_config(comp);
      plain.friction_ff.enabled = friction_ff && comp == Compensation::dob;
      ControllerConfig off = plain;
      off.reference_ff.prefilter_time_constant_s = 0.007;
      JointController<S> a, b;
      ASSERT_FALSE(a.configure(plain, kSpring));
      ASSERT_FALSE(b.configure(off, kSpring));
      a.reset(S{});
      b.reset(S{});
      for (int k = 0; k < 600; ++k) {
        const ControlInput<S> in = test::convert_input<S>(varied_input(k));
        const LoopMode mode = k < 300 ? LoopMode::torque : LoopMode::position;
        const ControlOutput<S> oa = a.step(mode, in), ob = b.step(mode, in);
        ASSERT_TRUE(same_bits(oa.motor_torque_nm, ob.motor_torque_nm)) << k;
        ASSERT_TRUE(same_bits(oa.compensation_nm, ob.compensation_nm)) << k;
        ASSERT_TRUE(same_bits(a.compensation_nm(), b.compensation_nm())) << k;
        ASSERT_TRUE(same_bits(a.dob_estimate(), b.dob_estimate())) << k;
      }
    }
  }
}

// The feed-forward alone (no feedback, no compensation) on the locked joint without friction and
// with exact sensors: the joint torque follows the prefiltered reference, i.e. u_ff is the
// locked joint's inverse model. Without it (the same zero feedback) the joint torque stays 0.
TEST(ReferenceFeedforward, DrivesTheLockedJointAlongThePrefilteredReference) {
  ControllerConfig cfg = test::paper_config(Compensation::none);
  cfg.pi.kp = 0.0;
  cfg.pi.ki = 0.0;
  cfg.reference_ff.enabled = true;
  cfg.reference_ff.prefilter_time_constant_s = 0.002;
  test::FlexibleJoint plant = test::paper_joint(true);
  plant.p.coulomb = 0.0;
  plant.p.viscous = 0.0;
  // The nominal model is the plant's.
  cfg.dob.nominal_inertia_kg_m2 = plant.p.jm;
  cfg.dob.nominal_damping_nm_s_per_rad = plant.p.bm;
  const SpringGear spring{plant.p.n, plant.p.ks, plant.p.kd};
  JointController<double> ctl;
  ASSERT_FALSE(ctl.configure(cfg, spring));
  ctl.reset(0.0);
  const auto reference = [](double t) { return 0.5 * std::sin(2 * kPiRef * 20 * t); };
  const test::LoopRecord rec = test::run_closed_loop(
      ctl, plant, LoopMode::torque, cfg,
      [&](double t, ControlInput<double>& in) { in.torque_ref_nm = reference(t); }, 400, 4);
  // The prefiltered reference, the two sections x += b (u - x) run here on the same samples.
  const double b = 1 - std::exp(-cfg.period_s / cfg.reference_ff.prefilter_time_constant_s);
  double x1 = 0, x2 = 0, sq_err = 0, sq_ref = 0;
  std::complex<double> acc, acc_ref;
  for (std::size_t k = 0; k + 1 < rec.time.size(); ++k) {
    x1 += b * (rec.inputs[k].torque_ref_nm - x1);
    x2 += b * (x1 - x2);
    if (k < 200) continue;
    // The command computed from x2[k] is held over the next period: tau[k + 1].
    sq_err += std::pow(rec.joint_torque[k + 1] - x2, 2);
    sq_ref += x2 * x2;
    acc += rec.joint_torque[k] * std::polar(1.0, -2 * kPiRef * 20 * rec.time[k]);
    acc_ref += reference(rec.time[k]) * std::polar(1.0, -2 * kPiRef * 20 * rec.time[k]);
  }
  // Measured: 0.7 % RMS; gain 0.943 and lag 28.9 degrees (the continuous prefilter's 0.941 and
  // 28.2 degrees at 20 Hz).
  EXPECT_LT(std::sqrt(sq_err / sq_ref), 0.02) << std::sqrt(sq_err / sq_ref);
  EXPECT_NEAR(std::abs(acc / acc_ref), 0.94, 0.03);
  EXPECT_NEAR(-std::arg(acc / acc_ref) * 180 / kPiRef, 28.2, 3.0);
}

// With the DOB: the observer is fed the applied torque less the spring part x2 / n, so on an
// exact plant tracking the reference it estimates ~0 (fed the whole applied torque it would
// estimate the spring torque / n too, and the command would carry it twice).
TEST(ReferenceFeedforward, TheObserverDoesNotCancelIt) {
  ControllerConfig cfg = test::paper_config(Compensation::dob);
  cfg.pi.kp = 0.01;
  cfg.pi.ki = 0.3;
  cfg.reference_ff.enabled = true;
  test::FlexibleJoint plant = test::paper_joint(true);
  plant.p.coulomb = 0.0;
  plant.p.viscous = 0.0;
  cfg.dob.nominal_inertia_kg_m2 = plant.p.jm;
  cfg.dob.nominal_damping_nm_s_per_rad = plant.p.bm;
  JointController<double> ctl;
  ASSERT_FALSE(ctl.configure(cfg, {plant.p.n, plant.p.ks, plant.p.kd}));
  ctl.reset(0.0);
  const test::LoopRecord rec = test::run_closed_loop(
      ctl, plant, LoopMode::torque, cfg,
      [](double t, ControlInput<double>& in) { in.torque_ref_nm = t > 0.05 ? 3.0 : 0.0; }, 400, 4);
  // At rest at 3 Nm the spring holds 0.03 Nm of motor torque: the observer estimates none of it.
  EXPECT_NEAR(rec.joint_torque.back(), 3.0, 0.01);
  EXPECT_NEAR(ctl.dob_estimate(), 0.0, 2e-4);
  EXPECT_NEAR(rec.outputs.back().compensation_nm, 0.03, 5e-4);
  // And it tracked without the feedback's help: the integral carries almost nothing.
  EXPECT_NEAR(rec.outputs.back().motor_torque_nm, 0.03, 5e-4);
}

// Closed loop on the paper's locked joint with friction, replayed in float and Q16 (both modes:
// the link's reference velocity enters in position mode): the bounds are the measured deviations
// x ~3.
TEST(ReferenceFeedforward, FloatAndQ16AgreeWithDoubleInClosedLoop) {
  for (const bool friction_ff : {false, true}) {
    ControllerConfig cfg = test::paper_config(Compensation::dob);
    cfg.pi.kp = 0.02;
    cfg.pi.ki = 0.3;
    cfg.reference_ff.enabled = true;
    cfg.friction_ff.enabled = friction_ff;
    JointController<double> ctl;
    ASSERT_FALSE(ctl.configure(cfg, kSpring));
    test::FlexibleJoint plant = test::paper_joint(true);
    ctl.reset(plant.rest_at(0.0));
    test::LoopRecord rec = test::run_closed_loop(
        ctl, plant, LoopMode::torque, cfg,
        [](double t, ControlInput<double>& in) {
          in.torque_ref_nm = 0.3 * std::sin(2 * kPiRef * 30 * t) + (t > 0.3 ? 2.0 : 0.0);
          in.velocity_ref_rad_s = 0.5 * std::cos(2 * kPiRef * t);
        },
        600);
    const auto deviation = [&](auto scalar) {
      using S = decltype(scalar);
      using Ops = ScalarOps<S>;
      JointController<S> c;
      EXPECT_FALSE(c.configure(cfg, kSpring));
      c.reset(S{});
      double worst = 0.0;
      for (std::size_t k = 0; k < rec.inputs.size(); ++k) {
        const LoopMode mode = k < 300 ? LoopMode::torque : LoopMode::position;
        const ControlOutput<S> out = c.step(mode, test::convert_input<S>(rec.inputs[k]));
        worst = std::fmax(
            worst, std::fabs(Ops::to_double(out.motor_torque_nm) - rec.outputs[k].motor_torque_nm));
      }
      return worst;
    };
    // The reference in double, replayed in both modes too.
    JointController<double> replay;
    ASSERT_FALSE(replay.configure(cfg, kSpring));
    replay.reset(0.0);
    double peak_ff = 0.0;
    for (std::size_t k = 0; k < rec.inputs.size(); ++k) {
      const LoopMode mode = k < 300 ? LoopMode::torque : LoopMode::position;
      rec.outputs[k] = replay.step(mode, rec.inputs[k]);
      peak_ff = std::fmax(peak_ff, std::fabs(rec.outputs[k].compensation_nm));
    }
    EXPECT_GT(peak_ff, 0.02);  // the feed-forward is at work
    const double f = deviation(float{});
    const double q = deviation(Q16{});
    // Measured: float 9e-8 to 1e-7 Nm, Q16 4e-5 to 5e-5 Nm.
    EXPECT_LT(f, 3e-7) << f;
    EXPECT_LT(q, 1.5e-4) << q;
  }
}

TEST(ReferenceFeedforward, ValidationNamesTheField) {
  ControllerConfig cfg = test::paper_config(Compensation::dob);
  cfg.reference_ff.enabled = true;
  cfg.reference_ff.prefilter_time_constant_s = 0.5e-3;  // below the period
  JointController<float> c;
  ConfigError e = c.configure(cfg, kSpring);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "reference_ff.prefilter_time_constant_s");
  cfg.reference_ff.prefilter_time_constant_s = 0.002;
  e = c.configure(cfg, {100.0, 50.0, 0.05});  // kd / ks = 1 ms
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "model.damping_nm_s_per_rad");
  // Off, neither is checked: the default configuration never fails on them.
  cfg.reference_ff.enabled = false;
  cfg.reference_ff.prefilter_time_constant_s = 0.0;
  EXPECT_FALSE(c.configure(cfg, {100.0, 50.0, 0.0}));
}

}  // namespace
}  // namespace tjc::control
