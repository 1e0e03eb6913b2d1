// Fixed-point scalar for the control core: int32 storage, int64 intermediates, round to nearest,
// saturating on every operation. No operation has undefined behaviour, whatever the operands.
#pragma once

#include <cstdint>
#include <limits>

namespace tjc::control {

namespace fixed_detail {
inline constexpr int64_t kMax32 = std::numeric_limits<int32_t>::max();
inline constexpr int64_t kMin32 = std::numeric_limits<int32_t>::min();

constexpr int32_t saturate32(int64_t v) noexcept {
  return v > kMax32 ? static_cast<int32_t>(kMax32)
                    : (v < kMin32 ? static_cast<int32_t>(kMin32) : static_cast<int32_t>(v));
}

// Arithmetic shift right by `shift` (0..62) with round half away from zero. Symmetric rounding
// keeps filters free of the negative bias that plain truncation or round-half-up would give.
constexpr int64_t shift_round(int64_t v, int shift) noexcept {
  if (shift <= 0) return v;
  const int64_t half = int64_t{1} << (shift - 1);
  // |v| + half cannot overflow for the operands used here (|v| < 2^62), but stay safe anyway.
  if (v >= 0)
    return (v > std::numeric_limits<int64_t>::max() - half) ? (v >> shift) : ((v + half) >> shift);
  const int64_t mag =
      (v == std::numeric_limits<int64_t>::min()) ? std::numeric_limits<int64_t>::max() : -v;
  return -((mag > std::numeric_limits<int64_t>::max() - half) ? (mag >> shift)
                                                              : ((mag + half) >> shift));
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
  static constexpr Fixed from_int(int32_t v) noexcept {
    return from_raw(fixed_detail::saturate32(static_cast<int64_t>(v) * (int64_t{1} << F)));
  }
  constexpr double to_double() const noexcept { return static_cast<double>(raw) * kLsb; }
  constexpr float to_float() const noexcept { return static_cast<float>(to_double()); }

  friend constexpr Fixed operator+(Fixed a, Fixed b) noexcept {
    return from_raw(fixed_detail::saturate32(int64_t{a.raw} + b.raw));
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) noexcept {
    return from_raw(fixed_detail::saturate32(int64_t{a.raw} - b.raw));
  }
  friend constexpr Fixed operator-(Fixed a) noexcept {
    return from_raw(fixed_detail::saturate32(-int64_t{a.raw}));
  }
  friend constexpr Fixed operator*(Fixed a, Fixed b) noexcept {
    return from_raw(fixed_detail::saturate32(fixed_detail::shift_round(int64_t{a.raw} * b.raw, F)));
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

  // Precondition: finite. |value| up to 2^29 (bigger values saturate).
  static constexpr ScaledCoef from_double(double value) noexcept {
    ScaledCoef c;
    if (!(value == value) || value == 0.0) return c;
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
    c.mantissa = static_cast<int32_t>(value < 0 ? -rounded : rounded);
    c.shift = s;
    return c;
  }
  constexpr double to_double() const noexcept {
    double v = mantissa;
    for (int i = 0; i < shift; ++i) v /= 2;
    return v;
  }
};

template <int F>
constexpr Fixed<F> operator*(Fixed<F> x, ScaledCoef c) noexcept {
  return Fixed<F>::from_raw(
      fixed_detail::saturate32(fixed_detail::shift_round(int64_t{x.raw} * c.mantissa, c.shift)));
}
template <int F>
constexpr Fixed<F> operator*(ScaledCoef c, Fixed<F> x) noexcept {
  return x * c;
}

// The data format the fixed-point build uses: Q15.16 covers +-32768 (Nm, rad, rad/s, counts per
// tick) at 15 um resolution, enough headroom for every signal of the joint.
using Q16 = Fixed<16>;

}  // namespace tjc::control
