// The fixed-point primitives are tuned for a 32-bit MCU without FPU (32-bit overflow checks,
// rounding shifts without overflow checks where the operands cannot overflow, float conversions in
// integer operations). They must give bit for bit the results of the straightforward formulas
// below, the specification. Optimised builds compare every float bit pattern and every int32 raw
// for Q16; Debug (sanitizer) builds a dense sweep of them.
#include <array>
#include <bit>
#include <cmath>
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
// r 2^k for k = 0..62 (beyond 32 the int64 product could overflow: any r != 0 saturates there).
int32_t scale_pow2(int32_t r, int k) {
  if (k > 32)
    return r == 0 ? 0 : (r > 0 ? static_cast<int32_t>(kMax32) : static_cast<int32_t>(kMin32));
  return saturate32(int64_t{r} * (int64_t{1} << k));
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
// The every-raw sweeps of two-operand functions rotate the second operand per block of 2^16
// consecutive raws (predictable branches), so that each value meets raws across the whole range.
constexpr int kBlockBits = 16;
#ifdef NDEBUG
constexpr uint64_t kSweepStep = 1;  // every 32-bit pattern
// The sweeps of one operand against many values of the other: ~10^6 / ~65000 raws.
constexpr uint64_t kCrossStep = kDenseStep;
constexpr uint64_t kCrossCoarseStep = 65521;
#else
constexpr uint64_t kSweepStep = kDenseStep;
constexpr uint64_t kCrossStep = 65521;
constexpr uint64_t kCrossCoarseStep = 1048573;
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
        bad.check(fixed_detail::shift_round_saturate(v, s),
                  spec::saturate32(spec::shift_round(v, s)), "shift_round_saturate",
                  static_cast<uint64_t>(v));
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

// x * c and scale_int(x, c) against the specification, for c as from_parts makes it (the
// high-word path where it applies) and with only mantissa and shift set (the general path).
void check_coef(int32_t x, int32_t m, int s, Mismatches& bad) {
  const uint64_t operands = (uint64_t{static_cast<uint32_t>(x)} << 32) | static_cast<uint32_t>(m);
  const ScaledCoef plain{m, s};
  const int32_t want = spec::mul(x, plain);
  const int32_t want_int = spec::scale_int<16>(x, plain);
  for (const ScaledCoef& c : {plain, ScaledCoef::from_parts(m, s)}) {
    bad.check((Q16::from_raw(x) * c).raw, want, "x * coef", operands);
    bad.check((c * Q16::from_raw(x)).raw, want, "coef * x", operands);
    bad.check(ScalarOps<Q16>::scale_int(x, c).raw, want_int, "scale_int", operands);
  }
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
      for (int32_t x : xs) check_coef(x, m, s, bad);
      if (bad.full()) return;
    }
  }
}

