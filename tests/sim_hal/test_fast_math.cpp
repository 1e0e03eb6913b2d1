// The error bounds fast_math.hpp promises, measured against libm on dense and random arguments.

#include "sim_hal/fast_math.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

namespace tjc::sim::fast_math {
namespace {

// Deterministic argument generator (no dependency on the code under test).
class Lcg {
 public:
  double next_unit() {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state_ >> 11U) * (1.0 / 9007199254740992.0);
  }

 private:
  std::uint64_t state_ = 0x2545F4914F6CDD1DULL;
};

TEST(FastMath, SinAndSincosWithinBoundOverTheFastRange) {
  double worst = 0.0;
  const auto check = [&](double x) {
    const SinCos sc = sincos(x);
    worst = std::fmax(worst, std::fabs(sin(x) - std::sin(x)));
    worst = std::fmax(worst, std::fabs(sc.sin - std::sin(x)));
    worst = std::fmax(worst, std::fabs(sc.cos - std::cos(x)));
  };
  for (int i = -200000; i <= 200000; ++i) check(i * 1e-4);  // dense on [-20, 20]
  Lcg lcg;
  for (int i = 0; i < 200000; ++i) check((2.0 * lcg.next_unit() - 1.0) * kSinFastRangeRad);
  for (int k = -64; k <= 64; ++k) {  // quadrant boundaries, where the reduction switches branch
    const double x = k * std::numbers::pi / 4.0;
    check(std::nextafter(x, -1e9));
    check(x);
    check(std::nextafter(x, 1e9));
  }
  EXPECT_LE(worst, 4e-16);
}

TEST(FastMath, SinFallsBackToLibmOutsideTheFastRange) {
  for (const double x : {1.5e5, -3.0e7, 1e300}) EXPECT_EQ(sin(x), std::sin(x)) << x;
  EXPECT_TRUE(std::isnan(sin(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_EQ(sin(0.0), 0.0);
}

TEST(FastMath, ExpNonpositiveRelativeErrorWithinBound) {
  double worst = 0.0;
  const auto check = [&](double x) {
    const double exact = std::exp(x);
    worst = std::fmax(worst, std::fabs(exp_nonpositive(x) - exact) / exact);
  };
  for (int i = 0; i <= 1000000; ++i) check(-700.0 * i / 1e6);
  for (int i = 0; i <= 100000; ++i) check(-1.0 * i / 1e5);  // where friction uses it most
  Lcg lcg;
  for (int i = 0; i < 200000; ++i) check(-40.0 * lcg.next_unit());
  EXPECT_LE(worst, 5e-16);
  EXPECT_EQ(exp_nonpositive(0.0), 1.0);
  EXPECT_EQ(exp_nonpositive(-800.0), 0.0);
}

TEST(FastMath, TanhAbsoluteErrorWithinBound) {
  double worst = 0.0;
  for (int i = -300000; i <= 300000; ++i) {
    const double x = i * 1e-4;
    worst = std::fmax(worst, std::fabs(tanh(x) - std::tanh(x)));
  }
  EXPECT_LE(worst, 4e-16);
  EXPECT_EQ(tanh(25.0), 1.0);
  EXPECT_EQ(tanh(-25.0), -1.0);
}

TEST(FastMath, SinRemainderTrackerFollowsSinMinusIdentity) {
  // A random walk like the link angle's, with small steps (no re-anchoring), large jumps (forced
  // re-anchoring) and a long drift to large angles (rounding of x itself grows with |x|).
  constexpr double kGain = -51.7;
  SinRemainderTracker tracker(kGain);
  Lcg lcg;
  double x = 0.3;
  double worst = 0.0;
  for (int i = 0; i < 2000000; ++i) {
    const double step = i % 1000 == 0 ? 0.5 : 0.004;
    x += (2.0 * lcg.next_unit() - 1.0) * step + 2e-5;
    const double exact = kGain * (std::sin(x) - x);
    worst =
        std::fmax(worst, std::fabs(tracker(x) - exact) / (std::fabs(kGain) * (1.0 + std::fabs(x))));
  }
  EXPECT_GT(std::fabs(x), 10.0);  // the walk did reach large angles
  EXPECT_LE(worst, 1e-15);
}

}  // namespace
}  // namespace tjc::sim::fast_math
