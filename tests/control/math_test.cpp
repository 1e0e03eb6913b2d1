// sin_approx and tanh_approx against libm, for double, float and Q16. The bound at each point is
// (approximation error of the formula in exact arithmetic) + (rounding of the scalar), the second
// propagated operation by operation with a first-order error model of the scalar:
//   float/double: every + - * / rounds to nearest: relative error <= 2^-24 / 2^-53 of the result;
//   Q16: + and - are exact (no saturation at these magnitudes), * and / round to 0.5 LSB = 2^-17,
//        a ScaledCoef keeps 2^-29 relative, a constant from_double is off by its own rounding.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "control/fixed_point.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::control {
namespace {

// A value computed in exact arithmetic (long double is exact enough: 2^-64) and a bound on how far
// the scalar S's computation of the same expression can be from it.
template <typename S>
struct Tracked {
  long double v;
  long double e;
};

template <typename S>
struct ErrorModel {
  using Ops = ScalarOps<S>;
  static long double rel() {
    if constexpr (std::is_same_v<S, float>) return std::ldexp(1.0L, -24);
    if constexpr (std::is_same_v<S, double>) return std::ldexp(1.0L, -53);
    return 0.0L;
  }
  static long double half_lsb() {
    if constexpr (Ops::kIsFloatingPoint) return 0.0L;
    return std::ldexp(1.0L, -17);
  }
  // Rounding of a product or quotient with magnitude m.
  static long double round_mul(long double m) { return rel() * m + half_lsb(); }
  // Rounding of a sum with magnitude m (exact in fixed point).
  static long double round_add(long double m) { return rel() * m; }
  static Tracked<S> constant(double c) {
    const long double lc = static_cast<long double>(c);
    return {lc, std::fabs(static_cast<long double>(Ops::to_double(Ops::from_double(c))) - lc)};
  }
  static long double coef_error(double c) {
    if constexpr (Ops::kIsFloatingPoint) {
      return std::fabs(static_cast<long double>(static_cast<S>(c)) - static_cast<long double>(c));
    } else {
      return std::fabs(static_cast<long double>(ScaledCoef::from_double(c).to_double()) -
                       static_cast<long double>(c));
    }
  }
  static Tracked<S> mul(Tracked<S> a, Tracked<S> b) {
    const long double v = a.v * b.v;
    const long double e = std::fabs(a.v) * b.e + std::fabs(b.v) * a.e + a.e * b.e;
    return {v, e + round_mul(std::fabs(v) + e)};
  }
  static Tracked<S> mul_coef(Tracked<S> a, double c) {
    const long double v = a.v * static_cast<long double>(c);
    const long double e =
        std::fabs(a.v) * coef_error(c) + std::fabs(static_cast<long double>(c)) * a.e;
    return {v, e + round_mul(std::fabs(v) + e)};
  }
  static Tracked<S> add(Tracked<S> a, Tracked<S> b) {
    const long double v = a.v + b.v;
    return {v, a.e + b.e + round_add(std::fabs(v) + a.e + b.e)};
  }
  static Tracked<S> neg(Tracked<S> a) { return {-a.v, a.e}; }
  static Tracked<S> div(Tracked<S> n, Tracked<S> d) {
    const long double v = n.v / d.v;
    const long double e = (n.e + std::fabs(v) * d.e) / (std::fabs(d.v) - d.e);
    return {v, e + round_mul(std::fabs(v) + e)};
  }
};

// sin_approx's operations replayed on Tracked values: returns the exact value of the degree-9
// polynomial at the exactly reduced argument, the rounding bound, and the reduced argument.
template <typename S>
struct SinAnalysis {
  long double rounding;
  long double reduced;  // exact reduced and folded argument, |r| <= pi/2
};

template <typename S>
SinAnalysis<S> analyse_sin(S x_s) {
  using M = ErrorModel<S>;
  const long double x = static_cast<long double>(ScalarOps<S>::to_double(x_s));
  const long double two_pi = 2.0L * 3.141592653589793238462643383279502884L;
  const long double pi_l = two_pi / 2;
  const long double turns = std::round(x / two_pi);
  // r = x - mul_int(2 pi, turns): the constant's error times |turns|, plus the rounding of the
  // product (float; exact in fixed point) and of the difference.
  const Tracked<S> two_pi_s = M::constant(2.0 * kPi);
  // |turns| + 1: the implementation rounds x / 2pi in S and may pick the neighbouring turn.
  const long double max_turns = std::fabs(turns) + 1.0L;
  Tracked<S> product{two_pi * turns, max_turns * two_pi_s.e};
  product.e += M::rel() * two_pi * max_turns;  // mul_int rounding (0 for fixed)
  Tracked<S> r{x - product.v, product.e};
  r.e += M::round_add(std::fabs(r.v) + r.e);
  // A turn count off by one at r = +-pi (the implementation rounds x / 2pi in S) moves r by
  // 2 pi, which the fold maps back to the same sine: the fold below treats both.
  const Tracked<S> pi_s = M::constant(kPi);
  if (r.v > pi_l / 2) r = M::add(Tracked<S>{pi_l, pi_s.e}, M::neg(r));
  if (r.v < -pi_l / 2) r = M::add(Tracked<S>{-pi_l, pi_s.e}, M::neg(r));
  const Tracked<S> r2 = M::mul(r, r);
  Tracked<S> p = M::add(M::mul_coef(r2, 1.0 / 362880.0), M::constant(-1.0 / 5040.0));
  p = M::add(M::mul(p, r2), M::constant(1.0 / 120.0));
  p = M::add(M::mul(p, r2), M::constant(-1.0 / 6.0));
  p = M::add(M::mul(p, r2), M::constant(1.0));
  const Tracked<S> result = M::mul(p, r);
  return {result.e, r.v};
}

// Lagrange remainder of the odd Taylor polynomial to r^9: |r|^11 / 11! (alternating series with
// decreasing terms for |r| <= pi/2, so the first omitted term bounds it).
long double sin_truncation(long double r) {
  const long double r2 = r * r;
  const long double r11 = std::fabs(r) * r2 * r2 * r2 * r2 * r2;
  return r11 / 39916800.0L;
}

template <typename S>
void check_sin(double lo, double hi, double step, double* worst_measured) {
  using Ops = ScalarOps<S>;
  double worst = 0.0;
  for (double xd = lo; xd <= hi; xd += step) {
    const S x = Ops::from_double(xd);
    const double exact = std::sin(Ops::to_double(x));  // of the representable input
    const double got = Ops::to_double(sin_approx(x));
    const SinAnalysis<S> a = analyse_sin(x);
    // Bound: truncation at the reduced argument + propagated rounding; 1 % slack on the
    // first-order model (products of errors are already included) and libm's 1 ulp.
    const double bound =
        static_cast<double>((sin_truncation(a.reduced) + a.rounding) * 1.01L) + 2.3e-16;
    const double err = std::fabs(got - exact);
    ASSERT_LE(err, bound) << "x = " << xd;
    worst = std::fmax(worst, err);
  }
  *worst_measured = worst;
}

TEST(SinApprox, DoubleWithinTruncationBoundOverTenTurns) {
  double worst = 0.0;
  check_sin<double>(-20.0 * kPi, 20.0 * kPi, 3.1e-4, &worst);
  // The degree-9 polynomial's error at pi/2 is 3.6e-6; far below that would mean the test grid
  // missed the fold points, far above is excluded by the assertion.
  EXPECT_GT(worst, 1e-6);
}

TEST(SinApprox, FloatWithinTruncationPlusRoundingOverTenTurns) {
  double worst = 0.0;
  check_sin<float>(-20.0 * kPi, 20.0 * kPi, 3.1e-4, &worst);
  EXPECT_GT(worst, 1e-6);
}

TEST(SinApprox, Q16WithinTruncationPlusRoundingOverSixTurns) {
  double worst = 0.0;
  check_sin<Q16>(-12.0 * kPi, 12.0 * kPi, 2.1e-4, &worst);
  EXPECT_GT(worst, 1e-6);
}

TEST(SinApprox, OddAndPeriodicAtExactPoints) {
  EXPECT_EQ(sin_approx(0.0), 0.0);
  EXPECT_EQ(sin_approx(0.0f), 0.0f);
  EXPECT_EQ(sin_approx(Q16{}).raw, 0);
  for (double x : {0.3, 1.0, 2.5, 7.0, 100.0}) {
    EXPECT_EQ(sin_approx(-x), -sin_approx(x)) << x;
  }
}

TEST(SinApprox, StaysBoundedForHugeFiniteArguments) {
  // Beyond int32 turns the reduction cannot work and the value is meaningless, but it must stay a
  // bounded number: a huge reduced argument made the polynomial +-inf (float: |x| > 1.8e19;
  // double: 1e154), and the PD's gravity term then computed inf * 0 = NaN as a torque.
  // |polynomial| <= 1 + 3.6e-6 (truncation) + rounding on [-pi/2, pi/2].
  for (double x : {1.3e10, 2e10, 1e15, 1e20, 1e30, 3e38}) {
    for (double sx : {x, -x}) {
      const float f = sin_approx(static_cast<float>(sx));
      ASSERT_TRUE(std::isfinite(f)) << sx;
      ASSERT_LE(std::fabs(f), 1.0f + 1e-5f) << sx;
    }
  }
  for (double x : {1.3e10, 1e20, 1e160, 1e300, std::numeric_limits<double>::max()}) {
    for (double sx : {x, -x}) {
      const double d = sin_approx(sx);
      ASSERT_TRUE(std::isfinite(d)) << sx;
      ASSERT_LE(std::fabs(d), 1.0 + 1e-5) << sx;
    }
  }
  // Q16 spans +-32768 only: the ends of its range are ordinary arguments, within the usual
  // bound (dominated there by 5216 turns times the 2 pi constant's rounding: 5e-3).
  for (Q16 x : {Q16::max(), Q16::lowest()}) {
    const SinAnalysis<Q16> a = analyse_sin(x);
    EXPECT_NEAR(sin_approx(x).to_double(), std::sin(x.to_double()),
                static_cast<double>((sin_truncation(a.reduced) + a.rounding) * 1.01L));
  }
}

// tanh_approx's documented approximation error, below 1.1e-4 everywhere (the [7/6] Pade formula
// is 9.64e-5 from tanh at its worst, at the clamp |x| = 4.97).
constexpr double kTanhApproximationError = 1.1e-4;

template <typename S>
long double tanh_rounding(S x_s) {
  using M = ErrorModel<S>;
  using Ops = ScalarOps<S>;
  if (Ops::from_double(4.97) < x_s || x_s < -Ops::from_double(4.97)) return 0.0L;  // +-1, exact
  const Tracked<S> x{static_cast<long double>(Ops::to_double(x_s)), 0.0L};
  const Tracked<S> x2 = M::mul(x, x);
  constexpr double k = 135135.0;
  Tracked<S> num = M::add(M::mul_coef(x2, 1.0 / k), M::constant(378.0 / k));
  num = M::add(M::mul(num, x2), M::constant(17325.0 / k));
  num = M::mul(M::add(M::mul(num, x2), M::constant(1.0)), x);
  Tracked<S> den = M::add(M::mul_coef(x2, 28.0 / k), M::constant(3150.0 / k));
  den = M::add(M::mul(den, x2), M::constant(62370.0 / k));
  den = M::add(M::mul(den, x2), M::constant(1.0));
  return M::div(num, den).e;
}

template <typename S>
void check_tanh(double step) {
  using Ops = ScalarOps<S>;
  for (double xd = -10.0; xd <= 10.0; xd += step) {
    const S x = Ops::from_double(xd);
    const double exact = std::tanh(Ops::to_double(x));
    const double got = Ops::to_double(tanh_approx(x));
    const double bound =
        kTanhApproximationError + static_cast<double>(tanh_rounding(x) * 1.01L) + 2.3e-16;
    ASSERT_LE(std::fabs(got - exact), bound) << "x = " << xd;
    // Never outside the range of tanh by more than the rounding (Q16 can round the formula's
    // 0.99999938 at |x| = 4.97 up to 1 + 1 LSB).
    ASSERT_LE(std::fabs(got), 1.0 + static_cast<double>(tanh_rounding(x) * 1.01L)) << "x = " << xd;
  }
}

TEST(TanhApprox, DoubleWithinApproximationErrorOnPlusMinusTen) {
  check_tanh<double>(7.3e-5);
}
TEST(TanhApprox, FloatWithinApproximationErrorPlusRounding) {
  check_tanh<float>(7.3e-5);
}
TEST(TanhApprox, Q16WithinApproximationErrorPlusRounding) {
  check_tanh<Q16>(7.3e-5);
}

TEST(TanhApprox, SaturatesToExactlyOneAndIsOdd) {
  EXPECT_EQ(tanh_approx(50.0), 1.0);
  EXPECT_EQ(tanh_approx(-50.0f), -1.0f);
  EXPECT_EQ(tanh_approx(Q16::max()).raw, 65536);
  EXPECT_EQ(tanh_approx(Q16::lowest()).raw, -65536);
  for (double x : {0.01, 0.5, 2.0, 4.9}) EXPECT_EQ(tanh_approx(-x), -tanh_approx(x)) << x;
  // Monotone through the clamp: the formula at 4.97 is already within 1e-6 of 1.
  EXPECT_LE(tanh_approx(4.969), tanh_approx(4.971));
}

}  // namespace
}  // namespace tjc::control