// from_parts derives the same value: high_mantissa / 2^(32 + high_shift) == mantissa / 2^shift,
// compared as integers, with the bias that rounds it; and from_double goes through from_parts.
TEST(FixedPointReference, ScaledCoefHighWordFormIsTheSameValue) {
  std::mt19937_64 rng(11);
  int high_word = 0;
  for (int s = -2; s <= 62; ++s) {
    std::vector<int32_t> mantissas = corner_raws();
    for (int i = 0; i < 64; ++i) mantissas.push_back(any_raw(rng));
    for (int32_t m : mantissas) {
      const ScaledCoef c = ScaledCoef::from_parts(m, s);
      ASSERT_EQ(c.mantissa, m);
      ASSERT_EQ(c.shift, s);
      if (c.high_mantissa == 0) {
        // Only where the mantissa, shifted to a shift of at least 32, does not fit int32.
        const int64_t high = s >= 30 ? int64_t{m} * (int64_t{1} << (s < 32 ? 32 - s : 0)) : 0;
        const bool fits = high != 0 && high >= kMinRaw && high <= kMaxRaw;
        EXPECT_FALSE(fits) << m << " / 2^" << s;
        continue;
      }
      ++high_word;
      ASSERT_GE(c.high_shift, 0);
      ASSERT_LE(c.high_shift, 30);
      ASSERT_GE(s, 30);
      // m 2^(32 + high_shift - s) == high_mantissa, with 32 + high_shift - s in 0..2.
      const int up = 32 + c.high_shift - s;
      ASSERT_GE(up, 0);
      ASSERT_LE(up, 2);
      EXPECT_EQ(int64_t{m} * (int64_t{1} << up), int64_t{c.high_mantissa}) << m << " / 2^" << s;
      EXPECT_EQ(c.high_half, int64_t{1} << (31 + c.high_shift)) << m << " / 2^" << s;
    }
  }
  EXPECT_GT(high_word, 1000);
  for (double v : {0.3, -0.3, 0.2, 0.1, 1e-3, 1e-9, 0.7, -100.0, 1e9, 0.0}) {
    const ScaledCoef c = ScaledCoef::from_double(v);
    const ScaledCoef p = ScaledCoef::from_parts(c.mantissa, c.shift);
    EXPECT_EQ(c.high_mantissa, p.high_mantissa) << v;
    EXPECT_EQ(c.high_shift, p.high_shift) << v;
    EXPECT_EQ(c.high_half, p.high_half) << v;
    EXPECT_EQ(c.high_mantissa != 0, std::fabs(v) < 0.5 && v != 0.0) << v;
  }
}

// A cheap generator for the long random runs (mt19937_64 would dominate their time).
struct SplitMix64 {
  uint64_t state;
  uint64_t operator()() {
    uint64_t z = (state += 0x9E3779B97F4A7C15u);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9u;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBu;
    return z ^ (z >> 31);
  }
};

// Mantissas for one shift: the 29-bit range from_double produces (both ends, both signs), the
// int32 corners, random ones of every size.
std::vector<int32_t> coef_mantissas(std::mt19937_64& rng) {
  std::vector<int32_t> m = {1 << 28,
                            (1 << 28) + 1,
                            (1 << 29) - 1,
                            1 << 29,
                            -(1 << 28),
                            -(1 << 28) - 1,
                            -(1 << 29) + 1,
                            -(1 << 29),
                            kMaxRaw,
                            kMinRaw,
                            kMinRaw + 1,
                            1,
                            -1,
                            3,
                            1 << 30,
                            -(1 << 30),
                            (1 << 30) - 1};
  for (int i = 0; i < 8; ++i) {
    const auto r = static_cast<int32_t>(rng());
    m.push_back(r >> 3);  // 29 bits
    m.push_back(r);
    m.push_back(any_raw(rng));
  }
  return m;
}

// Every shift 0..62 and the mantissas above, times a dense set of raws (an odd step: every low bit
// pattern up to the step) plus the corners.
TEST(FixedPointReference, ScaledCoefEveryShiftDenseRaws) {
  Mismatches bad;
  std::mt19937_64 rng(12);
  std::vector<int32_t> xs = corner_raws();
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kCrossCoarseStep) {
    xs.push_back(static_cast<int32_t>(static_cast<uint32_t>(i)));
  }
  for (int s = 0; s <= 62; ++s) {
    for (int32_t m : coef_mantissas(rng)) {
      for (int32_t x : xs) check_coef(x, m, s, bad);
      if (bad.full()) return;
    }
  }
}

