// Elementary functions for both scalars, without libm in the tick: polynomial and rational
// approximations whose error bounds are tested against libm (tests/control/math_test.cpp).
#pragma once

#include <cmath>

#include "control/scalar.hpp"

namespace tjc::control {

inline constexpr double kPi = 3.14159265358979323846;

// v limited to [-limit, limit] (limit >= 0); `saturated` tells whether it was outside. The same
// result as clamp(v, -limit, limit) (NaN stays NaN, unflagged) with one compare of |v| instead of
// two in the common, unsaturated case.
template <typename S>
S clamp_symmetric(S v, S limit, bool& saturated) noexcept {
  if constexpr (ScalarOps<S>::kIsFloatingPoint) {
    saturated = std::fabs(v) > limit;
    return saturated ? std::copysign(limit, v) : v;
  } else {
    const bool negative = v < S{};
    saturated = limit < (negative ? -v : v);  // -lowest() saturates to max(): still outside
    return saturated ? (negative ? -limit : limit) : v;
  }
}

// sin(x) for any x: reduce to [-pi, pi], fold to [-pi/2, pi/2], odd Taylor polynomial to x^9
// (truncation error below 3.6e-6 there).
template <typename S>
S sin_approx(S x) noexcept {
  using Ops = ScalarOps<S>;
  const int32_t turns = Ops::round_to_int(x * Ops::coef(1.0 / (2.0 * kPi)));
  S r = x - Ops::mul_int(Ops::from_double(2.0 * kPi), turns);
  const S half_pi = Ops::from_double(kPi / 2.0);
  const S pi = Ops::from_double(kPi);
  if (half_pi < r) r = pi - r;
  if (r < -half_pi) r = -pi - r;
  // Beyond int32 turns (|x| > 1.3e10) the reduction cannot work: keep the result bounded (the
  // polynomial of a huge r is +-inf in float, and inf * 0 gains are NaN) instead of exact.
  r = clamp(r, -half_pi, half_pi);
  const S r2 = r * r;
  S p = r2 * Ops::coef(1.0 / 362880.0) + Ops::from_double(-1.0 / 5040.0);
  p = p * r2 + Ops::from_double(1.0 / 120.0);
  p = p * r2 + Ops::from_double(-1.0 / 6.0);
  p = p * r2 + Ops::from_double(1.0);
  return p * r;
}

// tanh(x): the [7/6] Pade approximant (Lambert's continued fraction), clamped to +-1 beyond
// |x| = 4.97 where it meets 1 within 1e-6; absolute error below 1.1e-4 everywhere.
template <typename S>
S tanh_approx(S x) noexcept {
  using Ops = ScalarOps<S>;
  const S limit = Ops::from_double(4.97);
  const S one = Ops::from_double(1.0);
  if (limit < x) return one;
  if (x < -limit) return -one;
  const S x2 = x * x;
  constexpr double k = 135135.0;
  S num = x2 * Ops::coef(1.0 / k) + Ops::from_double(378.0 / k);
  num = num * x2 + Ops::from_double(17325.0 / k);
  num = (num * x2 + one) * x;
  S den = x2 * Ops::coef(28.0 / k) + Ops::from_double(3150.0 / k);
  den = den * x2 + Ops::from_double(62370.0 / k);
  den = den * x2 + one;
  return num / den;
}

}  // namespace tjc::control
