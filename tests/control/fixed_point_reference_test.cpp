// The fixed-point primitives are tuned for a 32-bit MCU without FPU (32-bit overflow checks,
// rounding shifts without overflow checks where the operands cannot overflow, float conversions in
// integer operations). They must give bit for bit the results of the straightforward formulas
// below, the specification. Optimised builds compare every float bit pattern and every int32 raw
// for Q16; Debug (sanitizer) builds a dense sweep of them.
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "control/fixed_point.hpp"
#include "control/scalar.hpp"

namespace tjc::control {
namespace {

namespace spec {
constexpr int64_t kMax32 = std::numeric_limits<int32_t>::max();
constexpr int64_t kMin32 = std::numeric_limits<int32_t>::min();
constexpr int64_t kMax64 = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin64 = std::numeric_limits<int64_t>::min();

int32_t saturate32(int64_t v) {
  return v > kMax32 ? static_cast<int32_t>(kMax32)
                    : (v < kMin32 ? static_cast<int32_t>(kMin32) : static_cast<int32_t>(v));
}
int64_t shift_round(int64_t v, int shift) {
  if (shift <= 0) return v;
  const int64_t half = int64_t{1} << (shift - 1);
  if (v >= 0) return (v > kMax64 - half) ? (v >> shift) : ((v + half) >> shift);
  const int64_t mag = (v == kMin64) ? kMax64 : -v;
  return -((mag > kMax64 - half) ? (mag >> shift) : ((mag + half) >> shift));
}
int32_t add(int32_t a, int32_t b) {
  return saturate32(int64_t{a} + b);
}
int32_t sub(int32_t a, int32_t b) {
  return saturate32(int64_t{a} - b);
}
int32_t neg(int32_t a) {
  return saturate32(-int64_t{a});
}
template <int F>
int32_t mul(int32_t a, int32_t b) {
  return saturate32(shift_round(int64_t{a} * b, F));
}
int32_t mul(int32_t x, ScaledCoef c) {
  return saturate32(shift_round(int64_t{x} * c.mantissa, c.shift));
}
template <int F>
int32_t scale_int(int32_t v, ScaledCoef c) {
  const int64_t product = int64_t{v} * c.mantissa;
  const int shift = c.shift - F;
  if (shift >= 0) return saturate32(shift_round(product, shift));
  const int up = -shift > 32 ? 32 : -shift;
  const int64_t limit = kMax64 >> up;
  if (product > limit) return static_cast<int32_t>(kMax32);
  if (product < -limit) return static_cast<int32_t>(kMin32);
  return saturate32(product * (int64_t{1} << up));
}
template <int F>
int32_t round_to_int(int32_t raw) {
  return static_cast<int32_t>(shift_round(raw, F));
}
template <std::size_t N>
int32_t dot(const std::array<int32_t, N>& m, int shift, const std::array<int32_t, N>& x,
            std::size_t n) {
  int64_t acc = 0;
  for (std::size_t i = 0; i < n; ++i) acc += int64_t{x[i]} * m[i];
  return saturate32(shift_round(acc, shift));
}
template <int F>
int32_t from_double(double v) {
  if (!(v == v)) return 0;
  const double scaled = v * static_cast<double>(int64_t{1} << F);
  if (scaled >= 2147483647.0) return static_cast<int32_t>(kMax32);
  if (scaled <= -2147483648.0) return static_cast<int32_t>(kMin32);
  const double rounded = scaled >= 0 ? scaled + 0.5 : scaled - 0.5;
  return static_cast<int32_t>(static_cast<int64_t>(rounded));
}
template <int F>
float to_float(int32_t raw) {
  return static_cast<float>(raw) * static_cast<float>(1.0 / static_cast<double>(int64_t{1} << F));
}
}  // namespace spec

constexpr int32_t kMaxRaw = std::numeric_limits<int32_t>::max();
constexpr int32_t kMinRaw = std::numeric_limits<int32_t>::min();
constexpr int64_t kMax64 = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin64 = std::numeric_limits<int64_t>::min();
constexpr int64_t kProductBound = int64_t{1} << 62;  // |int32 x int32| <= 2^62

constexpr uint64_t kDenseStep = 4099;  // ~10^6 patterns, every value of the low 12 bits
#ifdef NDEBUG
constexpr uint64_t kSweepStep = 1;  // every 32-bit pattern
#else
constexpr uint64_t kSweepStep = kDenseStep;
#endif

// Reports the first few mismatches only: the sweeps run billions of comparisons, so the check
// is inline and the report is not.
class Mismatches {
 public:
  bool full() const { return count_ >= 8; }
  template <typename T>
  void check(T got, T want, const char* what, uint64_t operand) {
    if (got != want) [[unlikely]]
      report(what, operand, static_cast<int64_t>(got), static_cast<int64_t>(want));
  }