// Every raw (Optimised builds, two tests of ~8 s, the non-negative and the negative raws; Debug a
// dense sweep), each against one of a set of coefficients rotating per block, which covers every
// path: the high-word path at shifts 30..62 (a 31-bit mantissa from shifts 30 and 31), the general
// path with and without saturation, shift 0.
void check_coefs_every_raw(uint64_t begin, uint64_t end) {
  Mismatches bad;
  std::vector<ScaledCoef> coefs;
  for (double v : {0.3,  -0.3,  0.2,   -0.45, 0.1,  -0.07, 0.05, 0.02,   -3e-3, 1e-3,
                   1e-5, -1e-9, 3e-12, 0.7,   -0.9, 1.5,   3.3,  -100.0, 1e4,   3e8}) {
    coefs.push_back(ScaledCoef::from_double(v));
  }
  for (int s : {30, 31, 32, 33, 40, 62}) {
    // The widest high mantissas: kMinRaw and kMaxRaw - 3 or kMaxRaw after the shift up.
    const int up = s < 32 ? 32 - s : 0;
    coefs.push_back(ScaledCoef::from_parts(kMinRaw >> up, s));
    coefs.push_back(ScaledCoef::from_parts(kMaxRaw >> up, s));
  }
  coefs.push_back(ScaledCoef::from_parts(kMinRaw, 62));
  coefs.push_back(ScaledCoef::from_parts(12345, 0));
  std::vector<ScaledCoef> block_coef(std::size_t{1} << (32 - kBlockBits));
  for (std::size_t b = 0; b < block_coef.size(); ++b) block_coef[b] = coefs[b % coefs.size()];
  for (uint64_t i = begin; i < end; i += kSweepStep) {
    const auto x = static_cast<int32_t>(static_cast<uint32_t>(i));
    const ScaledCoef& c = block_coef[i >> kBlockBits];
    bad.check((Q16::from_raw(x) * c).raw, spec::mul(x, c), "x * coef", i);
  }
}
TEST(FixedPointReference, ScaledCoefEveryNonNegativeRaw) {
  check_coefs_every_raw(0, uint64_t{1} << 31);
}
TEST(FixedPointReference, ScaledCoefEveryNegativeRaw) {
  check_coefs_every_raw(uint64_t{1} << 31, uint64_t{1} << 32);
}

