// Sensor and drive models: determinism, statistics of the noise, quantisation, saturation,
// wrap-around, delay, and parameter validation.

#include "sim_hal/sensor_models.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace tjc::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

bool names(const ParamErrors& errors, const std::string& field) {
  return errors.size() == 1 && errors[0].field == field && !errors[0].allowed.empty();
}

// ------------------------------------------------------------------------------------ Rng

// xoshiro256** seeded through splitmix64, computed independently (Python, arbitrary-precision
// integers): the generator is the published algorithm, bit for bit.
TEST(Rng, MatchesTheReferenceAlgorithm) {
  Rng zero(0);
  EXPECT_EQ(zero.next_u64(), 0x99ec5f36cb75f2b4ULL);
  EXPECT_EQ(zero.next_u64(), 0xbf6e1f784956452aULL);
  EXPECT_EQ(zero.next_u64(), 0x1a5f849d4933e6e0ULL);
  EXPECT_EQ(zero.next_u64(), 0x6aa594f1262d2d2cULL);
  Rng answer(42);
  EXPECT_EQ(answer.next_u64(), 0x15780b2e0c2ec716ULL);
  EXPECT_EQ(answer.next_u64(), 0x6104d9866d113a7eULL);
}

// The Gaussians are made from those bits with IEEE basic operations only, so these values are
// what every conforming platform must produce (a regression pin: GCC 12, Clang 14 and Clang with
// -march=native FMA contraction all agree).
TEST(Rng, GaussianIsBitReproducible) {
  Rng r(42);
  EXPECT_EQ(r.gaussian(), -0x1.73d2feb0fb377p-1);
  EXPECT_EQ(r.gaussian(), -0x1.b088028693f9cp-3);
  EXPECT_EQ(r.gaussian(), 0x1.c5e21f7812a4cp-3);
  EXPECT_EQ(r.gaussian(), 0x1.0ba8bb0c5fa51p-1);
}

TEST(Rng, SameSeedSameStreamDifferentSeedDifferent) {
  Rng a(7);
  Rng b(7);
  Rng c(8);
  int differing = 0;
  for (int i = 0; i < 1000; ++i) {
    const double x = a.gaussian();
    EXPECT_EQ(x, b.gaussian());
    differing += x != c.gaussian() ? 1 : 0;
    EXPECT_EQ(a.uniform(), b.uniform());
  }
  EXPECT_EQ(differing, 1000);
}

TEST(Rng, UniformStatistics) {
  Rng r(1);
  constexpr int kN = 200000;
  double sum = 0.0;
  double sum2 = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / kN;
  const double var = sum2 / kN - mean * mean;
  // mean: sigma = sqrt(1/12 / N) = 6.5e-4; 5 sigma. variance of U: Var(U^2)... ~ 1/180 / N.
  EXPECT_NEAR(mean, 0.5, 5.0 * std::sqrt(1.0 / 12.0 / kN));
  EXPECT_NEAR(var, 1.0 / 12.0, 5.0 * std::sqrt(1.0 / 180.0 / kN));
}

// Mean, standard deviation and tail mass of N samples within 5 standard errors of the normal
// distribution's (SE of the mean 1/sqrt(N), of the std 1/sqrt(2N), of a tail fraction
// sqrt(p (1 - p) / N)).
TEST(Rng, GaussianStatistics) {
  Rng r(2024);
  constexpr int kN = 400000;
  double sum = 0.0;
  double sum2 = 0.0;
  int beyond_two = 0;
  for (int i = 0; i < kN; ++i) {
    const double g = r.gaussian();
    sum += g;
    sum2 += g * g;
    beyond_two += std::fabs(g) > 2.0 ? 1 : 0;
  }
  const double mean = sum / kN;
  const double sd = std::sqrt(sum2 / kN - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(kN));
  EXPECT_NEAR(sd, 1.0, 5.0 / std::sqrt(2.0 * kN));
  const double p2 = 0.04550026389635842;  // P(|Z| > 2)
  EXPECT_NEAR(static_cast<double>(beyond_two) / kN, p2, 5.0 * std::sqrt(p2 * (1.0 - p2) / kN));
}

