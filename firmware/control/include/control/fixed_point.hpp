// Fixed-point scalar for the control core: int32 storage, int64 intermediates, round to nearest,
// saturating on every operation. No operation has undefined behaviour, whatever the operands.
#pragma once

#include <bit>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace tjc::control {

namespace fixed_detail {
inline constexpr int32_t kMax32 = std::numeric_limits<int32_t>::max();
inline constexpr int32_t kMin32 = std::numeric_limits<int32_t>::min();
inline constexpr int64_t kMax64 = std::numeric_limits<int64_t>::max();

// The limit with the sign of `sign_word`: a select on the sign rather than kMax32 ^ (x >> 31), so
// that the rare path stays off the common one (what the compiler made of both: docs/FIRMWARE.md,
// "Code generation, as measured").
constexpr int32_t saturated(int32_t sign_word) noexcept {
  return sign_word < 0 ? kMin32 : kMax32;
}

// v fits int32 exactly when its low word sign-extends back to v: on a 32-bit core one compare of
// the high word with the low word's sign instead of two 64-bit compares.
constexpr int32_t saturate32(int64_t v) noexcept {
  const auto lo = static_cast<int32_t>(v);
  return lo == v ? lo : saturated(static_cast<int32_t>(v >> 32));
}

// An overflowing 32-bit sum or difference has the sign of `a`: saturate towards it.
constexpr int32_t add_saturate(int32_t a, int32_t b) noexcept {
  int32_t r = 0;
  return __builtin_add_overflow(a, b, &r) ? saturated(a) : r;
}
constexpr int32_t sub_saturate(int32_t a, int32_t b) noexcept {
  int32_t r = 0;
  return __builtin_sub_overflow(a, b, &r) ? saturated(a) : r;
}

// 1 for v < 0, else 0 (the sign bit, shifted as unsigned).
constexpr int64_t sign_bit(int64_t v) noexcept {
  return static_cast<int64_t>(static_cast<uint64_t>(v) >> 63);
}

// Arithmetic shift right by `shift` (0..62) with round half away from zero, for any v. Symmetric
// rounding keeps filters free of the negative bias that plain truncation or round-half-up would
// give. For v < 0 the bias is half - 1: floor((v + half - 1) / 2^s) == -floor((-v + half) / 2^s).
// Where v + half would overflow (v within half of the int64 limits) the result is truncated.
constexpr int64_t shift_round(int64_t v, int shift) noexcept {
  if (shift <= 0) return v;
  const int64_t half = int64_t{1} << (shift - 1);
  if (v > kMax64 - half) return v >> shift;
  if (v < half - kMax64) return -(~v >> shift);  // ~v == -v - 1: -INT64_MIN would overflow
  return (v + half - sign_bit(v)) >> shift;
}

// shift_round for |v| <= 2^62, e.g. any int32 x int32 product: v + half cannot overflow, so no
// checks. The constant-shift form compiles to constant shifts.
template <int kShift>
constexpr int64_t shift_round_product(int64_t v) noexcept {
  static_assert(kShift >= 1 && kShift <= 62);
  return (v + (int64_t{1} << (kShift - 1)) - sign_bit(v)) >> kShift;
}

// saturate32(shift_round(v, shift)) for |v| <= 2^62 and a run-time shift <= 62 (<= 0: v), on the
// 32-bit words of v: no 64-bit shift, and a saturation check only where the result can overflow.
// v < 0 steps down by one first, so that ties go away from zero.
constexpr int32_t shift_round_saturate(int64_t v, int shift) noexcept {
  const auto lo = static_cast<uint32_t>(v);
  const auto hi = static_cast<int32_t>(v >> 32);  // |hi| <= 2^30: hi +- 1 cannot overflow
  const uint32_t negative = static_cast<uint32_t>(hi) >> 31;
  const auto below = static_cast<uint32_t>(shift - 1);  // shift 1..32 in one unsigned compare
  if (below < 32) {
    // w = v + half - sign (the bias < 2^32 carries into the high word), then w >> shift from its
    // words (split as >> below >> 1: shift 32 takes no bit of w_lo). It fits int32 when the high
    // word is what the result's sign extension gives back.
    const uint32_t bias = (uint32_t{1} << below) - negative;
    const uint32_t w_lo = lo + bias;
    const int32_t w_hi = hi + static_cast<int32_t>(w_lo < bias);
    const auto up = static_cast<int>(31 - below);  // 32 - shift, 0..31
    const auto r = static_cast<int32_t>((w_lo >> below >> 1) | (static_cast<uint32_t>(w_hi) << up));
    return w_hi == (r >> up) ? r : saturated(w_hi);
  }
  if (shift > 32) {
    // |result| <= 2^29. floor(x + 1/2) == floor((floor(2x) + 1) / 2), and floor(2x) comes from the
    // high word of v - sign (minus the borrow when lo < sign).
    const int32_t h = hi - static_cast<int32_t>(lo < negative);
    return ((h >> (shift - 33)) + 1) >> 1;
  }
  return saturate32(v);
}

// a b as int64, with both factors hidden from the optimiser (an empty asm), so that a factor merged
// from branches (a saturation's constants, a select of 0, one of two filters' coefficients) still
// makes a 32 x 32 -> 64-bit product rather than one of widened values (docs/FIRMWARE.md, "Code
// generation, as measured").
constexpr int64_t wide_product(int32_t a, int32_t b) noexcept {
  if (!std::is_constant_evaluated()) asm("" : "+r"(a), "+r"(b));
  return int64_t{a} * b;
}

}  // namespace fixed_detail