// Random pairs: raws of every magnitude times coefficients of every shift and mantissa size.
TEST(FixedPointReference, ScaledCoefRandomPairs) {
  Mismatches bad;
  std::mt19937_64 rng(13);
  std::vector<ScaledCoef> coefs;
  for (int i = 0; i < 4096; ++i) {
    const int s = static_cast<int>(rng() % 63);
    const auto r = static_cast<int32_t>(rng());
    coefs.push_back(ScaledCoef::from_parts((i & 1) ? r >> 3 : any_raw(rng), s));
  }
#ifdef NDEBUG
  constexpr int kPairs = 200'000'000;
#else
  constexpr int kPairs = 2'000'000;
#endif
  SplitMix64 gen{14};
  for (int i = 0; i < kPairs; ++i) {
    const uint64_t r = gen();
    const ScaledCoef& c = coefs[r & 4095];
    // Raws of every magnitude: a 32-bit draw shifted down by 0..31.
    const auto x = static_cast<int32_t>(static_cast<uint32_t>(r >> 32)) >> ((r >> 12) & 31);
    bad.check((Q16::from_raw(x) * c).raw, spec::mul(x, c), "x * coef", r);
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
      const int kind = trial % 5;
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
          case 3:  // the largest sums of either sign, up to within 2^61 of the int64 limits
            v.m[i] = (trial & 8) ? kM : -kM;
            xr[i] = kMinRaw;
            break;
          default:  // sums around +-2^62: four terms of +-2^31 2^29, the rest small
            v.m[i] = i < 4 ? ((trial & 8) ? kM : -kM) : mantissa(rng) >> (rng() % 30);
            xr[i] = i < 4 ? ((trial & 16) ? kMinRaw : kMaxRaw) : any_raw(rng) >> (rng() % 32);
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

// Every raw (Optimised builds, ~5 s; Debug a dense sweep): from_int and negation; from_int in
// other formats on the corners.
TEST(FixedPointReference, FromIntAndNegateEveryRaw) {
  Mismatches bad;
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kSweepStep) {
    const auto r = static_cast<int32_t>(static_cast<uint32_t>(i));
    bad.check(Q16::from_int(r).raw, spec::saturate32(int64_t{r} * 65536), "from_int", i);
    bad.check((-Q16::from_raw(r)).raw, spec::neg(r), "-a", i);
  }
  for (int32_t r : corner_raws()) {
    const auto u = static_cast<uint32_t>(r);
    bad.check(Fixed<1>::from_int(r).raw, spec::saturate32(int64_t{r} * 2), "from_int Q1", u);
    bad.check(Fixed<30>::from_int(r).raw, spec::saturate32(int64_t{r} * (int64_t{1} << 30)),
              "from_int Q30", u);
  }
}

// scale_pow2 for k = 0..62: every raw (Optimised builds, ~8 s; Debug a dense sweep) with k rotating
// per block, then the corners and a dense sweep with every k.
TEST(FixedPointReference, ScalePow2EveryRaw) {
  Mismatches bad;
  std::vector<int> block_k(std::size_t{1} << (32 - kBlockBits));
  for (std::size_t b = 0; b < block_k.size(); ++b) block_k[b] = static_cast<int>(b % 63);
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kSweepStep) {
    const auto r = static_cast<int32_t>(static_cast<uint32_t>(i));
    const int k = block_k[i >> kBlockBits];
    bad.check(ScalarOps<Q16>::scale_pow2(Q16::from_raw(r), k).raw, spec::scale_pow2(r, k),
              "scale_pow2", i);
  }
  std::vector<int32_t> rs = corner_raws();
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kCrossStep) {
    rs.push_back(static_cast<int32_t>(static_cast<uint32_t>(i)));
  }
  for (int k = 0; k <= 62; ++k) {
    for (int32_t r : rs) {
      bad.check(ScalarOps<Q16>::scale_pow2(Q16::from_raw(r), k).raw, spec::scale_pow2(r, k),
                "scale_pow2",
                (uint64_t{static_cast<uint32_t>(k)} << 32) | static_cast<uint32_t>(r));
    }
  }
}

// A dense sweep of a against the corners of b, and random pairs.
TEST(FixedPointReference, AddSubtractDense) {
  Mismatches bad;
  const std::vector<int32_t> corners = corner_raws();
  for (uint64_t i = 0; i < (uint64_t{1} << 32); i += kCrossStep) {
    const auto a = static_cast<int32_t>(static_cast<uint32_t>(i));
    for (int32_t b : corners) {
      const uint64_t operands = (i << 32) | static_cast<uint32_t>(b);
      bad.check((Q16::from_raw(a) + Q16::from_raw(b)).raw, spec::add(a, b), "a + b", operands);
      bad.check((Q16::from_raw(b) + Q16::from_raw(a)).raw, spec::add(b, a), "b + a", operands);
      bad.check((Q16::from_raw(a) - Q16::from_raw(b)).raw, spec::sub(a, b), "a - b", operands);
      bad.check((Q16::from_raw(b) - Q16::from_raw(a)).raw, spec::sub(b, a), "b - a", operands);
    }
  }
#ifdef NDEBUG
  constexpr int kPairs = 200'000'000;
#else
  constexpr int kPairs = 2'000'000;
#endif
  SplitMix64 gen{15};
  for (int i = 0; i < kPairs; ++i) {
    const uint64_t r = gen();
    const auto a = static_cast<int32_t>(static_cast<uint32_t>(r));
    const auto b = static_cast<int32_t>(static_cast<uint32_t>(r >> 32)) >> ((r >> 7) & 15);
    bad.check((Q16::from_raw(a) + Q16::from_raw(b)).raw, spec::add(a, b), "a + b", r);
    bad.check((Q16::from_raw(a) - Q16::from_raw(b)).raw, spec::sub(a, b), "a - b", r);
  }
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
