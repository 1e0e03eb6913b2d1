// The friction model: its values, its fast approximation's error bound, its slope, and the implicit
// (backward) friction solve the fast plant relies on.

#include "sim_hal/friction_model.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace tjc::sim {
namespace {

// (coulomb + stribeck exp(-(v/v_s)^2)) tanh(v/v_smooth) + viscous v with the defaults, evaluated
// with 40-digit decimal arithmetic (independently of libm).
TEST(FrictionModel, ReferenceValuesWithDefaults) {
  const FrictionParams p;
  EXPECT_EQ(friction_torque_nm(p, 0.0), 0.0);
  EXPECT_NEAR(friction_torque_nm(p, 0.001), 0.00012000384258123546, 1e-17);
  EXPECT_NEAR(friction_torque_nm(p, 0.05), 0.004555408958799746, 1e-17);
  EXPECT_NEAR(friction_torque_nm(p, -0.05), -0.004555408958799746, 1e-17);
  EXPECT_NEAR(friction_torque_nm(p, 0.5), 0.004745758862820632, 1e-17);
  EXPECT_NEAR(friction_torque_nm(p, 2.0), 0.00404000022507035, 1e-17);
  EXPECT_NEAR(friction_torque_nm(p, 10.0), 0.0042, 1e-17);  // Coulomb + viscous only
}

TEST(FrictionModel, OpposesMotionAndIsOdd) {
  const FrictionParams p;
  const FastFriction fast(p);
  for (double v = 1e-6; v < 100.0; v *= 1.7) {
    EXPECT_GT(friction_torque_nm(p, v), 0.0) << v;
    EXPECT_EQ(friction_torque_nm(p, -v), -friction_torque_nm(p, v)) << v;
    EXPECT_GT(fast.torque_nm(v), 0.0) << v;
    EXPECT_EQ(fast.torque_nm(-v), -fast.torque_nm(v)) << v;
  }
  // Breakaway: the Stribeck peak exceeds the sliding level.
  EXPECT_GT(friction_torque_nm(p, 0.15), friction_torque_nm(p, 3.0));
}

std::vector<FrictionParams> parameter_sets() {
  FrictionParams no_stribeck;
  no_stribeck.stribeck_nm = 0.0;
  FrictionParams sharp;  // Stribeck band narrower than the tanh band
  sharp.smoothing_velocity_rad_s = 0.5;
  sharp.stribeck_velocity_rad_s = 0.05;
  FrictionParams strong;
  strong.coulomb_nm = 0.05;
  strong.stribeck_nm = 0.03;
  strong.viscous_nm_s_per_rad = 1e-3;
  strong.smoothing_velocity_rad_s = 0.002;
  return {FrictionParams{}, no_stribeck, sharp, strong};
}

// The approximation error bound stated in friction_model.hpp.
TEST(FrictionModel, FastApproximationWithinBound) {
  for (const FrictionParams& p : parameter_sets()) {
    const FastFriction fast(p);
    const double scale = p.coulomb_nm + p.stribeck_nm;
    double worst = 0.0;
    const auto check = [&](double v) {
      const double err = std::fabs(fast.torque_nm(v) - friction_torque_nm(p, v));
      const double bound = 1e-15 * scale + 4e-16 * std::fabs(p.viscous_nm_s_per_rad * v);
      worst = std::fmax(worst, err / bound);
    };
    for (int i = -200000; i <= 200000; ++i) check(i * 1e-6);  // the band, finely
    for (int i = -100000; i <= 100000; ++i) check(i * 1e-3);  // +-100 rad/s
    EXPECT_LE(worst, 1.0) << "coulomb " << p.coulomb_nm << " v_smooth "
                          << p.smoothing_velocity_rad_s;
  }
}

TEST(FrictionModel, SlopeMatchesFiniteDifference) {
  for (const FrictionParams& p : parameter_sets()) {
    const FastFriction fast(p);
    for (double v = -4.0; v <= 4.0; v += 0.0137) {
      const double dv = 1e-6 * p.smoothing_velocity_rad_s;
      // nonlinear part only: subtract the viscous term from the reference
      const auto nonlinear = [&](double x) {
        return friction_torque_nm(p, x) - p.viscous_nm_s_per_rad * x;
      };
      const double fd = (nonlinear(v + dv) - nonlinear(v - dv)) / (2.0 * dv);
      const FastFriction::Sample s = fast.nonlinear(v);
      const double peak_slope = (p.coulomb_nm + p.stribeck_nm) / p.smoothing_velocity_rad_s;
      EXPECT_NEAR(s.slope_nm_s_per_rad, fd, 1e-6 * peak_slope) << v;
      EXPECT_NEAR(s.torque_nm, nonlinear(v), 1e-15 * (p.coulomb_nm + p.stribeck_nm)) << v;
    }
  }
}

TEST(FrictionModel, ConstantBeyondTheConstantVelocity) {
  for (const FrictionParams& p : parameter_sets()) {
    const FastFriction fast(p);
    const double vc = fast.constant_velocity_rad_s();
    for (const double v : {vc, 1.5 * vc, 10.0 * vc, 1e4}) {
      EXPECT_EQ(fast.nonlinear_torque_nm(v), p.coulomb_nm) << v;
      EXPECT_EQ(fast.nonlinear_torque_nm(-v), -p.coulomb_nm) << v;
      // and the reference agrees to far below anything physical
      EXPECT_NEAR(friction_torque_nm(p, v) - p.viscous_nm_s_per_rad * v, p.coulomb_nm,
                  1e-17 + 2.3e-16 * (p.coulomb_nm + 2.0 * p.viscous_nm_s_per_rad * v));
    }
  }
}

// Reference root of v + beta tau(v) = target by bisection on the libm model.
double bisect(const FrictionParams& p, double target, double beta) {
  const auto g = [&](double v) {
    return v + beta * (friction_torque_nm(p, v) - p.viscous_nm_s_per_rad * v) - target;
  };
  const double reach = beta * (p.coulomb_nm + p.stribeck_nm);
  double lo = target - reach;
  double hi = target + reach;
  for (int i = 0; i < 200 && hi - lo > 0.0; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    (g(mid) > 0.0 ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

TEST(FrictionModel, ImplicitSolveMatchesBisectionForAnyStepSize) {
  for (const FrictionParams& p : parameter_sets()) {
    const FastFriction fast(p);
    // The root is unique while v + beta tau(v) is increasing, i.e. while beta < 1 / max(-tau'):
    // the Stribeck branch has a negative slope. (The plant's beta with 10 substeps is 8.8.)
    double steepest_fall = 0.0;
    for (double v = 0.0; v < 5.0; v += 1e-4) {
      steepest_fall = std::fmax(steepest_fall, -fast.nonlinear(v).slope_nm_s_per_rad);
    }
    // beta = h gamma / Jm from 0.01 ms to 10 ms substeps: h * slope / Jm from 0.4 to 400.
    for (const double beta : {0.88, 8.8, 88.0, 880.0}) {
      if (beta * steepest_fall >= 0.9) continue;
      FastFriction::WarmStart warm;
      for (double target = -3.0; target <= 3.0; target += 0.00731) {
        const double v = fast.solve_implicit(target, beta, warm);
        const double expected = bisect(p, target, beta);
        // Solution accuracy limited by the model's own rounding: |d v| ~ beta * 1e-15 * F.
        const double tol = 1e-13 * (p.smoothing_velocity_rad_s + std::fabs(target)) +
                           4.0 * beta * 1e-15 * (p.coulomb_nm + p.stribeck_nm);
        ASSERT_NEAR(v, expected, tol) << "target " << target << " beta " << beta;
        // The warm start must not change the answer.
        EXPECT_NEAR(fast.solve_implicit(target, beta), v, tol);
      }
    }
  }
}

}  // namespace
}  // namespace tjc::sim
