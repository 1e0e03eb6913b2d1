// What the control core needs from a scalar type, for float and for fixed point. The algorithms are
// written once against these operations; a coefficient type lets fixed point keep 29 significant
// bits in every gain whatever its magnitude.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "control/fixed_point.hpp"

namespace tjc::control {

template <typename S>
struct ScalarOps;

// float is the MCU's scalar (single-precision FPU); double serves as the host reference.
template <typename T>
requires std::is_floating_point_v<T>
struct ScalarOps<T> {
  using Coef = T;
  static constexpr bool kIsFloatingPoint = true;

  static constexpr T from_double(double v) noexcept { return static_cast<T>(v); }
  static constexpr T from_float(float v) noexcept { return static_cast<T>(v); }
  static constexpr T from_int(int32_t v) noexcept { return static_cast<T>(v); }
  static constexpr double to_double(T v) noexcept { return static_cast<double>(v); }
  static constexpr float to_float(T v) noexcept { return static_cast<float>(v); }
  static constexpr Coef coef(double v) noexcept { return static_cast<T>(v); }
  // An integer count times a coefficient (encoder counts to radians, converter codes to Nm).
  static constexpr T scale_int(int32_t v, Coef c) noexcept { return static_cast<T>(v) * c; }
  // Nearest integer (half away from zero); NaN gives 0, saturates outside int32.
  static int32_t round_to_int(T v) noexcept {
    if (std::isnan(v)) return 0;
    if (v >= static_cast<T>(2147483520.0)) return INT32_MAX;
    if (v <= static_cast<T>(-2147483648.0)) return INT32_MIN;
    return static_cast<int32_t>(std::lround(v));
  }
  static constexpr T mul_int(T v, int32_t k) noexcept { return v * static_cast<T>(k); }
  // Multiply by 2^k exactly (k >= 0).
  // k = 0 (always, for floating point filters) returns v unchanged without the int64 -> float
  // conversion, a soft-float library call on 32-bit MCUs.
  static constexpr T scale_pow2(T v, int k) noexcept {
    return k == 0 ? v : v * static_cast<T>(int64_t{1} << k);
  }

  template <std::size_t N>
  struct CoefVector {
    std::array<T, N> c{};
    static CoefVector from_doubles(const std::array<double, N>& v) noexcept {
      CoefVector r;
      for (std::size_t i = 0; i < N; ++i) r.c[i] = static_cast<T>(v[i]);
      return r;
    }
    // Starts from the first product, not from 0: a float add of 0 is not optimised away (-0).
    T dot(const std::array<T, N>& x, std::size_t n) const noexcept {
      if (n == 0) return T{};
      T acc = c[0] * x[0];
      for (std::size_t i = 1; i < n; ++i) acc += c[i] * x[i];
      return acc;
    }
  };
};

template <int F>
struct ScalarOps<Fixed<F>> {
  using S = Fixed<F>;
  using Coef = ScaledCoef;
  static constexpr bool kIsFloatingPoint = false;
  static constexpr double kHeadroom =
      static_cast<double>(int64_t{1} << (30 - F));  // half the range

  static constexpr S from_double(double v) noexcept { return S::from_double(v); }
  // Both conversions in integer operations, bit for bit the float arithmetic's result:
  // S::from_double(double(v)) and float(raw) * float(2^-F).
  static constexpr S from_float(float v) noexcept { return S::from_float(v); }
  static constexpr S from_int(int32_t v) noexcept { return S::from_int(v); }
  static constexpr double to_double(S v) noexcept { return v.to_double(); }
  static constexpr float to_float(S v) noexcept { return v.to_float(); }
  static constexpr Coef coef(double v) noexcept { return ScaledCoef::from_double(v); }
  // An integer count times a coefficient, rounded once (the count may exceed the Q range).
  static constexpr S scale_int(int32_t v, Coef c) noexcept {
    const int64_t product = fixed_detail::wide_product(v, c.mantissa);
    const int shift = c.shift - F;
    if (shift >= 0) return S::from_raw(fixed_detail::shift_round_saturate(product, shift));
    const int up = -shift > 32 ? 32 : -shift;
    const int64_t limit = std::numeric_limits<int64_t>::max() >> up;
    if (product > limit) return S::max();
    if (product < -limit) return S::lowest();
    return S::from_raw(fixed_detail::saturate32(product * (int64_t{1} << up)));
  }
  static constexpr int32_t round_to_int(S v) noexcept {
    return static_cast<int32_t>(fixed_detail::shift_round_product<F>(v.raw));
  }
  static constexpr S mul_int(S v, int32_t k) noexcept {
    return S::from_raw(fixed_detail::saturate32(int64_t{v.raw} * k));
  }
  // Multiply by 2^k exactly, saturated (k = 0..62). Below 32, v 2^k fits when shifting it back
  // gives v (the shift as unsigned: no overflow); from 32 on only 0 does.
  static constexpr S scale_pow2(S v, int k) noexcept {
    if (k >= 32) return S::from_raw(v.raw == 0 ? 0 : fixed_detail::saturated(v.raw));
    const auto r = static_cast<int32_t>(static_cast<uint32_t>(v.raw) << k);
    // C++20 defines >> of a negative value (arithmetic), whatever the amount below 32.
    // cppcheck-suppress shiftTooManyBitsSigned
    return S::from_raw((r >> k) == v.raw ? r : fixed_detail::saturated(v.raw));
  }

  // All coefficients of one vector share a binary exponent, so the dot product accumulates exactly
  // in int64 and rounds once.
  template <std::size_t N>
  struct CoefVector {
    static_assert(N <= 8, "int64 accumulation bound assumes at most 8 terms");
    std::array<int32_t, N> m{};
    int shift = 0;
    static CoefVector from_doubles(const std::array<double, N>& v) noexcept {
      double largest = 0.0;
      for (double x : v) largest = std::fmax(largest, std::fabs(x));
      const ScaledCoef ref = ScaledCoef::from_double(largest);
      CoefVector r;
      r.shift = ref.shift;
      const double scale = std::ldexp(1.0, ref.shift);
      for (std::size_t i = 0; i < N; ++i) {
        r.m[i] = static_cast<int32_t>(std::lround(v[i] * scale));
      }
      return r;
    }
    // |acc| may come within 2^61 of the int64 limits, where adding the half overflows: the
    // general shift_round there, the cheaper one for |acc| < 2^62 (bits 63 and 62 equal).
    S dot(const std::array<S, N>& x, std::size_t n) const noexcept {
      int64_t acc = 0;
      for (std::size_t i = 0; i < n; ++i) acc += int64_t{x[i].raw} * m[i];
      const auto hi = static_cast<uint32_t>(static_cast<uint64_t>(acc) >> 32);
      if (((hi ^ (hi << 1)) >> 31) == 0)
        return S::from_raw(fixed_detail::shift_round_saturate(acc, shift));
      return S::from_raw(fixed_detail::saturate32(fixed_detail::shift_round(acc, shift)));
    }
  };
};

template <typename S>
using CoefOf = typename ScalarOps<S>::Coef;

template <typename S>
constexpr S clamp(S v, S lo, S hi) noexcept {
  return v < lo ? lo : (hi < v ? hi : v);
}

}  // namespace tjc::control
