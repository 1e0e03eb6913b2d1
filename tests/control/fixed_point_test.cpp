// Fixed<16> (Q16) and ScaledCoef: saturation, symmetric round-to-nearest, conversions. Every
// expectation is derived from exact integer or long-double arithmetic, never from the
// implementation's output. This file runs under UBSan in CI, so it also walks the corner operands
// (INT32_MIN, zero divisors, huge doubles) through every operator.
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "control/fixed_point.hpp"

namespace tjc::control {
namespace {

constexpr int32_t kMaxRaw = std::numeric_limits<int32_t>::max();
constexpr int32_t kMinRaw = std::numeric_limits<int32_t>::min();
constexpr double kInf = std::numeric_limits<double>::infinity();

Q16 raw(int32_t r) {
  return Q16::from_raw(r);
}

// Saturate an exact (wide) integer result to int32: what a saturating operation must return.
int32_t saturated(long double exact) {
  if (exact >= static_cast<long double>(kMaxRaw)) return kMaxRaw;
  if (exact <= static_cast<long double>(kMinRaw)) return kMinRaw;
  return static_cast<int32_t>(exact);
}

// Operands that exercise signs, tiny and huge magnitudes and the int32 extremes.
std::vector<int32_t> corner_raws() {
  return {kMinRaw, kMinRaw + 1, -65536 * 181, -65537, -65536, -32769,      -32768,      -32767,
          -3,      -2,          -1,           0,      1,      2,           3,           32767,
          32768,   32769,       65535,        65536,  65537,  65536 * 181, kMaxRaw - 1, kMaxRaw};
}

TEST(FixedPoint, AdditionAndSubtractionSaturateAtBothEnds) {
  EXPECT_EQ((Q16::max() + raw(1)).raw, kMaxRaw);
  EXPECT_EQ((Q16::max() + Q16::max()).raw, kMaxRaw);
  EXPECT_EQ((Q16::lowest() + raw(-1)).raw, kMinRaw);
  EXPECT_EQ((Q16::lowest() + Q16::lowest()).raw, kMinRaw);
  EXPECT_EQ((Q16::lowest() - raw(1)).raw, kMinRaw);
  EXPECT_EQ((Q16::max() - raw(-1)).raw, kMaxRaw);
  EXPECT_EQ((Q16::max() - Q16::lowest()).raw, kMaxRaw);
  EXPECT_EQ((Q16::lowest() - Q16::max()).raw, kMinRaw);
  // Away from the ends addition is exact.
  EXPECT_EQ((raw(123456) + raw(-654321)).raw, 123456 - 654321);
  // Exhaustive over the corner operands: the result is the exact sum saturated.
  for (int32_t a : corner_raws()) {
    for (int32_t b : corner_raws()) {
      const long double sum = static_cast<long double>(a) + b;
      const long double diff = static_cast<long double>(a) - b;
      EXPECT_EQ((raw(a) + raw(b)).raw, saturated(sum)) << a << " + " << b;
      EXPECT_EQ((raw(a) - raw(b)).raw, saturated(diff)) << a << " - " << b;
    }
  }
}

TEST(FixedPoint, NegationOfLowestSaturatesInsteadOfWrapping) {
  EXPECT_EQ((-Q16::lowest()).raw, kMaxRaw);
  EXPECT_EQ((-Q16::max()).raw, -kMaxRaw);
  EXPECT_EQ((-raw(5)).raw, -5);
  EXPECT_EQ((-raw(0)).raw, 0);
}

// Checks that q is the product a*b/2^16 rounded to nearest, ties away from zero, saturated.
// The exact product fits int64 (|a b| <= 2^62), so the check is exact integer arithmetic.
void expect_rounded_product(int32_t a, int32_t b, int32_t q) {
  const int64_t p = int64_t{a} * b;                                  // exact, in units of 2^-32
  const long double ideal = static_cast<long double>(p) / 65536.0L;  // exact in long double
  if (ideal >= static_cast<long double>(kMaxRaw)) {
    EXPECT_EQ(q, kMaxRaw) << a << " * " << b;
    return;
  }
  if (ideal <= static_cast<long double>(kMinRaw)) {
    EXPECT_EQ(q, kMinRaw) << a << " * " << b;
    return;
  }
  const int64_t residual = p - int64_t{q} * 65536;  // p - q 2^16
  const int64_t twice = 2 * (residual < 0 ? -residual : residual);
  ASSERT_LE(twice, 65536) << "not the nearest: " << a << " * " << b << " -> " << q;
  if (twice == 65536) {  // a tie: symmetric rounding goes away from zero
    EXPECT_GT(std::fabs(static_cast<long double>(q)), std::fabs(ideal)) << a << " * " << b;
  }
}

TEST(FixedPoint, MultiplicationRoundsToNearestSymmetrically) {
  // Exact ties: 1 LSB * 0.5 = 0.5 LSB -> 1 LSB; the negative mirror must give -1, not 0 (that
  // would be round-half-up, a negative bias that makes filters drift).
  EXPECT_EQ((raw(1) * Q16::from_double(0.5)).raw, 1);
  EXPECT_EQ((raw(-1) * Q16::from_double(0.5)).raw, -1);
  EXPECT_EQ((raw(3) * Q16::from_double(0.5)).raw, 2);    // 1.5 -> 2
  EXPECT_EQ((raw(-3) * Q16::from_double(0.5)).raw, -2);  // -1.5 -> -2
  // Just below a tie rounds towards zero: 1 LSB * (0.5 - 2^-16) = 0.49998 LSB.
  EXPECT_EQ((raw(1) * raw(32767)).raw, 0);
  EXPECT_EQ((raw(-1) * raw(32767)).raw, 0);
  for (int32_t a : corner_raws()) {
    for (int32_t b : corner_raws()) expect_rounded_product(a, b, (raw(a) * raw(b)).raw);
  }
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int32_t> any(kMinRaw, kMaxRaw);
  std::uniform_int_distribution<int32_t> small(-(1 << 20), 1 << 20);
  for (int i = 0; i < 20000; ++i) {
    const int32_t a = any(rng), b = small(rng);
    expect_rounded_product(a, b, (raw(a) * raw(b)).raw);
    const int32_t c = small(rng), d = small(rng);
    expect_rounded_product(c, d, (raw(c) * raw(d)).raw);
  }
}

TEST(FixedPoint, MultiplicationSaturatesAtBothEnds) {
  EXPECT_EQ((Q16::max() * Q16::max()).raw, kMaxRaw);
  EXPECT_EQ((Q16::lowest() * Q16::lowest()).raw, kMaxRaw);
  EXPECT_EQ((Q16::max() * Q16::lowest()).raw, kMinRaw);
  EXPECT_EQ((Q16::from_double(200.0) * Q16::from_double(-200.0)).raw, kMinRaw);
  EXPECT_EQ((Q16::from_double(200.0) * Q16::from_double(200.0)).raw, kMaxRaw);
  // -1 * lowest = +2^15 is one LSB beyond max: saturates, does not wrap to lowest.
  EXPECT_EQ((Q16::from_double(-1.0) * Q16::lowest()).raw, kMaxRaw);
}

// Checks that q is a.raw * 2^16 / b.raw rounded to nearest, ties away from zero, saturated.
void expect_rounded_quotient(int32_t a, int32_t b, int32_t q) {
  ASSERT_NE(b, 0);
  const int64_t num = int64_t{a} * 65536;  // |num| <= 2^47
  const long double ideal = static_cast<long double>(num) / static_cast<long double>(b);
  if (ideal >= static_cast<long double>(kMaxRaw) + 0.5L) {
    EXPECT_EQ(q, kMaxRaw) << a << " / " << b;
    return;
  }
  if (ideal <= static_cast<long double>(kMinRaw) - 0.5L) {
    EXPECT_EQ(q, kMinRaw) << a << " / " << b;
    return;
  }
  // |num - q b| <= |b| / 2, exactly, in int64 (|q b| <= 2^62).
  const int64_t residual = num - int64_t{q} * b;
  const int64_t twice = 2 * (residual < 0 ? -residual : residual);
  const int64_t abs_b = b < 0 ? -int64_t{b} : int64_t{b};
  ASSERT_LE(twice, abs_b) << "not the nearest: " << a << " / " << b << " -> " << q;
  if (twice == abs_b) {
    EXPECT_GT(std::fabs(static_cast<long double>(q)), std::fabs(ideal)) << a << " / " << b;
  }
}

TEST(FixedPoint, DivisionRoundsToNearestSymmetrically) {
  // 1 LSB / 2 = 0.5 LSB -> 1; -1 LSB / 2 -> -1; 1 LSB / -2 -> -1.
  const Q16 two = Q16::from_double(2.0);
  EXPECT_EQ((raw(1) / two).raw, 1);
  EXPECT_EQ((raw(-1) / two).raw, -1);
  EXPECT_EQ((raw(1) / -two).raw, -1);
  EXPECT_EQ((raw(-1) / -two).raw, 1);
  EXPECT_EQ((raw(5) / two).raw, 3);    // 2.5 -> 3
  EXPECT_EQ((raw(-5) / two).raw, -3);  // -2.5 -> -3
  // 1/3 = 21845.33 LSB -> 21845; 2/3 = 43690.67 -> 43691.
  EXPECT_EQ((Q16::from_double(1.0) / Q16::from_double(3.0)).raw, 21845);
  EXPECT_EQ((Q16::from_double(-2.0) / Q16::from_double(3.0)).raw, -43691);
  for (int32_t a : corner_raws()) {
    for (int32_t b : corner_raws()) {
      if (b == 0) continue;
      expect_rounded_quotient(a, b, (raw(a) / raw(b)).raw);
    }
  }
  std::mt19937 rng(777);
  std::uniform_int_distribution<int32_t> any(kMinRaw, kMaxRaw);
  for (int i = 0; i < 20000; ++i) {
    const int32_t a = any(rng);
    int32_t b = any(rng) >> (i % 31);
    if (b == 0) b = 1;
    expect_rounded_quotient(a, b, (raw(a) / raw(b)).raw);
  }
}

TEST(FixedPoint, DivisionSaturatesAndDivisionByZeroIsDefined) {
  EXPECT_EQ((Q16::max() / raw(1)).raw, kMaxRaw);
  EXPECT_EQ((Q16::lowest() / raw(1)).raw, kMinRaw);
  EXPECT_EQ((Q16::max() / raw(-1)).raw, kMinRaw);
  // lowest / -1 LSB = +2^47 LSB: the classic INT_MIN / -1 overflow, must saturate.
  EXPECT_EQ((Q16::lowest() / raw(-1)).raw, kMaxRaw);
  EXPECT_EQ((Q16::from_double(1.0) / raw(1)).raw, kMaxRaw);
  // Division by zero: the saturated value with the sign of the dividend; 0 / 0 = 0.
  EXPECT_EQ((Q16::from_double(1e-4) / raw(0)).raw, kMaxRaw);
  EXPECT_EQ((Q16::from_double(-1e-4) / raw(0)).raw, kMinRaw);
  EXPECT_EQ((Q16::lowest() / raw(0)).raw, kMinRaw);
  EXPECT_EQ((raw(0) / raw(0)).raw, 0);
}

TEST(FixedPoint, FromDoubleHandlesNanInfinityAndHugeValues) {
  EXPECT_EQ(Q16::from_double(std::nan("")).raw, 0);
  EXPECT_EQ(Q16::from_double(kInf).raw, kMaxRaw);
  EXPECT_EQ(Q16::from_double(-kInf).raw, kMinRaw);
  EXPECT_EQ(Q16::from_double(1e300).raw, kMaxRaw);
  EXPECT_EQ(Q16::from_double(-1e300).raw, kMinRaw);
  EXPECT_EQ(Q16::from_double(32768.0).raw, kMaxRaw);   // 2^15 is one LSB past max
  EXPECT_EQ(Q16::from_double(-32768.0).raw, kMinRaw);  // exactly representable
  EXPECT_EQ(Q16::from_double(-32769.0).raw, kMinRaw);
  EXPECT_EQ(Q16::from_double(std::numeric_limits<double>::denorm_min()).raw, 0);
}

TEST(FixedPoint, FromDoubleRoundsToNearestSymmetrically) {
  const double lsb = Q16::kLsb;
  EXPECT_EQ(Q16::from_double(0.5 * lsb).raw, 1);
  EXPECT_EQ(Q16::from_double(-0.5 * lsb).raw, -1);
  EXPECT_EQ(Q16::from_double(0.49 * lsb).raw, 0);
  EXPECT_EQ(Q16::from_double(-0.49 * lsb).raw, 0);
  EXPECT_EQ(Q16::from_double(2.5 * lsb).raw, 3);
  EXPECT_EQ(Q16::from_double(-2.5 * lsb).raw, -3);
  // Round trip error of a conversion is at most half an LSB over the whole range.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> v(-32767.0, 32767.0);
  for (int i = 0; i < 10000; ++i) {
    const double x = v(rng);
    EXPECT_LE(std::fabs(Q16::from_double(x).to_double() - x), 0.5 * lsb) << x;
  }
  EXPECT_EQ(Q16::from_int(3).raw, 3 * 65536);
  EXPECT_EQ(Q16::from_int(-32768).raw, kMinRaw);
  EXPECT_EQ(Q16::from_int(40000).raw, kMaxRaw);  // saturates
  EXPECT_EQ(Q16::from_int(kMinRaw).raw, kMinRaw);
}

TEST(ScaledCoef, KeepsTwentyNineSignificantBitsFrom1e9To1e6) {
  // A 29-bit mantissa m in [2^28, 2^29] rounds the coefficient to relative 2^-29 at worst.
  const double relative_bound = std::ldexp(1.0, -29);
  for (double decade = -9.0; decade <= 6.0; decade += 0.0625) {
    for (double sign : {1.0, -1.0}) {
      const double v = sign * std::pow(10.0, decade) * 1.2345678901;
      const ScaledCoef c = ScaledCoef::from_double(v);
      const int64_t abs_m = c.mantissa < 0 ? -int64_t{c.mantissa} : int64_t{c.mantissa};
      EXPECT_GE(abs_m, int64_t{1} << 28) << v;  // all 29 bits in use
      EXPECT_LE(abs_m, int64_t{1} << 29) << v;
      EXPECT_LE(std::fabs(c.to_double() - v), relative_bound * std::fabs(v)) << v;
      EXPECT_EQ(c.mantissa < 0, v < 0) << v;
    }
  }
  EXPECT_EQ(ScaledCoef::from_double(0.0).mantissa, 0);
  EXPECT_EQ(ScaledCoef::from_double(std::nan("")).mantissa, 0);
}

TEST(ScaledCoef, ProductWithFixedIsRoundedExactlyToHalfAnLsb) {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int32_t> any(kMinRaw, kMaxRaw);
  std::uniform_real_distribution<double> decade(-9.0, 6.0);
  const double lsb = Q16::kLsb;
  for (int i = 0; i < 20000; ++i) {
    const double v = ((i & 1) ? -1.0 : 1.0) * std::pow(10.0, decade(rng));
    const ScaledCoef c = ScaledCoef::from_double(v);
    const Q16 x = raw(any(rng) >> (i % 31));
    const Q16 y = x * c;
    // Exact value of the product with the stored coefficient: x.raw * m fits 2^60 < 2^64, so
    // the long double (64-bit mantissa) product and the power-of-two scale are exact.
    const long double exact = static_cast<long double>(x.raw) * c.mantissa /
                              std::ldexp(1.0L, c.shift) * static_cast<long double>(lsb);
    const long double max_value = static_cast<long double>(Q16::max().to_double());
    const long double min_value = static_cast<long double>(Q16::lowest().to_double());
    if (exact > max_value) {
      EXPECT_EQ(y.raw, kMaxRaw);
    } else if (exact < min_value) {
      EXPECT_EQ(y.raw, kMinRaw);
    } else {
      // Round to nearest of the exact product: at most half an LSB.
      EXPECT_LE(std::fabs(static_cast<long double>(y.to_double()) - exact),
                0.5L * static_cast<long double>(lsb))
          << x.raw << " * " << v;
      // Against the double coefficient: plus the coefficient's own rounding, 2^-29 relative.
      const double ideal = x.to_double() * v;
      EXPECT_LE(std::fabs(y.to_double() - ideal),
                0.5 * lsb + std::fabs(ideal) * std::ldexp(1.0, -29) * 1.0000001)
          << x.raw << " * " << v;
    }
    EXPECT_EQ((c * x).raw, y.raw);
  }
  // A tie in the coefficient product also rounds away from zero: 1 LSB * 0.5.
  EXPECT_EQ((raw(1) * ScaledCoef::from_double(0.5)).raw, 1);
  EXPECT_EQ((raw(-1) * ScaledCoef::from_double(0.5)).raw, -1);
}

TEST(ScaledCoef, ProductSaturatesWithTheRightSign) {
  const ScaledCoef big = ScaledCoef::from_double(1e6);
  EXPECT_EQ((Q16::max() * big).raw, kMaxRaw);
  EXPECT_EQ((Q16::lowest() * big).raw, kMinRaw);
  EXPECT_EQ((Q16::lowest() * ScaledCoef::from_double(-1e6)).raw, kMaxRaw);
  EXPECT_EQ((Q16::from_double(1.0) * ScaledCoef::from_double(-1e6)).raw, kMinRaw);
  // -1 * lowest: one LSB past max.
  EXPECT_EQ((Q16::lowest() * ScaledCoef::from_double(-1.0)).raw, kMaxRaw);
}

// Below 1/2 the product rounds from the high word of one multiply-accumulate (fields from_double
// derives); a coefficient with only mantissa and shift set takes the general path: same results.
TEST(ScaledCoef, HighWordPathBelowOneHalfGivesTheGeneralPathsResults) {
  EXPECT_NE(ScaledCoef::from_double(0.49).high_mantissa, 0);
  EXPECT_NE(ScaledCoef::from_double(-1e-12).high_mantissa, 0);
  EXPECT_EQ(ScaledCoef::from_double(0.5).high_mantissa, 0);
  EXPECT_EQ(ScaledCoef::from_double(-3.0).high_mantissa, 0);
  EXPECT_EQ(ScaledCoef::from_double(0.0).high_mantissa, 0);
  for (double v : {0.3, -0.3, 0.25, 0.125, 0.1, -0.0625, 0.05, 1e-3, -1e-7, 0.75, 3.0, -1e4}) {
    const ScaledCoef fast = ScaledCoef::from_double(v);
    const ScaledCoef general{fast.mantissa, fast.shift};
    for (int32_t r : corner_raws()) {
      // Exact: r * mantissa fits a long double's 64-bit mantissa, the scale is a power of two.
      const long double exact =
          static_cast<long double>(r) * fast.mantissa / std::ldexp(1.0L, fast.shift);
      const long double away = exact < 0 ? -std::floor(0.5L - exact) : std::floor(exact + 0.5L);
      EXPECT_EQ((raw(r) * fast).raw, saturated(away)) << r << " * " << v;
      EXPECT_EQ((raw(r) * general).raw, saturated(away)) << r << " * " << v;
    }
  }
  // Ties round away from zero on both paths: 3 LSB * 0.25 = 0.75, 2 LSB * 0.25 = 0.5.
  EXPECT_EQ((raw(2) * ScaledCoef::from_double(0.25)).raw, 1);
  EXPECT_EQ((raw(-2) * ScaledCoef::from_double(0.25)).raw, -1);
  EXPECT_EQ((raw(-6) * ScaledCoef::from_double(0.0625)).raw, 0);
  EXPECT_EQ((raw(-8) * ScaledCoef::from_double(0.0625)).raw, -1);
}

}  // namespace
}  // namespace tjc::control
