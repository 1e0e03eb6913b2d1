#pragma once
// Cheap, accurate elementary functions for the plant's hot path.
//
// libm's sin/exp/tanh are accurate but are out-of-line calls with argument checks; the plant
// evaluates them about 40 times per 1 ms control period. These are inline, branch-light and use
// only +, -, *, / so that they are also reproducible bit for bit wherever IEEE doubles are.
// Their error bounds are stated here and asserted in tests/sim_hal/test_fast_math.cpp against libm.
// The hot ones are always_inline: GCC otherwise leaves some out of line in the plant's big loop,
// and a call there costs more than the function.

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace tjc::sim::fast_math {

namespace detail {

// Round to nearest integer (ties to even) without libm: adding 1.5 * 2^52 pushes the fraction
// out of the mantissa. Valid for |x| < 2^51; relies on strict IEEE double arithmetic (no
// -ffast-math).
[[gnu::always_inline]] inline double round_to_int(double x) {
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52
  return (x + kShifter) - kShifter;
}

// Taylor coefficients 1/k!; on the reduced ranges below the truncation error is < 5e-17. Estrin's
// scheme in r^2, r^4, r^8: half the dependency chain of Horner's.
[[gnu::always_inline]] inline double sin_poly(double r) {  // |r| <= pi/4 (+ reduction slack)
  const double r2 = r * r;
  const double r4 = r2 * r2;
  const double r8 = r4 * r4;
  const double p = ((-1.6666666666666666667e-1 + r2 * 8.3333333333333333333e-3) +
                    r4 * (-1.9841269841269841270e-4 + r2 * 2.7557319223985890653e-6)) +
                   r8 * ((-2.5052108385441718775e-8 + r2 * 1.6059043836821614599e-10) +
                         r4 * -7.6471637318198164759e-13);
  return r + r * r2 * p;
}

[[gnu::always_inline]] inline double cos_poly(double r) {  // |r| <= pi/4 (+ reduction slack)
  const double r2 = r * r;
  const double r4 = r2 * r2;
  const double r8 = r4 * r4;
  const double p = ((-0.5 + r2 * 4.1666666666666666667e-2) +
                    r4 * (-1.3888888888888888889e-3 + r2 * 2.4801587301587301587e-5)) +
                   r8 * ((-2.7557319223985890653e-7 + r2 * 2.0876756987868098979e-9) +
                         r4 * (-1.1470745597729724714e-11 + r2 * 4.7794773323873852974e-14));
  return 1.0 + r2 * p;
}

}  // namespace detail

// Arguments beyond this fall back to libm (the two-part Cody-Waite reduction below keeps the
// reduced argument accurate to ~1e-16 only while the quadrant count is small).
inline constexpr double kSinFastRangeRad = 1.0e5;

struct SinCos {
  double sin;
  double cos;
};

// sin(x) and cos(x). |error| <= 4e-16 for |x| <= kSinFastRangeRad (tested); libm beyond.
inline SinCos sincos(double x) {
  if (!(std::fabs(x) <= kSinFastRangeRad)) return {std::sin(x), std::cos(x)};  // also NaN
  // Quadrant reduction x = k pi/2 + r, pi/2 = kPio2Hi + kPio2Lo with kPio2Hi having 33 significant
  // bits so that k * kPio2Hi is exact for |k| < 2^20 (fdlibm's constants).
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  const double k = detail::round_to_int(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const auto quadrant = static_cast<std::uint32_t>(static_cast<std::int32_t>(k)) & 3U;
  const double s = detail::sin_poly(r);
  const double c = detail::cos_poly(r);
  const bool swap = (quadrant & 1U) != 0U;
  const double sin_abs = swap ? c : s;
  const double cos_abs = swap ? s : c;
  return {(quadrant & 2U) != 0U ? -sin_abs : sin_abs,
          ((quadrant + 1U) & 2U) != 0U ? -cos_abs : cos_abs};
}

// sin(x). Same bound as sincos().
[[gnu::always_inline]] inline double sin(double x) {
  if (!(std::fabs(x) <= kSinFastRangeRad)) return std::sin(x);
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;
  constexpr double kPio2Lo = 6.07710050650619224932e-11;
  const double k = detail::round_to_int(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const auto quadrant = static_cast<std::uint32_t>(static_cast<std::int32_t>(k)) & 3U;
  const double v = (quadrant & 1U) != 0U ? detail::cos_poly(r) : detail::sin_poly(r);
  return (quadrant & 2U) != 0U ? -v : v;
}

// gain * (sin(x) - x) for an argument that moves little between calls (the link angle between
// substeps; the gravity remainder of the plant). A degree-7 Taylor polynomial about a cached
// anchor a, in d = x - a with |d| <= 1/64 (truncation < 1e-19), coefficients from one sincos(a)
// and re-anchored when x has moved further. Estrin's scheme: about a third of sin()'s latency.
// |error| <= 1e-15 gain (1 + |x|) (tested; the |x| part is the rounding of x itself).
// The result depends on where the anchor is only in the last bits, and deterministically.
class SinRemainderTracker {
 public:
  explicit SinRemainderTracker(double gain = 1.0) : gain_(gain) {}

  [[gnu::always_inline]] double operator()(double x) {
    const double d = x - anchor_;
    if (!(std::fabs(d) <= kMaxOffset)) return reanchor(x);  // also the first call (anchor NaN)
    const double d2 = d * d;
    const double d4 = d2 * d2;
    return ((c_[0] + c_[1] * d) + d2 * (c_[2] + c_[3] * d)) +
           d4 * ((c_[4] + c_[5] * d) + d2 * (c_[6] + c_[7] * d));
  }

 private:
  static constexpr double kMaxOffset = 1.0 / 64.0;

  // Out of line and cold so that operator() stays small enough to inline.
  [[gnu::noinline, gnu::cold]] double reanchor(double x) {
    // sin(a + d) - (a + d) = (s - a) + (c - 1) d - s d^2/2 - c d^3/6 + s d^4/24 + c d^5/120 - ...
    const SinCos sc = sincos(x);
    const double s = gain_ * sc.sin;
    const double c = gain_ * sc.cos;
    anchor_ = x;
    c_ = {s - gain_ * x,
          c - gain_,
          -0.5 * s,
          -1.6666666666666666667e-1 * c,
          4.1666666666666666667e-2 * s,
          8.3333333333333333333e-3 * c,
          -1.3888888888888888889e-3 * s,
          -1.9841269841269841270e-4 * c};
    return c_[0];
  }

  double gain_;
  double anchor_ = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 8> c_{};
};

namespace detail {
// 2^(j/256), j = 0..255, correctly rounded (computed with 60-digit decimal arithmetic).
inline constexpr double kExp2Table[256] = {
    0x1.0000000000000p+0, 0x1.00b1afa5abcbfp+0, 0x1.0163da9fb3335p+0, 0x1.02168143b0281p+0,
    0x1.02c9a3e778061p+0, 0x1.037d42e11bbccp+0, 0x1.04315e86e7f85p+0, 0x1.04e5f72f654b1p+0,
    0x1.059b0d3158574p+0, 0x1.0650a0e3c1f89p+0, 0x1.0706b29ddf6dep+0, 0x1.07bd42b72a836p+0,
    0x1.0874518759bc8p+0, 0x1.092bdf66607e0p+0, 0x1.09e3ecac6f383p+0, 0x1.0a9c79b1f3919p+0,
    0x1.0b5586cf9890fp+0, 0x1.0c0f145e46c85p+0, 0x1.0cc922b7247f7p+0, 0x1.0d83b23395decp+0,
    0x1.0e3ec32d3d1a2p+0, 0x1.0efa55fdfa9c5p+0, 0x1.0fb66affed31bp+0, 0x1.1073028d7233ep+0,
    0x1.11301d0125b51p+0, 0x1.11edbab5e2ab6p+0, 0x1.12abdc06c31ccp+0, 0x1.136a814f204abp+0,
    0x1.1429aaea92de0p+0, 0x1.14e95934f312ep+0, 0x1.15a98c8a58e51p+0, 0x1.166a45471c3c2p+0,
    0x1.172b83c7d517bp+0, 0x1.17ed48695bbc0p+0, 0x1.18af9388c8deap+0, 0x1.1972658375d2fp+0,
    0x1.1a35beb6fcb75p+0, 0x1.1af99f8138a1cp+0, 0x1.1bbe084045cd4p+0, 0x1.1c82f95281c6bp+0,
    0x1.1d4873168b9aap+0, 0x1.1e0e75eb44027p+0, 0x1.1ed5022fcd91dp+0, 0x1.1f9c18438ce4dp+0,
    0x1.2063b88628cd6p+0, 0x1.212be3578a819p+0, 0x1.21f49917ddc96p+0, 0x1.22bdda27912d1p+0,
    0x1.2387a6e756238p+0, 0x1.2451ffb82140ap+0, 0x1.251ce4fb2a63fp+0, 0x1.25e85711ece75p+0,
    0x1.26b4565e27cddp+0, 0x1.2780e341ddf29p+0, 0x1.284dfe1f56381p+0, 0x1.291ba7591bb70p+0,
    0x1.29e9df51fdee1p+0, 0x1.2ab8a66d10f13p+0, 0x1.2b87fd0dad990p+0, 0x1.2c57e39771b2fp+0,
    0x1.2d285a6e4030bp+0, 0x1.2df961f641589p+0, 0x1.2ecafa93e2f56p+0, 0x1.2f9d24abd886bp+0,
    0x1.306fe0a31b715p+0, 0x1.31432edeeb2fdp+0, 0x1.32170fc4cd831p+0, 0x1.32eb83ba8ea32p+0,
    0x1.33c08b26416ffp+0, 0x1.3496266e3fa2dp+0, 0x1.356c55f929ff1p+0, 0x1.36431a2de883bp+0,
    0x1.371a7373aa9cbp+0, 0x1.37f26231e754ap+0, 0x1.38cae6d05d866p+0, 0x1.39a401b7140efp+0,
    0x1.3a7db34e59ff7p+0, 0x1.3b57fbfec6cf4p+0, 0x1.3c32dc313a8e5p+0, 0x1.3d0e544ede173p+0,
    0x1.3dea64c123422p+0, 0x1.3ec70df1c5175p+0, 0x1.3fa4504ac801cp+0, 0x1.40822c367a024p+0,
    0x1.4160a21f72e2ap+0, 0x1.423fb2709468ap+0, 0x1.431f5d950a897p+0, 0x1.43ffa3f84b9d4p+0,
    0x1.44e086061892dp+0, 0x1.45c2042a7d232p+0, 0x1.46a41ed1d0057p+0, 0x1.4786d668b3237p+0,
    0x1.486a2b5c13cd0p+0, 0x1.494e1e192aed2p+0, 0x1.4a32af0d7d3dep+0, 0x1.4b17dea6db7d7p+0,
    0x1.4bfdad5362a27p+0, 0x1.4ce41b817c114p+0, 0x1.4dcb299fddd0dp+0, 0x1.4eb2d81d8abffp+0,
    0x1.4f9b2769d2ca7p+0, 0x1.508417f4531eep+0, 0x1.516daa2cf6642p+0, 0x1.5257de83f4eefp+0,
    0x1.5342b569d4f82p+0, 0x1.542e2f4f6ad27p+0, 0x1.551a4ca5d920fp+0, 0x1.56070dde910d2p+0,
    0x1.56f4736b527dap+0, 0x1.57e27dbe2c4cfp+0, 0x1.58d12d497c7fdp+0, 0x1.59c0827ff07ccp+0,
    0x1.5ab07dd485429p+0, 0x1.5ba11fba87a03p+0, 0x1.5c9268a5946b7p+0, 0x1.5d84590998b93p+0,
    0x1.5e76f15ad2148p+0, 0x1.5f6a320dceb71p+0, 0x1.605e1b976dc09p+0, 0x1.6152ae6cdf6f4p+0,
    0x1.6247eb03a5585p+0, 0x1.633dd1d1929fdp+0, 0x1.6434634ccc320p+0, 0x1.652b9febc8fb7p+0,
    0x1.6623882552225p+0, 0x1.671c1c70833f6p+0, 0x1.68155d44ca973p+0, 0x1.690f4b19e9538p+0,
    0x1.6a09e667f3bcdp+0, 0x1.6b052fa75173ep+0, 0x1.6c012750bdabfp+0, 0x1.6cfdcddd47645p+0,
    0x1.6dfb23c651a2fp+0, 0x1.6ef9298593ae5p+0, 0x1.6ff7df9519484p+0, 0x1.70f7466f42e87p+0,
    0x1.71f75e8ec5f74p+0, 0x1.72f8286ead08ap+0, 0x1.73f9a48a58174p+0, 0x1.74fbd35d7cbfdp+0,
    0x1.75feb564267c9p+0, 0x1.77024b1ab6e09p+0, 0x1.780694fde5d3fp+0, 0x1.790b938ac1cf6p+0,
    0x1.7a11473eb0187p+0, 0x1.7b17b0976cfdbp+0, 0x1.7c1ed0130c132p+0, 0x1.7d26a62ff86f0p+0,
    0x1.7e2f336cf4e62p+0, 0x1.7f3878491c491p+0, 0x1.80427543e1a12p+0, 0x1.814d2add106d9p+0,
    0x1.82589994cce13p+0, 0x1.8364c1eb941f7p+0, 0x1.8471a4623c7adp+0, 0x1.857f4179f5b21p+0,
    0x1.868d99b4492edp+0, 0x1.879cad931a436p+0, 0x1.88ac7d98a6699p+0, 0x1.89bd0a478580fp+0,
    0x1.8ace5422aa0dbp+0, 0x1.8be05bad61778p+0, 0x1.8cf3216b5448cp+0, 0x1.8e06a5e0866d9p+0,
    0x1.8f1ae99157736p+0, 0x1.902fed0282c8ap+0, 0x1.9145b0b91ffc6p+0, 0x1.925c353aa2fe2p+0,
    0x1.93737b0cdc5e5p+0, 0x1.948b82b5f98e5p+0, 0x1.95a44cbc8520fp+0, 0x1.96bdd9a7670b3p+0,
    0x1.97d829fde4e50p+0, 0x1.98f33e47a22a2p+0, 0x1.9a0f170ca07bap+0, 0x1.9b2bb4d53fe0dp+0,
    0x1.9c49182a3f090p+0, 0x1.9d674194bb8d5p+0, 0x1.9e86319e32323p+0, 0x1.9fa5e8d07f29ep+0,
    0x1.a0c667b5de565p+0, 0x1.a1e7aed8eb8bbp+0, 0x1.a309bec4a2d33p+0, 0x1.a42c980460ad8p+0,
    0x1.a5503b23e255dp+0, 0x1.a674a8af46052p+0, 0x1.a799e1330b358p+0, 0x1.a8bfe53c12e59p+0,
    0x1.a9e6b5579fdbfp+0, 0x1.ab0e521356ebap+0, 0x1.ac36bbfd3f37ap+0, 0x1.ad5ff3a3c2774p+0,
    0x1.ae89f995ad3adp+0, 0x1.afb4ce622f2ffp+0, 0x1.b0e07298db666p+0, 0x1.b20ce6c9a8952p+0,
    0x1.b33a2b84f15fbp+0, 0x1.b468415b749b1p+0, 0x1.b59728de5593ap+0, 0x1.b6c6e29f1c52ap+0,
    0x1.b7f76f2fb5e47p+0, 0x1.b928cf22749e4p+0, 0x1.ba5b030a1064ap+0, 0x1.bb8e0b79a6f1fp+0,
    0x1.bcc1e904bc1d2p+0, 0x1.bdf69c3f3a207p+0, 0x1.bf2c25bd71e09p+0, 0x1.c06286141b33dp+0,
    0x1.c199bdd85529cp+0, 0x1.c2d1cd9fa652cp+0, 0x1.c40ab5fffd07ap+0, 0x1.c544778fafb22p+0,
    0x1.c67f12e57d14bp+0, 0x1.c7ba88988c933p+0, 0x1.c8f6d9406e7b5p+0, 0x1.ca3405751c4dbp+0,
    0x1.cb720dcef9069p+0, 0x1.ccb0f2e6d1675p+0, 0x1.cdf0b555dc3fap+0, 0x1.cf3155b5bab74p+0,
    0x1.d072d4a07897cp+0, 0x1.d1b532b08c968p+0, 0x1.d2f87080d89f2p+0, 0x1.d43c8eacaa1d6p+0,
    0x1.d5818dcfba487p+0, 0x1.d6c76e862e6d3p+0, 0x1.d80e316c98398p+0, 0x1.d955d71ff6075p+0,
    0x1.da9e603db3285p+0, 0x1.dbe7cd63a8315p+0, 0x1.dd321f301b460p+0, 0x1.de7d5641c0658p+0,
    0x1.dfc97337b9b5fp+0, 0x1.e11676b197d17p+0, 0x1.e264614f5a129p+0, 0x1.e3b333b16ee12p+0,
    0x1.e502ee78b3ff6p+0, 0x1.e653924676d76p+0, 0x1.e7a51fbc74c83p+0, 0x1.e8f7977cdb740p+0,
    0x1.ea4afa2a490dap+0, 0x1.eb9f4867cca6ep+0, 0x1.ecf482d8e67f1p+0, 0x1.ee4aaa2188510p+0,
    0x1.efa1bee615a27p+0, 0x1.f0f9c1cb6412ap+0, 0x1.f252b376bba97p+0, 0x1.f3ac948dd7274p+0,
    0x1.f50765b6e4540p+0, 0x1.f6632798844f8p+0, 0x1.f7bfdad9cbe14p+0, 0x1.f91d802243c89p+0,
    0x1.fa7c1819e90d8p+0, 0x1.fbdba3692d514p+0, 0x1.fd3c22b8f71f1p+0, 0x1.fe9d96b2a23d9p+0,
};
}  // namespace detail

// exp(x) for x <= 0 (what friction needs: exp(-2|z|), exp(-u^2)). Relative error <= 5e-16
// (tested); returns 0 below -700, where exp < 1e-304 is nothing next to the terms it is added to.
// Precondition: x <= 0, not NaN.
[[gnu::always_inline]] inline double exp_nonpositive(double x) {
  if (x < -700.0) return 0.0;
  // x = (256 m + j) ln2/256 + r with |r| <= ln2/512: a short polynomial for e^r, a table for
  // 2^(j/256), the exponent field for 2^m. ln2/256 is split so that k * kLn2ByNHi is exact
  // (|k| < 2^21). The table makes the polynomial short: this is on the plant's critical path.
  constexpr double kNByLn2 = 369.3299304675746;
  constexpr double kLn2ByNHi = 0x1.62e42fee00000p-9;
  constexpr double kLn2ByNLo = 0x1.a39ef35793c76p-41;
  const double kd = detail::round_to_int(x * kNByLn2);
  const double r = (x - kd * kLn2ByNHi) - kd * kLn2ByNLo;
  const auto k = static_cast<std::int32_t>(kd);
  // Taylor to r^5 (truncation < 2e-20), Estrin's scheme to keep the dependency chain short.
  const double r2 = r * r;
  const double p =
      (1.0 + r) + r2 * ((0.5 + r * 1.6666666666666666667e-1) +
                        r2 * (4.1666666666666666667e-2 + r * 8.3333333333333333333e-3));
  const auto m = static_cast<std::int64_t>(k >> 8);  // floor(k / 256); k <= 0
  const double scale = std::bit_cast<double>(static_cast<std::uint64_t>(m + 1023) << 52U);
  return detail::kExp2Table[static_cast<std::uint32_t>(k) & 255U] * scale * p;
}

// tanh(x). |error| <= 4e-16 absolute (tested). Beyond |x| = 19.5, tanh rounds to +-1 in double.
inline double tanh(double x) {
  const double ax = std::fabs(x);
  if (ax > 19.5) return std::copysign(1.0, x);
  const double e = exp_nonpositive(-2.0 * ax);
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

}  // namespace tjc::sim::fast_math
