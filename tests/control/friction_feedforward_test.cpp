// The friction feed-forward beside the DOB (friction_compensator.hpp, FrictionFeedforward, and
// its path in joint_controller.hpp): off it changes nothing, on it adds tau_C^ s(v) + tau_V^ v at
// the reference's motor velocity, the observer does not cancel it, and float and Q16 agree with
// double.
#include <cmath>
#include <cstdint>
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

ControllerConfig with_feedforward(bool on) {
  ControllerConfig cfg = test::paper_config(Compensation::dob);
  cfg.friction_ff.enabled = on;
  cfg.friction_ff.velocity_band_rad_s = 5.0;
  cfg.friction.coulomb_nm = 8e-3;
  cfg.friction.viscous_nm_s_per_rad = 2e-5;
  return cfg;
}

template <typename S>
bool same_bits(S a, S b) {
  return std::memcmp(&a, &b, sizeof(S)) == 0;
}

template <typename S>
class FrictionFeedforwardScalars : public ::testing::Test {};
using Scalars = ::testing::Types<float, Q16>;
TYPED_TEST_SUITE(FrictionFeedforwardScalars, Scalars);

// Off, the feed-forward's own settings do not matter, and on with a zero friction model it is the
// DOB controller bit for bit (the observer's input less a zero feed-forward is the input): the
// default path is the one the paper scenario and Table 2 were measured on.
TYPED_TEST(FrictionFeedforwardScalars, OffIsTheDobControllerBitForBit) {
  using S = TypeParam;
  ControllerConfig plain = test::paper_config(Compensation::dob);
  const ControllerConfig off = with_feedforward(false);  // its friction model differs too
  ControllerConfig zero = with_feedforward(true);
  zero.friction.coulomb_nm = 0.0;
  zero.friction.viscous_nm_s_per_rad = 0.0;
  JointController<S> a, b, c;
  ASSERT_FALSE(a.configure(plain));
  ASSERT_FALSE(b.configure(off, {80.0, 30.0, 0.1}));
  ASSERT_FALSE(c.configure(zero));
  for (auto* x : {&a, &b, &c}) x->reset(S{});
  for (int k = 0; k < 600; ++k) {
    const ControlInput<S> in = test::convert_input<S>(varied_input(k));
    const LoopMode mode = k < 300 ? LoopMode::torque : LoopMode::position;
    const ControlOutput<S> oa = a.step(mode, in), ob = b.step(mode, in), oc = c.step(mode, in);
    ASSERT_TRUE(same_bits(oa.motor_torque_nm, ob.motor_torque_nm)) << k;
    ASSERT_TRUE(same_bits(oa.motor_torque_nm, oc.motor_torque_nm)) << k;
    ASSERT_TRUE(same_bits(oa.compensation_nm, oc.compensation_nm)) << k;
    ASSERT_TRUE(same_bits(a.dob_estimate(), c.dob_estimate())) << k;
  }
}

// The feed-forward written out in double: v = n (q_r' + d'), d' = tau_r' / (ks + kd s) (tau_r'
// from the reference's increments, through the spring's low-pass of time constant kd / ks), tau_ff
// = tau_C^ clamp(v / band, -1, 1) + tau_V^ v; it is what the compensation adds to the observer's
// estimate, in both modes.
TEST(FrictionFeedforward, AddsCoulombTimesTheReferenceVelocitysSignAndTheViscousTerm) {
  const ControllerConfig cfg = with_feedforward(true);
  const SpringGear spring{80.0, 40.0, 0.2};  // kd / ks = 5 ms
  JointController<double> c;
  ASSERT_FALSE(c.configure(cfg, spring));
  c.reset(0.0);
  const double keep =
      std::exp(-cfg.period_s * spring.stiffness_nm_per_rad / spring.damping_nm_s_per_rad);
  double rate = 0.0, last_ref = 0.0;
  int saturated_positive = 0, saturated_negative = 0, linear = 0;
  for (int k = 0; k < 600; ++k) {
    const LoopMode mode = k < 300 ? LoopMode::torque : LoopMode::position;
    const ControlInput<double> in = varied_input(k);
    const ControlOutput<double> out = c.step(mode, in);
    rate = keep * rate + (1.0 - keep) * spring.gear_ratio / spring.stiffness_nm_per_rad *
                             (out.torque_ref_nm - last_ref) / cfg.period_s;
    last_ref = out.torque_ref_nm;
    const double v =
        rate + (mode == LoopMode::position ? spring.gear_ratio * in.velocity_ref_rad_s : 0.0);
    const double s = std::fmax(-1.0, std::fmin(1.0, v / cfg.friction_ff.velocity_band_rad_s));
    const double ff = cfg.friction.coulomb_nm * s + cfg.friction.viscous_nm_s_per_rad * v;
    ASSERT_NEAR(out.compensation_nm - c.dob_estimate(), ff, 1e-12) << k;
    ASSERT_NEAR(c.compensation_nm(), out.compensation_nm, 1e-15) << k;
    // The sign is the motion's the reference asks for: tau_r rising in torque mode (the spring
    // winds up), q_r' in position mode (n q_r' dominates there: up to 126 rad/s).
    if (s == 1.0) ++saturated_positive;
    if (s == -1.0) ++saturated_negative;
    if (std::fabs(s) < 1.0) ++linear;
  }
  // The sequence covers both signs and the linear band.
  EXPECT_GT(saturated_positive, 50);
  EXPECT_GT(saturated_negative, 50);
  EXPECT_GT(linear, 5);
}