// Q(31-F).F signed fixed point: value = raw / 2^F.
template <int F>
struct Fixed {
  static_assert(F >= 1 && F <= 30, "fraction bits must leave a sign bit and an integer part");
  static constexpr int kFracBits = F;
  static constexpr double kLsb = 1.0 / static_cast<double>(int64_t{1} << F);

  int32_t raw = 0;

  static constexpr Fixed from_raw(int32_t r) noexcept {
    Fixed f;
    f.raw = r;
    return f;
  }
  static constexpr Fixed max() noexcept { return from_raw(std::numeric_limits<int32_t>::max()); }
  static constexpr Fixed lowest() noexcept { return from_raw(std::numeric_limits<int32_t>::min()); }

  // Conversion from floating point: NaN maps to 0, +-inf and out-of-range values saturate
  // (a plain float->int cast of such values is undefined behaviour).
  static constexpr Fixed from_double(double v) noexcept {
    if (!(v == v)) return from_raw(0);
    const double scaled = v * static_cast<double>(int64_t{1} << F);
    if (scaled >= 2147483647.0) return max();
    if (scaled <= -2147483648.0) return lowest();
    const double rounded = scaled >= 0 ? scaled + 0.5 : scaled - 0.5;
    return from_raw(static_cast<int32_t>(static_cast<int64_t>(rounded)));
  }
  // Same result as from_double(v) for every float, from the bits: no soft-float calls on an MCU
  // without FPU. |v| 2^F = m 2^k with m the 24-bit significand.
  static constexpr Fixed from_float(float v) noexcept {
    const auto bits = std::bit_cast<uint32_t>(v);
    if ((bits & 0x7FFFFFFFu) > 0x7F800000u) return from_raw(0);  // NaN
    const bool negative = (bits >> 31) != 0;
    const int k = static_cast<int>((bits >> 23) & 0xFFu) - 150 + F;
    if (k >= 8) return negative ? lowest() : max();  // |v| 2^F >= 2^31, or infinity
    if (k < -24) return from_raw(0);                 // |v| 2^F < 1/2 (every subnormal: F <= 30)
    const uint32_t m = (bits & 0x7FFFFFu) | 0x800000u;
    // Half away from zero on the magnitude: floor(x + 1/2) == floor((floor(2x) + 1) / 2), and
    // 2x = (m << 8) / 2^(7 - k) with m << 8 < 2^32.
    const uint32_t mag = (((m << 8) >> (7 - k)) + 1) >> 1;  // < 2^31
    return from_raw(negative ? -static_cast<int32_t>(mag) : static_cast<int32_t>(mag));
  }
  // v 2^F fits when shifting it back gives v (the shift as unsigned: no overflow).
  static constexpr Fixed from_int(int32_t v) noexcept {
    const auto r = static_cast<int32_t>(static_cast<uint32_t>(v) << F);
    return from_raw((r >> F) == v ? r : fixed_detail::saturated(v));
  }
  constexpr double to_double() const noexcept { return static_cast<double>(raw) * kLsb; }
  // float(raw) * 2^-F, from the bits: raw rounded to 24 significant bits (to nearest, ties to
  // even), then an exact scale (|raw| >= 1, so the result is >= 2^-30: never subnormal).
  constexpr float to_float() const noexcept {
    if (raw == 0) return 0.0f;
    const uint32_t sign = static_cast<uint32_t>(raw) & 0x80000000u;
    const uint32_t mag = sign != 0 ? 0u - static_cast<uint32_t>(raw) : static_cast<uint32_t>(raw);
    const int lz = std::countl_zero(mag);
    const uint32_t norm = mag << lz;  // leading one at bit 31
    uint32_t significand = norm >> 8;
    significand += ((norm & 0xFFu) + (significand & 1u) + 0x7Fu) >> 8;  // ties to even
    // The leading one adds 1 to the exponent field, and so does a carry out of the rounding.
    const auto exponent = static_cast<uint32_t>(127 + 30 - lz - F);
    return std::bit_cast<float>(sign | ((exponent << 23) + significand));
  }

