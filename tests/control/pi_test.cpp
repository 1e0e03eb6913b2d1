// PI torque controller (pi_controller.hpp): integral and proportional action, output limits,
// anti-windup by conditional integration, bumpless reset, the offset input inside the limits.
// Typed over double, float and Q16; each tolerance is the rounding of the scalar at hand.
#include <cmath>

#include <gtest/gtest.h>

#include "control/fixed_point.hpp"
#include "control/pi_controller.hpp"
#include "control/scalar.hpp"

namespace tjc::control {
namespace {

template <typename S>
class PiTest : public ::testing::Test {
 protected:
  using Ops = ScalarOps<S>;
  static S v(double x) { return Ops::from_double(x); }
  static double d(S x) { return Ops::to_double(x); }
  // Absolute rounding of one product or conversion of magnitude m: half an LSB in fixed point,
  // relative 2^-24 / 2^-53 in float / double. Coefficients add 2^-29 (ScaledCoef) or the float's
  // own relative rounding.
  static double rounding(double m) {
    if constexpr (std::is_same_v<S, float>) return std::ldexp(1.0, -24) * std::fabs(m);
    if constexpr (std::is_same_v<S, double>) return std::ldexp(1.0, -53) * std::fabs(m);
    return std::ldexp(1.0, -17) + std::ldexp(1.0, -29) * std::fabs(m);
  }
  static PiConfig config(double kp, double ki, double lo, double hi) {
    PiConfig c;
    c.kp = kp;
    c.ki = ki;
    c.output_min_nm = lo;
    c.output_max_nm = hi;
    return c;
  }
};

using Scalars = ::testing::Types<double, float, Q16>;
TYPED_TEST_SUITE(PiTest, Scalars);

TYPED_TEST(PiTest, ConstantErrorRampsTheOutputByKiTimesPeriodPerStep) {
  using S = TypeParam;
  const double ki = 2.0, period = 1e-3, e = 0.5;  // e = 2^-1: exact in every scalar
  PiController<S> pi;
  pi.configure(this->config(0.0, ki, -50.0, 50.0), period);
  ASSERT_FALSE(validate(this->config(0.0, ki, -50.0, 50.0), period));
  for (int k = 1; k <= 2000; ++k) {
    const PiOutput<S> out = pi.step(this->v(e), this->v(0.0));
    const double expected = k * ki * period * e;  // the sum of errors is exact (k e <= 1000)
    // Output = (exact sum) * (Ki T rounded): the coefficient's rounding times the output, plus
    // the product's rounding; both relative to the output (fixed point: +0.5 LSB).
    const double tol = 2.0 * this->rounding(expected) + 1e-300;
    ASSERT_NEAR(this->d(out.total), expected, tol) << "step " << k;
    ASSERT_FALSE(out.saturated);
  }
}

TYPED_TEST(PiTest, ProportionalPartIsKpTimesError) {
  using S = TypeParam;
  PiController<S> pi;
  pi.configure(this->config(0.0109, 0.0, -0.3, 0.3), 1e-3);
  for (double e : {-20.0, -1.0, -0.01, 0.0, 0.37, 5.0, 25.0}) {
    const double expected = 0.0109 * this->d(this->v(e));
    const PiOutput<S> out = pi.step(this->v(e), this->v(0.0));
    ASSERT_NEAR(this->d(out.total), expected, this->rounding(expected) * 2.0 + 1e-300) << e;
    EXPECT_FALSE(out.saturated);
  }
  // No integral: the same error gives the same output again.
  EXPECT_EQ(this->d(pi.step(this->v(5.0), this->v(0.0)).total),
            this->d(pi.step(this->v(5.0), this->v(0.0)).total));
}

TYPED_TEST(PiTest, OutputIsClampedToTheLimitsAndFlagged) {
  using S = TypeParam;
  PiController<S> pi;
  pi.configure(this->config(0.0109, 1.04, -0.2, 0.3), 1e-3);
  const PiOutput<S> high = pi.step(this->v(1000.0), this->v(0.0));
  EXPECT_EQ(this->d(high.total), this->d(this->v(0.3)));
  EXPECT_TRUE(high.saturated);
  pi.reset(this->v(0.0));
  const PiOutput<S> low = pi.step(this->v(-1000.0), this->v(0.0));
  EXPECT_EQ(this->d(low.total), this->d(this->v(-0.2)));
  EXPECT_TRUE(low.saturated);
}

TYPED_TEST(PiTest, AntiWindupLeavesTheLimitRightAfterTheErrorChangesSign) {
  using S = TypeParam;
  const double kp = 0.0109, ki = 1.04, period = 1e-3, hi = 0.3;
  PiController<S> pi;
  pi.configure(this->config(kp, ki, -hi, hi), period);
  // 5 s of a +10 Nm error: kp e = 0.109 does not saturate alone, the integral gets there in
  // (0.3 - 0.109) / (ki T e) = 18 steps and then sits in the limit for 4982 more.
  const int saturated_steps = 5000;
  for (int k = 0; k < saturated_steps; ++k) pi.step(this->v(10.0), this->v(0.0));
  ASSERT_EQ(this->d(pi.step(this->v(10.0), this->v(0.0)).total), this->d(this->v(hi)));
  // Conditional integration stopped the integral at about hi - kp e; it never exceeds hi.
  EXPECT_LE(this->d(pi.integral_output()), hi - kp * 10.0 + ki * period * 10.0 + 1e-6);

  // The error changes sign to -1 Nm.
  int steps_to_leave = 0;
  while (this->d(pi.step(this->v(-1.0), this->v(0.0)).total) >= hi - 1e-9) {
    ++steps_to_leave;
    ASSERT_LT(steps_to_leave, 100000);
  }
  EXPECT_LE(steps_to_leave, 2);  // the first step below the limit is the first or second one

  // A naive integrator would have summed 5001 * 10 * ki T = 52 Nm and must unwind it at
  // ki T * 1 Nm per step before leaving: (52 + kp - hi) / (ki T) ~ 49700 steps.
  const double naive_integral = (saturated_steps + 1) * 10.0 * ki * period;
  const double naive_steps = (naive_integral - kp - hi) / (ki * period * 1.0);
  EXPECT_GT(naive_steps, 1000.0 * (steps_to_leave + 1));
}

TYPED_TEST(PiTest, SustainedErrorDrivesTheOutputAllTheWayToTheLimit) {
  using S = TypeParam;
  const double kp = 0.0109, ki = 1.04, period = 1e-3;
  for (double e : {0.7, 3.0, 10.0, 27.0, -0.7, -3.0, -10.0, -27.0}) {  // kp |e| below the limit
    PiController<S> pi;
    pi.configure(this->config(kp, ki, -0.3, 0.3), period);
    PiOutput<S> out{};
    // The integral needs at most 0.3 / (Ki T |e|) = 413 steps for |e| = 0.7.
    for (int k = 0; k < 1000; ++k) out = pi.step(this->v(e), this->v(0.0));
    EXPECT_EQ(this->d(out.total), this->d(this->v(e > 0 ? 0.3 : -0.3))) << e;
    EXPECT_TRUE(out.saturated) << e;
  }
}

TYPED_TEST(PiTest, BumplessResetGivesTheRequestedOutputWithZeroError) {
  using S = TypeParam;
  PiController<S> pi;
  const double ki = 1.04, period = 1e-3;
  pi.configure(this->config(0.0109, ki, -0.3, 0.3), period);
  for (double u0 : {-0.25, -0.01, 0.0, 0.1234, 0.29}) {
    pi.reset(this->v(u0));
    const double got = this->d(pi.step(this->v(0.0), this->v(0.0)).total);
    // reset stores u0 / (Ki T) rounded (fixed: 0.5 LSB, relative to u0 / (Ki T) ~ 1e3 u0) and
    // the step multiplies by Ki T again (0.5 LSB); the two coefficients add 2 x 2^-29 relative.
    const double sum_rounding = this->rounding(u0 / (ki * period)) * ki * period;
    ASSERT_NEAR(got, this->d(this->v(u0)), sum_rounding + 2.0 * this->rounding(u0) + 1e-300) << u0;
  }
  // A reset beyond the limits is clamped to them.
  pi.reset(this->v(2.0));
  EXPECT_NEAR(this->d(pi.step(this->v(0.0), this->v(0.0)).total), 0.3, 3.0 * this->rounding(300.0));
}

TYPED_TEST(PiTest, OffsetIsAddedInsideTheLimitsAndAntiWindupSeesIt) {
  using S = TypeParam;
  const double kp = 0.0109, ki = 1.04, period = 1e-3;
  PiController<S> pi;
  pi.configure(this->config(kp, ki, -0.3, 0.3), period);
  // Offset alone below the limit: passes through.
  const double offset = 0.25;
  PiOutput<S> out = pi.step(this->v(0.0), this->v(offset));
  EXPECT_NEAR(this->d(out.total), offset, this->rounding(offset) * 2.0 + 1e-300);
  EXPECT_FALSE(out.saturated);
  // Offset plus proportional beyond the limit: clamped, flagged, and the integral does not grow
  // while the positive error drives further into the limit.
  const double integral_before = this->d(pi.integral_output());
  for (int k = 0; k < 1000; ++k) {
    out = pi.step(this->v(10.0), this->v(offset));
    ASSERT_EQ(this->d(out.total), this->d(this->v(0.3)));
    ASSERT_TRUE(out.saturated);
  }
  EXPECT_EQ(this->d(pi.integral_output()), integral_before);
  // Remove the offset: the output is the unwound PI alone, kp e + (unchanged) integral.
  out = pi.step(this->v(10.0), this->v(0.0));
  EXPECT_NEAR(this->d(out.total), kp * 10.0 + ki * period * 10.0 + integral_before,
              4.0 * this->rounding(0.3) + 1e-12);
  // The negative side mirrors it.
  pi.reset(this->v(0.0));
  out = pi.step(this->v(-10.0), this->v(-offset));
  EXPECT_EQ(this->d(out.total), this->d(this->v(-0.3)));
  EXPECT_TRUE(out.saturated);
  EXPECT_EQ(this->d(pi.integral_output()), 0.0);
  // A negative error with a large positive offset integrates (it drives out of the limit).
  pi.reset(this->v(0.0));
  out = pi.step(this->v(-1.0), this->v(0.5));
  EXPECT_TRUE(out.saturated);
  EXPECT_LT(this->d(pi.integral_output()), 0.0);
}

}  // namespace
}  // namespace tjc::control