// Steady motion at a constant reference velocity against Coulomb friction: the plant needs
// bm v + Fc. Fed that, the observer with the feed-forward estimates ~0 (the feed-forward already
// supplies Fc) and the compensation is Fc, once; an observer fed the whole applied torque would
// estimate Fc too, and the two would give 2 Fc.
TEST(FrictionFeedforward, TheObserverDoesNotCancelItOrAddToIt) {
  ControllerConfig cfg = with_feedforward(true);
  cfg.friction.viscous_nm_s_per_rad = 0.0;
  cfg.pd.kp_nm_per_rad = 0.0;  // tau_r = 0: only n q_r' sets the reference velocity
  cfg.pd.kd_nm_s_per_rad = 0.0;
  JointController<double> with_ff, dob_only;
  ASSERT_FALSE(with_ff.configure(cfg));
  cfg.friction_ff.enabled = false;
  ASSERT_FALSE(dob_only.configure(cfg));
  with_ff.reset(0.0);
  dob_only.reset(0.0);
  const int32_t counts = 25;  // per period: 9.6 rad/s at the motor
  const double v = counts * 2 * kPiRef / cfg.motor_counts_per_rev / cfg.period_s;
  const double needed = cfg.dob.nominal_damping_nm_s_per_rad * v + cfg.friction.coulomb_nm;
  ControlInput<double> in;
  in.velocity_ref_rad_s = v / 100.0;  // n = 100: the spring's default
  in.motor_counts_delta = counts;
  in.applied_motor_torque_nm = needed;
  ControlOutput<double> a{}, b{};
  for (int k = 0; k < 300; ++k) {
    a = with_ff.step(LoopMode::position, in);
    b = dob_only.step(LoopMode::position, in);
  }
  ASSERT_GT(v, cfg.friction_ff.velocity_band_rad_s);  // s(v) = 1
  EXPECT_NEAR(with_ff.dob_estimate(), 0.0, 2e-5);
  EXPECT_NEAR(a.compensation_nm, cfg.friction.coulomb_nm, 2e-5);
  EXPECT_NEAR(b.compensation_nm, cfg.friction.coulomb_nm, 2e-5);  // the observer alone finds it
}

// Closed loop on the paper's locked joint with the feed-forward on, replayed in float and Q16:
// the bounds are the measured deviations x ~3 (as precision_test.cpp's).
TEST(FrictionFeedforward, FloatAndQ16AgreeWithDoubleInClosedLoop) {
  ControllerConfig cfg = with_feedforward(true);
  cfg.pi.kp = 0.04;
  cfg.pi.ki = 0.3;
  JointController<double> ctl;
  ASSERT_FALSE(ctl.configure(cfg));
  test::FlexibleJoint plant = test::paper_joint(true);
  plant.p.coulomb = 8e-3;
  ctl.reset(plant.rest_at(0.0));
  const test::LoopRecord rec = test::run_closed_loop(
      ctl, plant, LoopMode::torque, cfg,
      [](double t, ControlInput<double>& in) {
        in.torque_ref_nm = 0.3 * std::sin(2 * kPiRef * 30 * t);
      },
      600);
  double peak_ff = 0.0;
  const auto deviation = [&](auto scalar) {
    using S = decltype(scalar);
    using Ops = ScalarOps<S>;
    JointController<S> c;
    EXPECT_FALSE(c.configure(cfg));
    c.reset(S{});
    double worst = 0.0;
    for (std::size_t k = 0; k < rec.inputs.size(); ++k) {
      const ControlOutput<S> out = c.step(LoopMode::torque, test::convert_input<S>(rec.inputs[k]));
      worst = std::fmax(
          worst, std::fabs(Ops::to_double(out.motor_torque_nm) - rec.outputs[k].motor_torque_nm));
    }
    return worst;
  };
  for (const auto& out : rec.outputs) {
    peak_ff = std::fmax(peak_ff, std::fabs(out.compensation_nm));
    ASSERT_FALSE(out.output_saturated);
  }
  EXPECT_GT(peak_ff, 5e-3);  // the feed-forward is at work
  const double f = deviation(float{});
  const double q = deviation(Q16{});
  // Measured: float 1.0e-8 Nm, Q16 4.1e-5 Nm (the DOB's roundings, as in precision_test.cpp).
  EXPECT_LT(f, 3e-8) << f;
  EXPECT_LT(q, 1.2e-4) << q;
}

}  // namespace
}  // namespace tjc::control
