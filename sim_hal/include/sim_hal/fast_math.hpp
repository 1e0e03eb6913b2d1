#pragma once
// Cheap, accurate elementary functions for the plant's hot path.
//
// libm's sin/exp/tanh are accurate but are out-of-line calls with argument checks; the plant
// evaluates them about 40 times per 1 ms control period. These are inline, branch-light and use
// only +, -, *, / so that they are also reproducible bit for bit wherever IEEE doubles are.
// Their error bounds are stated here and asserted in tests/sim_hal/test_fast_math.cpp against libm.

#include <bit>
#include <cmath>
#include <cstdint>

namespace tjc::sim::fast_math {

namespace detail {

// Round to nearest integer (ties to even) without libm: adding 1.5 * 2^52 pushes the fraction
// out of the mantissa. Valid for |x| < 2^51; relies on strict IEEE double arithmetic (no -ffast-math).
inline double round_to_int(double x) {
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52
  return (x + kShifter) - kShifter;
}

// Taylor coefficients 1/k!; on the reduced ranges below the truncation error is < 5e-17.
inline double sin_poly(double r) {  // |r| <= pi/4 (+ reduction slack)
  const double r2 = r * r;
  double p = -7.6471637318198164759e-13;  // -1/15!
  p = p * r2 + 1.6059043836821614599e-10;  // 1/13!
  p = p * r2 - 2.5052108385441718775e-8;   // -1/11!
  p = p * r2 + 2.7557319223985890653e-6;   // 1/9!
  p = p * r2 - 1.9841269841269841270e-4;   // -1/7!
  p = p * r2 + 8.3333333333333333333e-3;   // 1/5!
  p = p * r2 - 1.6666666666666666667e-1;   // -1/3!
  return r + r * r2 * p;
}

inline double cos_poly(double r) {  // |r| <= pi/4 (+ reduction slack)
  const double r2 = r * r;
  double p = 4.7794773323873852974e-14;  // 1/16!
  p = p * r2 - 1.1470745597729724714e-11;  // -1/14!
  p = p * r2 + 2.0876756987868098979e-9;   // 1/12!
  p = p * r2 - 2.7557319223985890653e-7;   // -1/10!
  p = p * r2 + 2.4801587301587301587e-5;   // 1/8!
  p = p * r2 - 1.3888888888888888889e-3;   // -1/6!
  p = p * r2 + 4.1666666666666666667e-2;   // 1/4!
  p = p * r2 - 0.5;                        // -1/2!
  return 1.0 + r2 * p;
}

}  // namespace detail

// Arguments beyond this fall back to std::sin (the two-part Cody-Waite reduction below keeps the
// reduced argument accurate to ~1e-16 only while the quadrant count is small).
inline constexpr double kSinFastRangeRad = 1.0e5;

// sin(x). |error| <= 4e-16 for |x| <= kSinFastRangeRad (tested); exact libm beyond.
inline double sin(double x) {
  if (!(std::fabs(x) <= kSinFastRangeRad)) return std::sin(x);  // also NaN
  // Quadrant reduction x = k*pi/2 + r, pi/2 = kPio2Hi + kPio2Lo with kPio2Hi having 33 significant
  // bits so that k * kPio2Hi is exact for |k| < 2^20 (fdlibm's constants).
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  const double k = detail::round_to_int(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const auto quadrant = static_cast<std::uint32_t>(static_cast<std::int32_t>(k)) & 3U;
  const double s = detail::sin_poly(r);
  const double c = detail::cos_poly(r);
  const double v = (quadrant & 1U) != 0U ? c : s;
  return (quadrant & 2U) != 0U ? -v : v;
}

// exp(x) for x <= 0 (what friction needs: exp(-2|z|), exp(-u^2)). Relative error <= 3e-16
// (tested); returns 0 below -708 where exp would go subnormal. Precondition: x <= 0, not NaN.
inline double exp_nonpositive(double x) {
  if (x < -708.0) return 0.0;
  // x = k ln2 + r, |r| <= ln2/2; ln2 split so that k * kLn2Hi is exact for |k| <= 1022.
  constexpr double kLog2e = 1.44269504088896338700e+00;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double k = detail::round_to_int(x * kLog2e);
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;
  // Taylor to r^13 (truncation < 5e-18 on |r| <= ln2/2), split into even and odd parts in r^2 to
  // halve the dependency chain.
  const double r2 = r * r;
  double even = 2.0876756987868098979e-9;       // 1/12!
  even = even * r2 + 2.7557319223985890653e-7;  // 1/10!
  even = even * r2 + 2.4801587301587301587e-5;  // 1/8!
  even = even * r2 + 1.3888888888888888889e-3;  // 1/6!
  even = even * r2 + 4.1666666666666666667e-2;  // 1/4!
  even = even * r2 + 0.5;                       // 1/2!
  even = even * r2 + 1.0;
  double odd = 1.6059043836821614599e-10;     // 1/13!
  odd = odd * r2 + 2.5052108385441718775e-8;  // 1/11!
  odd = odd * r2 + 2.7557319223985890653e-6;  // 1/9!
  odd = odd * r2 + 1.9841269841269841270e-4;  // 1/7!
  odd = odd * r2 + 8.3333333333333333333e-3;  // 1/5!
  odd = odd * r2 + 1.6666666666666666667e-1;  // 1/3!
  odd = odd * r2 + 1.0;
  const double p = even + r * odd;
  // 2^k by building the exponent field; k in [-1022, 0] so the result stays normal.
  const auto biased = static_cast<std::uint64_t>(static_cast<std::int64_t>(k) + 1023);
  return p * std::bit_cast<double>(biased << 52U);
}

// tanh(x). |error| <= 3e-16 absolute (tested). Beyond |x| = 19.5, tanh rounds to +-1 in double.
inline double tanh(double x) {
  const double ax = std::fabs(x);
  if (ax > 19.5) return std::copysign(1.0, x);
  const double e = exp_nonpositive(-2.0 * ax);
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

}  // namespace tjc::sim::fast_math