 private:
  [[gnu::noinline]] void report(const char* what, uint64_t operand, int64_t got, int64_t want) {
    if (full()) return;
    ADD_FAILURE() << what << " operand 0x" << std::hex << operand << ": got " << std::dec << got
                  << ", want " << want;
    ++count_;
  }
  int count_ = 0;
};

// Signs, int32 and int64 extremes and their neighbours, powers of two and their neighbours.
std::vector<int64_t> corner_values() {
  std::vector<int64_t> v = {kMax64, kMin64, -kProductBound};
  for (int64_t d = 1; d <= 2; ++d) {
    v.push_back(kMax64 - d);
    v.push_back(kMin64 + d);
    v.push_back(spec::kMax32 - d);
    v.push_back(spec::kMax32 + d);
    v.push_back(spec::kMin32 - d);
    v.push_back(spec::kMin32 + d);
  }
  for (int p = 0; p <= 62; ++p) {
    const int64_t two_p = int64_t{1} << p;
    for (int64_t d : {-1, 0, 1}) {
      v.push_back(two_p + d);
      v.push_back(-two_p + d);
    }
  }
  return v;
}

std::vector<int32_t> corner_raws() {
  std::vector<int32_t> r;
  for (int64_t v : corner_values()) {
    if (v >= spec::kMin32 && v <= spec::kMax32) r.push_back(static_cast<int32_t>(v));
  }
  return r;
}

// Random int64 of every magnitude: a full-width draw shifted down by a random amount.
int64_t any_magnitude(std::mt19937_64& rng) {
  return static_cast<int64_t>(rng()) >> (rng() % 64);
}
int32_t any_raw(std::mt19937_64& rng) {
  return static_cast<int32_t>(static_cast<int64_t>(rng()) >> (32 + rng() % 32));
}

// Operands of a rounding shift by s: around the ties q 2^s +- 2^(s-1), around the overflow bounds
// of v + half, corners, random.
std::vector<int64_t> shift_operands(int s, std::mt19937_64& rng) {
  std::vector<int64_t> v = corner_values();
  if (s >= 1) {
    const int64_t half = int64_t{1} << (s - 1);
    for (int64_t d = -2; d <= 2; ++d) {
      if (d <= half) v.push_back(kMax64 - half + d);
      v.push_back(half - kMax64 + d);
      v.push_back(kProductBound - half + d);
      v.push_back(half - kProductBound + d);
    }
    for (int i = 0; i < 200; ++i) {
      // q 2^s with |q 2^s| < 2^62, then the ties on either side.
      const int64_t base = (any_magnitude(rng) >> 2) & ~((int64_t{1} << s) - 1);
      for (const int64_t d : {-half - 1, -half, -half + 1, int64_t{-1}, int64_t{0}, int64_t{1},
                              half - 1, half, half + 1}) {
        v.push_back(base + d);
      }
    }
  }
  for (int i = 0; i < 2000; ++i) v.push_back(any_magnitude(rng));
  return v;
}

template <int S>
void check_constant_shift(const std::vector<int64_t>& values, Mismatches& bad) {
  for (int64_t v : values) {
    if (v < -kProductBound || v > kProductBound) continue;
    bad.check(fixed_detail::shift_round_product<S>(v), spec::shift_round(v, S),
              "shift_round_product<S>", static_cast<uint64_t>(v));
  }
}
template <int... S>
void check_constant_shifts(std::integer_sequence<int, S...>, std::mt19937_64& rng,
                           Mismatches& bad) {
  (check_constant_shift<S + 1>(shift_operands(S + 1, rng), bad), ...);
}

// The conversions stay usable in constant expressions.
static_assert(ScalarOps<Q16>::from_float(-1.5f).raw == -3 << 15);
static_assert(ScalarOps<Q16>::from_float(0.5f / 65536.0f).raw == 1);
static_assert(ScalarOps<Q16>::to_float(Q16::from_raw(-3 << 15)) == -1.5f);

TEST(FixedPointReference, Saturate32) {
  Mismatches bad;
  std::mt19937_64 rng(1);
  std::vector<int64_t> values = corner_values();
  for (int i = 0; i < 1000000; ++i) values.push_back(any_magnitude(rng));
  for (int64_t v : values) {
    bad.check(fixed_detail::saturate32(v), spec::saturate32(v), "saturate32",
              static_cast<uint64_t>(v));
  }
}

TEST(FixedPointReference, ShiftRoundEveryShift) {
  Mismatches bad;
  std::mt19937_64 rng(2);
  for (int s = -2; s <= 62; ++s) {
    for (int64_t v : shift_operands(s, rng)) {
      bad.check(fixed_detail::shift_round(v, s), spec::shift_round(v, s), "shift_round",
                static_cast<uint64_t>(v));
      if (v >= -kProductBound && v <= kProductBound) {
        bad.check(fixed_detail::shift_round_product(v, s), spec::shift_round(v, s),
                  "shift_round_product", static_cast<uint64_t>(v));
      }
    }
  }
  check_constant_shifts(std::make_integer_sequence<int, 62>{}, rng, bad);
}

TEST(FixedPointReference, AddSubtractNegate) {
  Mismatches bad;
  std::mt19937_64 rng(3);
  const std::vector<int32_t> corners = corner_raws();
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (int32_t a : corners) {
    for (int32_t b : corners) pairs.emplace_back(a, b);
  }
  for (int i = 0; i < 1000000; ++i) {
    pairs.emplace_back(static_cast<int32_t>(rng()), static_cast<int32_t>(rng()));
    pairs.emplace_back(any_raw(rng), any_raw(rng));
  }
  for (auto [a, b] : pairs) {
    const uint64_t operands = (uint64_t{static_cast<uint32_t>(a)} << 32) | static_cast<uint32_t>(b);
    bad.check((Q16::from_raw(a) + Q16::from_raw(b)).raw, spec::add(a, b), "a + b", operands);
    bad.check((Q16::from_raw(a) - Q16::from_raw(b)).raw, spec::sub(a, b), "a - b", operands);
    bad.check((-Q16::from_raw(a)).raw, spec::neg(a), "-a", operands);
  }
}

template <int F>
void check_multiply(std::mt19937_64& rng, Mismatches& bad) {
  using Q = Fixed<F>;
  const std::vector<int32_t> corners = corner_raws();
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (int32_t a : corners) {
    for (int32_t b : corners) pairs.emplace_back(a, b);
  }
  for (int i = 0; i < 200000; ++i) {
    pairs.emplace_back(any_raw(rng), any_raw(rng));
    // An odd a times an odd multiple of 2^(F-1): the product is exactly a tie.
    const auto a = static_cast<int32_t>(any_raw(rng) | 1);
    const auto b = static_cast<int32_t>(((any_raw(rng) >> F) | 1) * (int32_t{1} << (F - 1)));
    pairs.emplace_back(a, b);
    pairs.emplace_back(a, static_cast<int32_t>(b + 1));
    pairs.emplace_back(a, static_cast<int32_t>(b - 1));
  }
  for (auto [a, b] : pairs) {
    const uint64_t operands = (uint64_t{static_cast<uint32_t>(a)} << 32) | static_cast<uint32_t>(b);
    bad.check((Q::from_raw(a) * Q::from_raw(b)).raw, spec::mul<F>(a, b), "a * b", operands);
  }
}

TEST(FixedPointReference, MultiplyForSeveralFormats) {
  Mismatches bad;
  std::mt19937_64 rng(4);
  check_multiply<1>(rng, bad);
  check_multiply<8>(rng, bad);
  check_multiply<16>(rng, bad);
  check_multiply<30>(rng, bad);
}

// Mantissas of every size (the operator does not rely on the 29-bit bound), every shift.
TEST(FixedPointReference, ScaledCoefProductAndScaleInt) {
  Mismatches bad;
  std::mt19937_64 rng(5);
  const std::vector<int32_t> corners = corner_raws();
  for (int s = -2; s <= 62; ++s) {
    std::vector<int32_t> mantissas = corners;
    for (int i = 0; i < 64; ++i) mantissas.push_back(any_raw(rng));
    for (int32_t m : mantissas) {
      std::vector<int32_t> xs = corners;
      for (int i = 0; i < 64; ++i) xs.push_back(any_raw(rng));
      for (int32_t x : xs) {
        const ScaledCoef c{m, s};
        const uint64_t operands =
            (uint64_t{static_cast<uint32_t>(x)} << 32) | static_cast<uint32_t>(m);
        bad.check((Q16::from_raw(x) * c).raw, spec::mul(x, c), "x * coef", operands);
        bad.check((c * Q16::from_raw(x)).raw, spec::mul(x, c), "coef * x", operands);
        bad.check(ScalarOps<Q16>::scale_int(x, c).raw, spec::scale_int<16>(x, c), "scale_int",
                  operands);
        if (bad.full()) return;
      }
    }
  }
}

TEST(FixedPointReference, RoundToInt) {
  Mismatches bad;
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kDenseStep) {
    const auto r = static_cast<int32_t>(static_cast<uint32_t>(i));
    bad.check(ScalarOps<Q16>::round_to_int(Q16::from_raw(r)), spec::round_to_int<16>(r),
              "round_to_int", i);
  }
  for (int32_t r : corner_raws()) {
    bad.check(ScalarOps<Fixed<1>>::round_to_int(Fixed<1>::from_raw(r)), spec::round_to_int<1>(r),
              "round_to_int Q1", static_cast<uint32_t>(r));
    bad.check(ScalarOps<Fixed<30>>::round_to_int(Fixed<30>::from_raw(r)), spec::round_to_int<30>(r),
              "round_to_int Q30", static_cast<uint32_t>(r));
  }
}

// |m| <= 2^29 (what from_doubles produces), raws up to the int32 extremes, every shift and length.
// Eight terms of 2^31 x 2^29 would reach 2^63 and overflow the accumulator: there |m| < 2^29.
template <std::size_t N>
void check_dot(std::mt19937_64& rng, Mismatches& bad) {
  using Vector = ScalarOps<Q16>::CoefVector<N>;
  constexpr int32_t kM = (int32_t{1} << 29) - (N < 8 ? 0 : 1);
  std::uniform_int_distribution<int32_t> mantissa(-kM, kM);
  const auto extreme_raw = [&rng] { return (rng() & 1) ? kMaxRaw : kMinRaw; };
  for (int s = 0; s <= 62; ++s) {
    for (int trial = 0; trial < 2000; ++trial) {
      Vector v;
      v.shift = s;
      std::array<Q16, N> x{};
      std::array<int32_t, N> xr{};
      const int kind = trial % 4;
      for (std::size_t i = 0; i < N; ++i) {
        switch (kind) {
          case 0:  // random
            v.m[i] = mantissa(rng);
            xr[i] = any_raw(rng);
            break;
          case 1:  // extreme raws
            v.m[i] = mantissa(rng);
            xr[i] = extreme_raw();
            break;
          case 2:  // extreme raws and mantissas
            v.m[i] = (rng() & 1) ? kM : -kM;
            xr[i] = extreme_raw();
            break;
          default:  // the largest sums of either sign, up to within 2^61 of the int64 limits
            v.m[i] = (trial & 4) ? kM : -kM;
            xr[i] = kMinRaw;
        }
        x[i] = Q16::from_raw(xr[i]);
      }
      for (std::size_t n = 0; n <= N; ++n) {
        bad.check(v.dot(x, n).raw, spec::dot(v.m, s, xr, n), "dot",
                  (uint64_t{static_cast<uint32_t>(s)} << 32) | n);
      }
      if (bad.full()) return;
    }
  }
}

TEST(FixedPointReference, CoefVectorDot) {
  Mismatches bad;
  std::mt19937_64 rng(6);
  check_dot<1>(rng, bad);
  check_dot<6>(rng, bad);
  check_dot<8>(rng, bad);
}

template <int F>
void check_to_float(int32_t r, Mismatches& bad) {
  bad.check(std::bit_cast<uint32_t>(ScalarOps<Fixed<F>>::to_float(Fixed<F>::from_raw(r))),
            std::bit_cast<uint32_t>(spec::to_float<F>(r)), "to_float", static_cast<uint32_t>(r));
}
// Fixed::to_float keeps the value it had through double.
template <int F>
void check_member_to_float(int32_t r, Mismatches& bad) {
  const Fixed<F> x = Fixed<F>::from_raw(r);
  bad.check(std::bit_cast<uint32_t>(x.to_float()),
            std::bit_cast<uint32_t>(static_cast<float>(x.to_double())), "Fixed::to_float",
            static_cast<uint32_t>(r));
}

// Raws around the 24-bit rounding point of every magnitude: the ties and their neighbours.
template <int F>
void check_to_float_structured(std::mt19937_64& rng, Mismatches& bad) {
  for (int32_t r : corner_raws()) {
    check_to_float<F>(r, bad);
    check_member_to_float<F>(r, bad);
  }
  for (int top = 24; top <= 30; ++top) {
    const int cut = top - 23;  // bits below the 24 kept ones
    for (int i = 0; i < 2000; ++i) {
      const auto high = static_cast<uint32_t>((rng() | (uint64_t{1} << top)) >> cut << cut) &
                        ((uint32_t{2} << top) - 1u);
      const uint32_t tie = uint32_t{1} << (cut - 1);
      for (uint32_t low : {0u, 1u, tie - 1u, tie, tie + 1u, (tie << 1) - 1u}) {
        const auto r = static_cast<int32_t>(high | low);
        for (int32_t signed_r : {r, -r}) {
          check_to_float<F>(signed_r, bad);
          check_member_to_float<F>(signed_r, bad);
        }
      }
    }
  }
}

TEST(FixedPointReference, ToFloatEveryRawQ16) {
  Mismatches bad;
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kSweepStep) {
    check_to_float<16>(static_cast<int32_t>(static_cast<uint32_t>(i)), bad);
  }
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kDenseStep) {
    check_member_to_float<16>(static_cast<int32_t>(static_cast<uint32_t>(i)), bad);
  }
  std::mt19937_64 rng(7);
  check_to_float_structured<16>(rng, bad);
}

