// Precision of the float and Q16 controllers against double on the same input sequence, and
// saturation (never wrap-around) on extreme inputs.
//
// The sequence: the paper's experiment-like motion q_r = 0.5 sin(pi t), position mode, gravity
// feed-forward, Table 2 gains, the double controller in closed loop with the flexible joint
// (link free, motor friction), 4 s. The recorded ControlInputs are then replayed open loop, so
// the three scalars see exactly the same numbers (converted once).
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "closed_loop.hpp"
#include "control/fixed_point.hpp"
#include "control/joint_controller.hpp"

namespace tjc::control {
namespace {

using test::kPiRef;

ControllerConfig experiment_config(Compensation c) {
  ControllerConfig cfg = test::paper_config(c);
  cfg.pd.gravity_torque_nm = 3.6 * 9.81 * 0.325;
  return cfg;
}

struct Recording {
  ControllerConfig cfg;
  double hold;
  test::LoopRecord rec;
};

Recording record_experiment(Compensation c) {
  Recording r;
  r.cfg = experiment_config(c);
  JointController<double> ctl;
  EXPECT_FALSE(ctl.configure(r.cfg));
  test::FlexibleJoint plant = test::paper_joint(false);
  r.hold = plant.rest_at(0.0);
  ctl.reset(r.hold);
  r.rec = test::run_closed_loop(
      ctl, plant, LoopMode::position, r.cfg,
      [](double t, ControlInput<double>& in) {
        in.angle_ref_rad = 0.5 * std::sin(kPiRef * t);
        in.velocity_ref_rad_s = 0.5 * kPiRef * std::cos(kPiRef * t);
      },
      4000);
  return r;
}

struct Deviation {
  double max_motor_torque = 0.0;
  double max_compensation = 0.0;
};

template <typename S>
Deviation replay(const Recording& r) {
  using Ops = ScalarOps<S>;
  JointController<S> ctl;
  EXPECT_FALSE(ctl.configure(r.cfg));
  ctl.reset(Ops::from_double(r.hold));
  Deviation dev;
  for (std::size_t k = 0; k < r.rec.inputs.size(); ++k) {
    const ControlOutput<S> out =
        ctl.step(LoopMode::position, test::convert_input<S>(r.rec.inputs[k]));
    const ControlOutput<double>& ref = r.rec.outputs[k];
    EXPECT_EQ(out.output_saturated, ref.output_saturated) << k;
    dev.max_motor_torque = std::fmax(
        dev.max_motor_torque, std::fabs(Ops::to_double(out.motor_torque_nm) - ref.motor_torque_nm));
    dev.max_compensation = std::fmax(
        dev.max_compensation, std::fabs(Ops::to_double(out.compensation_nm) - ref.compensation_nm));
  }
  return dev;
}

// The experiment stays inside the limits (a precision test, not a saturation test), and the
// double replay reproduces the closed loop bit for bit (the controller is deterministic).
void check_recording(const Recording& r) {
  double peak = 0.0;
  for (const auto& out : r.rec.outputs) {
    ASSERT_FALSE(out.output_saturated);
    peak = std::fmax(peak, std::fabs(out.motor_torque_nm));
  }
  EXPECT_GT(peak, 0.02);  // the motion is not trivial: tens of mNm of motor torque
  const Deviation d = replay<double>(r);
  EXPECT_EQ(d.max_motor_torque, 0.0);
}

// Bounds: measured deviation times ~3, the measurement written next to each.
// What sets them: float keeps 24 bits, so the 0.5 rad angles (ulp 6e-8 rad -> 8 Nm/rad * 6e-8
// = 5e-7 Nm of tau_r -> x kp 0.011 on the motor) and the DOB's velocity branch (terms of up to
// ~0.5 Nm cancelling to mNm, u = 6e-8) dominate; Q16's LSB is 1.5e-5 in every signal, and the
// DOB output alone rounds to half of it, twice.
TEST(Precision, DobControllerFloatAndQ16AgainstDoubleOnTheExperiment) {
  const Recording r = record_experiment(Compensation::dob);
  check_recording(r);
  const Deviation f = replay<float>(r);
  const Deviation q = replay<Q16>(r);
  // Measured (motor torque, Nm): float 1.74e-7 (DOB term 1.73e-7), Q16 3.14e-5 (DOB 1.89e-5).
  EXPECT_LT(f.max_motor_torque, 5e-7);
  EXPECT_LT(f.max_compensation, 5e-7);
  EXPECT_LT(q.max_motor_torque, 1e-4);
  EXPECT_LT(q.max_compensation, 6e-5);
}

TEST(Precision, FrictionControllerFloatAndQ16AgainstDoubleOnTheExperiment) {
  const Recording r = record_experiment(Compensation::friction);
  check_recording(r);
  const Deviation f = replay<float>(r);
  const Deviation q = replay<Q16>(r);
  // Measured (motor torque, Nm): float 1.13e-7 (friction term 1.4e-9), Q16 2.78e-5 (9.8e-6).
  EXPECT_LT(f.max_motor_torque, 4e-7);
  EXPECT_LT(f.max_compensation, 5e-9);
  EXPECT_LT(q.max_motor_torque, 1e-4);
  EXPECT_LT(q.max_compensation, 3e-5);
}

// Extreme inputs: every output stays inside the PI limits, with the sign the input calls for,
// and keeps it while the input is held (a wrapped integer or an overflowed float would flip it).
template <typename S>
class Extremes : public ::testing::Test {};
using Scalars = ::testing::Types<double, float, Q16>;
TYPED_TEST_SUITE(Extremes, Scalars);

// expected_sign: +1 / -1 for every step, 0 for "no sign expected", 2 for "the sign of the double
// controller on the same input wherever its output or its DOB saturates" (for the DOB, whose
// estimate of a held velocity step follows Q31's impulse response, which changes sign at t = 3 fc).
template <typename S>
void hold_and_expect(Compensation comp, LoopMode mode, const ControlInput<double>& held,
                     int expected_sign, const char* what, double gravity_nm = 3.6 * 9.81 * 0.325) {
  using Ops = ScalarOps<S>;
  ControllerConfig cfg = experiment_config(comp);
  cfg.pd.gravity_torque_nm = gravity_nm;
  JointController<S> ctl;
  JointController<double> reference;
  ASSERT_FALSE(ctl.configure(cfg));
  ASSERT_FALSE(reference.configure(cfg));
  ctl.reset(S{});
  reference.reset(0.0);
  const ControlInput<S> in = test::convert_input<S>(held);
  int compared = 0;
  for (int k = 0; k < 300; ++k) {
    const ControlOutput<S> out = ctl.step(mode, in);
    const ControlOutput<double> ref = reference.step(mode, held);
    const double u = Ops::to_double(out.motor_torque_nm);
    if (expected_sign == 2) {
      if (ref.output_saturated || ref.dob_saturated) {
        ASSERT_EQ(u > 0, ref.motor_torque_nm > 0) << what << " step " << k << " u " << u;
        ++compared;
      }
      ASSERT_GE(u, Ops::to_double(Ops::from_double(cfg.pi.output_min_nm))) << what << " step " << k;
      ASSERT_LE(u, Ops::to_double(Ops::from_double(cfg.pi.output_max_nm))) << what << " step " << k;
      continue;
    }
    ASSERT_TRUE(std::isfinite(u)) << what << " step " << k;
    ASSERT_GE(u, Ops::to_double(Ops::from_double(cfg.pi.output_min_nm))) << what << " step " << k;
    ASSERT_LE(u, Ops::to_double(Ops::from_double(cfg.pi.output_max_nm))) << what << " step " << k;
    if (expected_sign != 0) {
      ASSERT_EQ(u > 0 ? 1 : (u < 0 ? -1 : 0), expected_sign) << what << " step " << k << " u " << u;
    }
  }
  if (expected_sign == 2) {
    EXPECT_GT(compared, 100) << what;
  }
}

TYPED_TEST(Extremes, HugeTorqueErrorsSaturateWithTheirSign) {
  for (Compensation comp : {Compensation::none, Compensation::dob, Compensation::friction}) {
    ControlInput<double> in;
    in.torque_ref_nm = 1e6;
    in.joint_torque_nm = -1e6;
    hold_and_expect<TypeParam>(comp, LoopMode::torque, in, +1, "+1e6 Nm");
    in.torque_ref_nm = -1e6;
    in.joint_torque_nm = 1e6;
    hold_and_expect<TypeParam>(comp, LoopMode::torque, in, -1, "-1e6 Nm");
    in = ControlInput<double>{};
    in.joint_torque_nm = -1e30;  // the measured torque alone, far beyond any range
    hold_and_expect<TypeParam>(comp, LoopMode::torque, in, +1, "sensor -1e30");
    in = ControlInput<double>{};
    in.applied_motor_torque_nm = 1e6;  // the DOB sees an absurd held torque
    hold_and_expect<TypeParam>(comp, LoopMode::torque, in, comp == Compensation::dob ? 1 : 0,
                               "applied 1e6");
  }
}

TYPED_TEST(Extremes, HugeEncoderIncrementsSaturateWithoutWrapping) {
  constexpr int32_t kMax = std::numeric_limits<int32_t>::max();
  constexpr int32_t kMin = std::numeric_limits<int32_t>::min();
  for (int32_t delta : {kMax, kMin, 1 << 24, -(1 << 24)}) {
    const int sign = delta > 0 ? 1 : -1;
    ControlInput<double> in;
    in.motor_counts_delta = delta;
    // Friction compensation follows the motor velocity's sign. The DOB reads the acceleration
    // and drag that the (zero) applied torque cannot explain as a disturbance, of the opposite
    // sign at first, then Q31's negative lobe; it must saturate where double does, alike.
    hold_and_expect<TypeParam>(Compensation::friction, LoopMode::torque, in, sign,
                               "motor, friction");
    hold_and_expect<TypeParam>(Compensation::dob, LoopMode::torque, in, 2, "motor, dob");
    // Link increments feed the PD's damping term: q' of the link's sign gives tau_r of the
    // opposite sign, saturated at the torque-reference limit, and the PI follows.
    ControlInput<double> link;
    link.link_counts_delta = delta;
    hold_and_expect<TypeParam>(Compensation::none, LoopMode::position, link, -sign, "link, pd");
  }
}

TYPED_TEST(Extremes, HugeAnglesSaturateWithTheirSign) {
  // q_r - q far beyond Q16's range, and beyond float's square (1e30: q_r^2 overflows inside the
  // gravity feed-forward's sine): the PD saturates at the torque-reference limit, with and
  // without the feed-forward (a zero gravity gain times an infinite sine was NaN).
  for (double angle : {1e6, 1e30}) {
    ControlInput<double> in;
    in.angle_ref_rad = angle;
    in.link_angle_rad = -angle;
    hold_and_expect<TypeParam>(Compensation::none, LoopMode::position, in, +1, "angle +");
    hold_and_expect<TypeParam>(Compensation::none, LoopMode::position, in, +1, "angle +", 0.0);
    in.angle_ref_rad = -angle;
    in.link_angle_rad = angle;
    hold_and_expect<TypeParam>(Compensation::none, LoopMode::position, in, -1, "angle -");
    hold_and_expect<TypeParam>(Compensation::dob, LoopMode::position, in, -1, "angle -", 0.0);
  }
}

}  // namespace
}  // namespace tjc::control