  friend constexpr Fixed operator+(Fixed a, Fixed b) noexcept {
    return from_raw(fixed_detail::add_saturate(a.raw, b.raw));
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) noexcept {
    return from_raw(fixed_detail::sub_saturate(a.raw, b.raw));
  }
  // Only -kMin32 overflows (the flag of one negate).
  friend constexpr Fixed operator-(Fixed a) noexcept {
    int32_t r = 0;
    return from_raw(__builtin_sub_overflow(0, a.raw, &r) ? fixed_detail::kMax32 : r);
  }
  friend constexpr Fixed operator*(Fixed a, Fixed b) noexcept {
    return from_raw(
        fixed_detail::saturate32(fixed_detail::shift_round_product<F>(int64_t{a.raw} * b.raw)));
  }
  // Division saturates; x / 0 gives the saturated value with the sign of x (0 / 0 gives 0).
  friend constexpr Fixed operator/(Fixed a, Fixed b) noexcept {
    if (b.raw == 0) return a.raw > 0 ? max() : (a.raw < 0 ? lowest() : from_raw(0));
    const int64_t num = int64_t{a.raw} * (int64_t{1} << F);
    const int64_t q = num / b.raw;
    const int64_t r = num % b.raw;
    // Round to nearest: compare twice the remainder's magnitude with the divisor's.
    const int64_t ar = r < 0 ? -r : r;
    const int64_t ab = b.raw < 0 ? -int64_t{b.raw} : int64_t{b.raw};
    const int64_t adj = (2 * ar >= ab) ? (((num < 0) != (b.raw < 0)) ? -1 : 1) : 0;
    return from_raw(fixed_detail::saturate32(q + adj));
  }
  constexpr Fixed& operator+=(Fixed b) noexcept { return *this = *this + b; }
  constexpr Fixed& operator-=(Fixed b) noexcept { return *this = *this - b; }
  constexpr Fixed& operator*=(Fixed b) noexcept { return *this = *this * b; }

  // NOLINTNEXTLINE(modernize-use-nullptr): clang-tidy 14 misreads a defaulted <=>.
  friend constexpr auto operator<=>(Fixed a, Fixed b) noexcept = default;
};

// A multiplier with its own binary exponent, chosen at configuration time so that the mantissa
// keeps 29 significant bits whatever the coefficient's magnitude (a gain of 1e-3 would keep only
// 6 bits as Q16.16). The 29-bit bound lets eight products accumulate in int64 without overflow.
struct ScaledCoef {
  static constexpr int kMantissaBits = 29;
  int32_t mantissa = 0;
  int shift = 0;  // value = mantissa / 2^shift
  // Derived by from_parts (from_double) where the mantissa, shifted up to a shift of 32 or more,
  // fits int32 (from from_double: shift >= 30, |value| < 1/2): the same value as
  // high_mantissa / 2^(32 + high_shift), high_shift >= 0, so that a product rounds from the high
  // word of one multiply-add. high_mantissa == 0 (|value| >= 1/2, or only mantissa and shift set)
  // selects the general path.
  int32_t high_mantissa = 0;
  int high_shift = 0;
  int64_t high_half = 0;  // 2^(31 + high_shift), the rounding bias