TEST(Rng, LogPositiveAccurate) {
  double worst = 0.0;
  for (double x = 1e-300; x < 1e300; x *= 1.0137) {
    worst = std::fmax(worst, std::fabs(detail::log_positive(x) - std::log(x)) /
                                 std::fmax(1.0, std::fabs(std::log(x))));
  }
  for (int i = 1; i < 100000; ++i) {
    const double x = i / 100000.0;  // the polar method's range
    worst = std::fmax(worst, std::fabs(detail::log_positive(x) - std::log(x)) /
                                 std::fmax(1e-300, std::fabs(std::log(x))));
  }
  EXPECT_LT(worst, 4e-16);
  EXPECT_EQ(detail::log_positive(1.0), 0.0);
}

// ---------------------------------------------------------------------------- motor encoder

TEST(MotorEncoder, CountsFloorOfTheAngle) {
  const MotorEncoderModel enc({16384});
  EXPECT_EQ(enc.counts(0.0), 0);
  EXPECT_EQ(enc.counts(kTwoPi), 16384);
  EXPECT_EQ(enc.counts(-1e-9), -1);
  EXPECT_EQ(enc.counts(kTwoPi / 16384 * 10.5), 10);
  EXPECT_EQ(enc.counts(-kTwoPi * 3.0), -3 * 16384);
  EXPECT_EQ(enc.counts(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_NEAR(enc.counts_to_rad(16384.0), kTwoPi, 1e-15);
}

TEST(MotorEncoder, WrapsLikeA32BitCounterAndDifferencesAcrossTheWrap) {
  const MotorEncoderModel enc({16384});
  const double rad_per_count = kTwoPi / 16384;
  // 2^31 counts is 131072 revolutions: the counter wraps to negative there.
  const double wrap_angle = 2147483648.0 * rad_per_count;
  const std::int32_t before = enc.counts(wrap_angle - 100.5 * rad_per_count);
  const std::int32_t after = enc.counts(wrap_angle + 200.5 * rad_per_count);
  EXPECT_EQ(before, 2147483547);  // 2^31 - 101
  EXPECT_EQ(after, -2147483448);  // 2^31 + 200 - 2^32
  EXPECT_EQ(MotorEncoderModel::difference(after, before), 301);
  EXPECT_EQ(MotorEncoderModel::difference(before, after), -301);
  // Far out (1e12 rad, 4e15 counts, many wraps): still differences correctly...
  const double far = 1e12;
  const std::int32_t a = enc.counts(far);
  const std::int32_t b = enc.counts(far + 1000.0 * rad_per_count);
  EXPECT_NEAR(MotorEncoderModel::difference(b, a), 1000, 1);  // ulp(1e12) is 0.3 counts
  // ...and beyond the int64 range of counts the conversion stays defined (UBSan checks this).
  EXPECT_EQ(enc.counts(1e300), enc.counts(1e300));
  static_cast<void>(enc.counts(-1e300));
}

TEST(MotorEncoder, Validation) {
  EXPECT_TRUE(validate(MotorEncoderParams{}).empty());
  EXPECT_TRUE(names(validate(MotorEncoderParams{0}), "counts_per_rev"));
  EXPECT_TRUE(names(validate(MotorEncoderParams{-4096}), "counts_per_rev"));
}

// ----------------------------------------------------------------------------- link encoder

TEST(LinkEncoder, AbsoluteSingleTurnCode) {
  const LinkEncoderModel enc({19});
  const std::uint32_t n = 1U << 19U;
  EXPECT_EQ(enc.code_count(), n);
  EXPECT_EQ(enc.code(0.0), 0U);
  EXPECT_EQ(enc.code(std::numbers::pi), n / 2);
  EXPECT_EQ(enc.code(-1e-12), n - 1);  // just below zero wraps to the top code
  EXPECT_EQ(enc.code(kTwoPi), 0U);     // a full turn reads 0 again
  EXPECT_EQ(enc.code(-kTwoPi * 5 + 1.0), enc.code(1.0));
  EXPECT_EQ(enc.code(std::numeric_limits<double>::infinity()), 0U);
  for (double x = -20.0; x < 20.0; x += 0.01237) {
    const std::uint32_t c = enc.code(x);
    ASSERT_LT(c, n);
    double wrapped = std::fmod(x, kTwoPi);
    if (wrapped < 0.0) wrapped += kTwoPi;
    const double back = enc.code_to_rad(c);
    EXPECT_GE(wrapped - back, -1e-12) << x;  // floor: the code is at or below the angle
    EXPECT_LT(wrapped - back, kTwoPi / n + 1e-12) << x;
  }
  EXPECT_NEAR(enc.code_to_rad_signed(n - 1), -kTwoPi / n, 1e-15);
  EXPECT_NEAR(enc.code_to_rad_signed(n / 2), -std::numbers::pi, 1e-15);
  EXPECT_NEAR(enc.code_to_rad_signed(n / 2 - 1), std::numbers::pi - kTwoPi / n, 1e-15);
}

TEST(LinkEncoder, Validation) {
  EXPECT_TRUE(validate(LinkEncoderParams{}).empty());
  EXPECT_TRUE(names(validate(LinkEncoderParams{0}), "bits"));
  EXPECT_TRUE(names(validate(LinkEncoderParams{32}), "bits"));
}

// ----------------------------------------------------------------------------- torque sensor

TEST(TorqueSensor, QuantisesRoundsAndSaturates) {
  const TorqueSensorModel sensor({50.0, 16, 0.0, 0.0, 0.0}, 1);
  const double lsb = 50.0 / 32768.0;
  EXPECT_EQ(sensor.lsb_nm(), lsb);
  EXPECT_EQ(sensor.quantise(0.0), 0);
  EXPECT_EQ(sensor.quantise(0.49 * lsb), 0);
  EXPECT_EQ(sensor.quantise(0.51 * lsb), 1);
  EXPECT_EQ(sensor.quantise(-1.5 * lsb), -2);  // round half away from zero
  EXPECT_EQ(sensor.quantise(12.3), static_cast<std::int32_t>(std::round(12.3 / lsb)));
  EXPECT_EQ(sensor.quantise(49.999), 32767);  // near full scale
  EXPECT_EQ(sensor.quantise(60.0), 32767);    // saturates at the top code
  EXPECT_EQ(sensor.quantise(-60.0), -32768);  // and at the bottom one
  EXPECT_EQ(sensor.quantise(1e300), 32767);
  EXPECT_EQ(sensor.quantise(std::numeric_limits<double>::quiet_NaN()), 0);
  EXPECT_EQ(sensor.max_code(), 32767);
  EXPECT_EQ(sensor.min_code(), -32768);
  EXPECT_NEAR(sensor.code_to_nm(sensor.quantise(12.3)), 12.3, lsb / 2);
}

TEST(TorqueSensor, GainErrorAndOffsetWithoutNoise) {
  TorqueSensorModel sensor({50.0, 16, 0.0, 0.2, 0.01}, 1);
  const double tau = 7.0;
  const auto expected = static_cast<std::int32_t>(std::round((tau * 1.01 + 0.2) / (50.0 / 32768)));
  EXPECT_EQ(sensor.sample(tau), expected);
}

// Noise statistics: mean and standard deviation of many readings of a constant torque within 5
// standard errors. The reading's variance is noise^2 + lsb^2 / 12 (quantisation, dithered by the
// noise since noise >> lsb).
TEST(TorqueSensor, NoiseStatistics) {
  const TorqueSensorParams params;  // 0.05 Nm noise, 16 bit over 50 Nm
  TorqueSensorModel sensor(params, 99);
  constexpr int kN = 200000;
  const double tau = 1.234;
  double sum = 0.0;
  double sum2 = 0.0;
  for (int i = 0; i < kN; ++i) {
    const double x = sensor.code_to_nm(sensor.sample(tau));
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kN;
  const double sd = std::sqrt(sum2 / kN - mean * mean);
  const double lsb = sensor.lsb_nm();
  const double sigma = std::sqrt(params.noise_std_nm * params.noise_std_nm + lsb * lsb / 12.0);
  EXPECT_NEAR(mean, tau, 5.0 * sigma / std::sqrt(kN));
  EXPECT_NEAR(sd, sigma, 5.0 * sigma / std::sqrt(2.0 * kN));
}

TEST(TorqueSensor, DeterministicPerSeed) {
  TorqueSensorModel a(TorqueSensorParams{}, 5);
  TorqueSensorModel b(TorqueSensorParams{}, 5);
  TorqueSensorModel c(TorqueSensorParams{}, 6);
  int differing = 0;
  for (int i = 0; i < 1000; ++i) {
    const std::int32_t x = a.sample(3.0);
    EXPECT_EQ(x, b.sample(3.0));
    differing += x != c.sample(3.0) ? 1 : 0;
  }
  EXPECT_GT(differing, 900);  // 0.05 Nm noise over a 1.5 mNm LSB: equal codes are rare
  // Pinned codes (see Rng.GaussianIsBitReproducible): seed 1234, 1 Nm.
  TorqueSensorModel pinned(TorqueSensorParams{}, 1234);
  EXPECT_EQ(pinned.sample(1.0), 668);
  EXPECT_EQ(pinned.sample(1.0), 680);
  EXPECT_EQ(pinned.sample(1.0), 648);
}

TEST(TorqueSensor, Validation) {
  EXPECT_TRUE(validate(TorqueSensorParams{}).empty());
  TorqueSensorParams p;
  p.range_nm = 0.0;
  EXPECT_TRUE(names(validate(p), "range_nm"));
  p = {};
  p.bits = 1;
  EXPECT_TRUE(names(validate(p), "bits"));
  p = {};
  p.noise_std_nm = -0.1;
  EXPECT_TRUE(names(validate(p), "noise_std_nm"));
  p = {};
  p.offset_nm = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(names(validate(p), "offset_nm"));
  p = {};
  p.gain_error = -1.0;
  EXPECT_TRUE(names(validate(p), "gain_error"));
}

// -------------------------------------------------------------------------------------- drive

TEST(Drive, DelaysByTheConfiguredTicks) {
  for (const int delay : {0, 1, 3, DriveModel::kMaxDelayTicks}) {
    DriveModel drive({0.3, delay});
    std::vector<double> out;
    for (int k = 0; k < 40; ++k) out.push_back(drive.update(0.001 * (k + 1)));
    for (int k = 0; k < 40; ++k) {
      const double expected = k >= delay ? 0.001 * (k - delay + 1) : 0.0;  // starts filled with 0
      EXPECT_DOUBLE_EQ(out[static_cast<std::size_t>(k)], expected) << delay << " " << k;
    }
  }
}

TEST(Drive, SaturatesAndSaysSo) {
  DriveModel drive({0.3, 0});
  EXPECT_EQ(drive.update(0.5), 0.3);
  EXPECT_TRUE(drive.saturated());
  EXPECT_EQ(drive.update(-2.0), -0.3);
  EXPECT_TRUE(drive.saturated());
  EXPECT_EQ(drive.update(0.1), 0.1);
  EXPECT_FALSE(drive.saturated());
  EXPECT_EQ(drive.update(std::numeric_limits<double>::quiet_NaN()), 0.0);
  EXPECT_EQ(drive.update(std::numeric_limits<double>::infinity()), 0.3);
  // With a delay the saturated value is what comes out later.
  DriveModel delayed({0.3, 2});
  delayed.update(1.0);
  delayed.update(0.0);
  EXPECT_EQ(delayed.update(0.0), 0.3);
}

TEST(Drive, Validation) {
  EXPECT_TRUE(validate(DriveParams{}).empty());
  EXPECT_TRUE(names(validate(DriveParams{0.0, 1}), "max_torque_nm"));
  EXPECT_TRUE(names(validate(DriveParams{0.3, -1}), "delay_ticks"));
  EXPECT_TRUE(names(validate(DriveParams{0.3, DriveModel::kMaxDelayTicks + 1}), "delay_ticks"));
}

}  // namespace
}  // namespace tjc::sim