TEST(FixedPointReference, ToFloatOtherFormats) {
  Mismatches bad;
  std::mt19937_64 rng(8);
  check_to_float_structured<1>(rng, bad);
  check_to_float_structured<15>(rng, bad);
  check_to_float_structured<24>(rng, bad);
  check_to_float_structured<30>(rng, bad);
}

template <int F>
void check_from_float(uint32_t bits, Mismatches& bad) {
  const float v = std::bit_cast<float>(bits);
  const int32_t want = spec::from_double<F>(static_cast<double>(v));
  bad.check(ScalarOps<Fixed<F>>::from_float(v).raw, want, "from_float", bits);
}

// Every sign and exponent with significands at the extremes and around the rounding ties of
// every position.
template <int F>
void check_from_float_structured(std::mt19937_64& rng, Mismatches& bad) {
  for (uint32_t sign_exponent = 0; sign_exponent < 512; ++sign_exponent) {
    const uint32_t top = sign_exponent << 23;
    for (uint32_t m : {0u, 1u, 2u, 0x400000u, 0x3FFFFFu, 0x400001u, 0x7FFFFEu, 0x7FFFFFu}) {
      check_from_float<F>(top | m, bad);
    }
    for (int j = 0; j < 23; ++j) {
      for (int i = 0; i < 4; ++i) {
        const auto high = static_cast<uint32_t>(rng()) & (0x7FFFFFu << (j + 1)) & 0x7FFFFFu;
        const uint32_t tie = high | (uint32_t{1} << j);
        for (uint32_t m : {tie - 1u, tie, tie + 1u})
          check_from_float<F>(top | (m & 0x7FFFFFu), bad);
      }
    }
  }
}

TEST(FixedPointReference, FromFloatEveryBitPatternQ16) {
  Mismatches bad;
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kSweepStep) {
    check_from_float<16>(static_cast<uint32_t>(i), bad);
  }
  std::mt19937_64 rng(9);
  check_from_float_structured<16>(rng, bad);
}

TEST(FixedPointReference, FromFloatOtherFormats) {
  Mismatches bad;
  std::mt19937_64 rng(10);
  check_from_float_structured<1>(rng, bad);
  check_from_float_structured<8>(rng, bad);
  check_from_float_structured<24>(rng, bad);
  check_from_float_structured<30>(rng, bad);
}

}  // namespace
}  // namespace tjc::control