  // mantissa / 2^shift with the derived fields, for any mantissa and shift <= 62.
  static constexpr ScaledCoef from_parts(int32_t mantissa, int shift) noexcept {
    ScaledCoef c;
    c.mantissa = mantissa;
    c.shift = shift;
    const int up = shift < 32 ? 32 - shift : 0;
    if (mantissa != 0 && up <= 2) {
      const int64_t high = int64_t{mantissa} * (int64_t{1} << up);
      if (high >= fixed_detail::kMin32 && high <= fixed_detail::kMax32) {
        c.high_mantissa = static_cast<int32_t>(high);
        c.high_shift = shift + up - 32;
        c.high_half = int64_t{1} << (shift + up - 1);
      }
    }
    return c;
  }

  // Precondition: finite. |value| up to 2^29 (bigger values saturate).
  static constexpr ScaledCoef from_double(double value) noexcept {
    if (!(value == value) || value == 0.0) return ScaledCoef{};
    const double mag = value < 0 ? -value : value;
    const double limit = static_cast<double>(int64_t{1} << kMantissaBits);
    int s = 0;
    double m = mag;
    while (m < limit / 2 && s < 62) {
      m *= 2;
      ++s;
    }
    while (m >= limit && s > 0) {
      m /= 2;
      --s;
    }
    if (m >= limit) m = limit - 1;  // saturate values beyond the mantissa range
    // m >= 2^28 unless |value| < 2^-34, so adding 0.5 rounds exactly (and stays constexpr).
    const auto rounded = static_cast<int64_t>(m + 0.5);  // NOLINT(bugprone-incorrect-roundings)
    return from_parts(static_cast<int32_t>(value < 0 ? -rounded : rounded), s);
  }
  constexpr double to_double() const noexcept {
    double v = mantissa;
    for (int i = 0; i < shift; ++i) v /= 2;
    return v;
  }
};

// Round half away from zero of x mantissa / 2^shift, saturated.
// The high-word path: x high_mantissa + half - [product < 0], shifted right by 32 + high_shift, is
// that rounding (the same value). |x high_mantissa| <= 2^62 and half <= 2^61: no overflow, and the
// result fits int32 (|value| <= 1/2). The product's sign is that of x ^ high_mantissa except for
// x == 0, where a bias of half - 1 rounds to 0 as well; known before the multiply, the bias is the
// accumulator of one smlal.
template <int F>
[[gnu::always_inline]] constexpr Fixed<F> operator*(Fixed<F> x, const ScaledCoef& c) noexcept {
  if (c.high_mantissa != 0) {
    // -1 where the signs differ (C++20 defines >> of a negative value: arithmetic).
    // cppcheck-suppress shiftTooManyBitsSigned
    const int32_t minus_negative = (x.raw ^ c.high_mantissa) >> 31;
    const int64_t v =
        fixed_detail::wide_product(x.raw, c.high_mantissa) + (c.high_half + minus_negative);
    return Fixed<F>::from_raw(static_cast<int32_t>(v >> 32) >> c.high_shift);
  }
  return Fixed<F>::from_raw(
      fixed_detail::shift_round_saturate(fixed_detail::wide_product(x.raw, c.mantissa), c.shift));
}
template <int F>
[[gnu::always_inline]] constexpr Fixed<F> operator*(const ScaledCoef& c, Fixed<F> x) noexcept {
  return x * c;
}

// The data format the fixed-point build uses: Q15.16 covers +-32768 (Nm, rad, rad/s, counts per
// tick) at 15 um resolution, enough headroom for every signal of the joint.
using Q16 = Fixed<16>;

}  // namespace tjc::control
