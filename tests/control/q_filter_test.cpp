// The binomial Q filter as an exact-ZOH cascade (cascade_design.hpp, cascade_filter.hpp). The
// references are independent of the cascade code: the continuous step response integrated in
// controllable canonical form (test_support.hpp), Q31's closed form, and the frequency response of
// a sampled-and-held sinusoid through H(s) summed over all aliases.
#include <cmath>
#include <complex>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "control/cascade_design.hpp"
#include "control/cascade_filter.hpp"
#include "test_support.hpp"

namespace tjc::control {
namespace {

using test::binomial_q_at;
using test::kPiRef;

struct Shape {
  int order;
  int numerator_order;
};
// Every shape has relative degree >= 2, as the DOB requires.
const Shape kShapes[] = {{2, 0}, {3, 1}, {4, 1}, {4, 2}, {5, 2}, {6, 3}};
const double kTimeConstants[] = {1e-3, 2e-3, 3e-3, 10e-3};
const double kPeriods[] = {0.5e-3, 1e-3, 2e-3};

CascadeDesign design_for(Shape s, double tau, double period) {
  return design_cascade(binomial_q_numerator({s.order, s.numerator_order}), s.order, tau, period);
}

double abs_coefficient_sum(const CascadeDesign& d) {
  double sum = 0.0;
  for (int i = 0; i < d.order; ++i) sum += std::fabs(d.output[static_cast<std::size_t>(i)]);
  return sum;
}

// How far the designed weights can be from the exact ones through double rounding. The design
// matches Markov parameters by forward substitution, dividing the residual for weight k by b^k
// (b = 1 - e^-T/fc), so the rounding of the residuals is amplified like b^-N when b is small; for
// large b a fixed number of roundings remains. Scanned over Q20..Q64 and T/fc = 0.02..4, the DC
// error stays below 2^-53 (128 + 32 b^-N) (worst cases: 4.2e3 2^-53 at b^-N = 172, 98 2^-53 at
// b^-N = 1.2); the bound is twice that envelope. The filter's gain at any frequency moves by at
// most the sum of the weight errors (each section's gain is <= 1), so the same bound serves there.
double design_rounding_bound(const CascadeDesign& d) {
  const double eps = std::ldexp(1.0, -53);
  return eps * (256.0 + 64.0 * std::pow(d.section_gain, -d.order));
}

TEST(QShape, ValidationRejectsRelativeDegreeBelowTwoAndBadOrders) {
  EXPECT_FALSE(validate_q_shape({3, 1}));  // the paper's Q31
  for (int n = 2; n <= 6; ++n) {
    for (int m = 0; m <= n - 2; ++m) EXPECT_FALSE(validate_q_shape({n, m})) << n << "," << m;
    for (int m = n - 1; m <= n + 1; ++m) {
      const ConfigError e = validate_q_shape({n, m});
      ASSERT_TRUE(e) << n << "," << m;  // relative degree <= 1: Q/Pn would be improper
      EXPECT_STREQ(e.field, "dob.q_numerator_order");
      EXPECT_EQ(e.value, m);
    }
    const ConfigError negative = validate_q_shape({n, -1});
    ASSERT_TRUE(negative);
    EXPECT_STREQ(negative.field, "dob.q_numerator_order");
  }
  for (int n : {-1, 0, 1, 7, 100}) {
    const ConfigError e = validate_q_shape({n, 0});
    ASSERT_TRUE(e) << n;
    EXPECT_STREQ(e.field, "dob.q_order");
    EXPECT_EQ(e.value, n);
  }
}

TEST(QShape, NumeratorIsTheBinomialHead) {
  const PolynomialInP q31 = binomial_q_numerator({3, 1});
  EXPECT_EQ(q31.degree, 1);
  EXPECT_EQ(q31.coeff[0], 1.0);
  EXPECT_EQ(q31.coeff[1], 3.0);  // (3 fc s + 1), paper Eq. 7
  const PolynomialInP q52 = binomial_q_numerator({5, 2});
  EXPECT_EQ(q52.degree, 2);
  EXPECT_EQ(q52.coeff[0], 1.0);
  EXPECT_EQ(q52.coeff[1], 5.0);
  EXPECT_EQ(q52.coeff[2], 10.0);
}

TEST(QShape, ContinuousResponseMatchesComplexArithmetic) {
  for (const Shape s : kShapes) {
    const PolynomialInP num = binomial_q_numerator({s.order, s.numerator_order});
    for (double w : {0.0, 10.0, 333.0, 1000.0, 5e4}) {
      double re = 0.0, im = 0.0;
      continuous_response(num, s.order, 3e-3, w, &re, &im);
      const std::complex<double> ref = binomial_q_at(s.order, s.numerator_order, 3e-3, w);
      // A handful of roundings of O(1) numbers: 1e-13 relative to the magnitude.
      EXPECT_NEAR(re, ref.real(), 1e-13 * (1.0 + std::abs(ref))) << s.order << s.numerator_order;
      EXPECT_NEAR(im, ref.imag(), 1e-13 * (1.0 + std::abs(ref))) << s.order << s.numerator_order;
    }
  }
}

TEST(QFilter, DcGainIsExactlyOneForEveryShape) {
  for (const Shape s : kShapes) {
    for (double tau : kTimeConstants) {
      for (double period : kPeriods) {
        const CascadeDesign d = design_for(s, tau, period);
        ASSERT_EQ(d.order, s.order);
        // The sections have unit DC gain each, so the DC gain is the sum of the output weights:
        // 1 up to the design's rounding.
        double sum = 0.0;
        for (int i = 0; i < d.order; ++i) sum += d.output[static_cast<std::size_t>(i)];
        const double tolerance = design_rounding_bound(d);
        EXPECT_NEAR(sum, 1.0, tolerance)
            << "Q" << s.order << s.numerator_order << " fc " << tau << " T " << period;

        // The run-time filter held at a steady input gives that input, both after a reset
        // (bumpless start) and after converging from zero.
        CascadeFilter<double> f;
        f.configure(d, 1.0);
        f.reset(0.7);
        // Plus the run-time sum's own N roundings of terms up to 0.7 sum|c|.
        const double runtime = 8.0 * std::ldexp(1.0, -53) * abs_coefficient_sum(d);
        EXPECT_NEAR(f.step(0.7), 0.7, 0.7 * (tolerance + runtime));
        f.reset(0.0);
        double y = 0.0;
        const int settle = static_cast<int>(60.0 * tau / period) + 50;  // e^-60 transient
        for (int k = 0; k < settle; ++k) y = f.step(-2.5);
        // The states converge to the input up to their own rounding (unit-gain sections).
        EXPECT_NEAR(y, -2.5, 2.5 * (tolerance + runtime) + 1e-14);
      }
    }
  }
}

TEST(QFilter, Q31StepResponseEqualsTheContinuousClosedFormAtTheSamples) {
  for (double tau : kTimeConstants) {
    for (double period : kPeriods) {
      CascadeFilter<double> f;
      const CascadeDesign d = design_for({3, 1}, tau, period);
      f.configure(d, 1.0);
      f.reset(0.0);
      const int samples = static_cast<int>(20.0 * tau / period);
      for (int k = 1; k <= samples; ++k) {
        const double y = f.step(1.0);
        // Exact ZOH: the only difference is double rounding: the design's, and the run time's
        // (each section rounds ~3 times per step on values <= 1.25, damped by the pole, so
        // <= 4 eps / b per section, times sum|c|).
        const double runtime =
            12.0 * std::ldexp(1.0, -53) / d.section_gain * abs_coefficient_sum(d);
        ASSERT_NEAR(y, test::q31_step(k * period, tau), design_rounding_bound(d) + runtime)
            << "fc " << tau << " T " << period << " k " << k;
      }
    }
  }
}

TEST(QFilter, StepResponseEqualsContinuousRk4ForEveryShape) {
  for (const Shape s : kShapes) {
    for (double tau : kTimeConstants) {
      for (double period : kPeriods) {
        const int samples = static_cast<int>(20.0 * tau / period);
        std::vector<double> times;
        for (int k = 1; k <= samples; ++k) times.push_back(k * period);
        // RK4 at dt <= tau / 1000: global error ~ (dt / tau)^4 * t / tau / 120 < 1e-12.
        const std::vector<double> ref =
            test::binomial_q_step_rk4(s.order, s.numerator_order, tau, times, tau / 1000.0);
        CascadeFilter<double> f;
        const CascadeDesign d = design_for(s, tau, period);
        f.configure(d, 1.0);
        f.reset(0.0);
        double worst = 0.0;
        for (int k = 0; k < samples; ++k) {
          worst = std::fmax(worst, std::fabs(f.step(1.0) - ref[static_cast<std::size_t>(k)]));
        }
        // The sampled response is exact; what is left is RK4's 1e-12, the design's rounding
        // and the run time's (as in the Q31 test above). For Q31 and Q52 at T/fc >= 0.1 that
        // is below 1e-9; Q63 at T/fc = 0.05 allows 1.3e-7 (b^-6 = 7e7).
        const double runtime =
            12.0 * std::ldexp(1.0, -53) / d.section_gain * abs_coefficient_sum(d);
        EXPECT_LT(worst, 2e-12 + design_rounding_bound(d) + runtime)
            << "Q" << s.order << s.numerator_order << " fc " << tau << " T " << period;
        if (s.order <= 5 && period / tau >= 0.1) {
          EXPECT_LT(worst, 1e-9) << "Q" << s.order << s.numerator_order << " fc " << tau;
        }
      }
    }
  }
}

TEST(QFilter, FloatStepResponseWithinRoundingBound) {
  const double u = std::ldexp(1.0, -24);  // float rounding, relative
  for (const Shape s : kShapes) {
    for (double tau : kTimeConstants) {
      for (double period : kPeriods) {
        const CascadeDesign d = design_for(s, tau, period);
        CascadeFilter<float> ff;
        CascadeFilter<double> fd;
        ff.configure(d, 1.0);
        fd.configure(d, 1.0);
        ff.reset(0.0f);
        fd.reset(0.0);
        const int samples = static_cast<int>(20.0 * tau / period);
        const double b = d.section_gain;
        const double weights = abs_coefficient_sum(d);
        for (int k = 1; k <= samples; ++k) {
          const double yf = static_cast<double>(ff.step(1.0f));
          const double yd = fd.step(1.0);
          // Each section update old + (in - old) b rounds 3 times on values <= 1 (a step into
          // unit-DC-gain sections): <= 3u per step. Section i accumulates the errors of itself
          // and its i-1 upstream sections, each damped by the pole: sum_j a^j <= min(k, 1/b).
          // The pole itself moves by |fl(b) - b| <= u b, which shifts section i's response by at
          // most i u. The output sum rounds N times, the weights by u: (N + 1) u sum|c|.
          const double per_section = 3.0 * u * std::fmin(static_cast<double>(k), 1.0 / b);
          const double bound =
              weights * (s.order * (per_section + u) + (s.order + 1) * u) * 1.5;  // 1.5: 2nd order
          ASSERT_LE(std::fabs(yf - yd), bound)
              << "Q" << s.order << s.numerator_order << " fc " << tau << " T " << period;
        }
      }
    }
  }
}

// Frequency response: the filter is fed u_k = cos(w (k-1) T), held over ((k-1)T, kT], and its
// complex gain is read by correlation over a whole number of periods after the transient.
// Sampling the continuous output of a held sinusoid gives exactly (sum over aliases)
//   G(w) = sum_k H(j(w + k ws)) (1 - e^-jwT) / (j (w + k ws) T),
// whose k = 0 term is the ZOH equivalent H(jw) e^-jwT/2 sinc(wT/2).
struct FrequencyCase {
  std::complex<double> measured;
  std::complex<double> zoh_term;  // k = 0
  std::complex<double> all_aliases;
  double alias_bound;   // (1/T)|1 - e^-jwT| sum_{k != 0} |H(j(w + k ws))| / |w + k ws|, + tail
  double tail_bound;    // what the truncation at |k| <= K leaves out, bounded
  double design_bound;  // the designed filter's own rounding (design_rounding_bound)
};

FrequencyCase frequency_case(Shape s, double tau, double period, int cycles, int window) {
  const double w = 2.0 * kPiRef * cycles / (window * period);
  const double ws = 2.0 * kPiRef / period;
  CascadeFilter<double> f;
  const CascadeDesign d = design_for(s, tau, period);
  f.configure(d, 1.0);
  f.reset(0.0);
  const int transient = static_cast<int>(60.0 * tau / period) + 100;  // e^-60 * poly: < 1e-20
  std::complex<double> acc = 0.0;
  const int total = transient + window;
  for (int k = 1; k <= total; ++k) {
    const double y = f.step(std::cos(w * (k - 1) * period));
    if (k > transient) acc += y * std::exp(std::complex<double>(0.0, -w * k * period));
  }
  FrequencyCase c;
  // Design rounding plus the run time's (<= 4 eps / b per section, times sum|c|).
  c.design_bound = design_rounding_bound(d) +
                   12.0 * std::ldexp(1.0, -53) / d.section_gain * abs_coefficient_sum(d);
  c.measured = 2.0 * acc / static_cast<double>(window);

  const std::complex<double> one_minus = 1.0 - std::exp(std::complex<double>(0.0, -w * period));
  auto alias_term = [&](int k) {
    const double wk = w + k * ws;
    return binomial_q_at(s.order, s.numerator_order, tau, wk) * one_minus /
           std::complex<double>(0.0, wk * period);
  };
  c.zoh_term = alias_term(0);
  const int kmax = 20000;
  c.all_aliases = c.zoh_term;
  double magnitude_sum = 0.0;
  for (int k = -kmax; k <= kmax; ++k) {
    if (k == 0) continue;
    const std::complex<double> t = alias_term(k);
    c.all_aliases += t;
    magnitude_sum += std::abs(t);
  }
  // Tail |k| > K: |w + k ws| >= (|k| - 1/2) ws and, for |x| = |w + k ws| tau >= 1,
  // |H| <= sum_i C(N,i) |x|^(i-N) <= C |x|^-2 with C = sum_{i<=M} C(N,i) (relative degree >= 2).
  // So the tail <= |1 - e^-jwT| / T * C / tau^2 * 2 sum_{k>K} ((k - 1/2) ws)^-3
  //            <= |1 - e^-jwT| / T * C / (tau^2 ws^3 (K - 1)^2).
  double c_bound = 0.0;
  for (int i = 0; i <= s.numerator_order; ++i) c_bound += test::binomial_coefficient(s.order, i);
  c.tail_bound = std::abs(one_minus) / period * c_bound /
                 (tau * tau * ws * ws * ws * (kmax - 1.0) * (kmax - 1.0));
  c.alias_bound = magnitude_sum + c.tail_bound;
  return c;
}

TEST(QFilter, FrequencyResponseIsTheZohEquivalentWithinTheAliasingSum) {
  const int window = 1000;                        // samples in the correlation window
  const int cycles[] = {1, 7, 23, 60, 130, 200};  // 200 / 1000 per sample = 0.4 of Nyquist
  for (const Shape s : {Shape{3, 1}, Shape{5, 2}, Shape{2, 0}}) {
    for (double tau : kTimeConstants) {
      for (double period : kPeriods) {
        for (int m : cycles) {
          const FrequencyCase c = frequency_case(s, tau, period, m, window);
          const std::string where =
              "Q" + std::to_string(s.order) + std::to_string(s.numerator_order) + " fc " +
              std::to_string(tau) + " T " + std::to_string(period) + " cycles " + std::to_string(m);
          // Against the ZOH-equivalent term alone, the aliases are the whole difference.
          EXPECT_LE(std::abs(c.measured - c.zoh_term), c.alias_bound + c.design_bound) << where;
          // Against the full alias sum: only the truncation tail and double rounding remain
          // (the filter's and the 4e4-term sum's, 4e4 * 2^-53 * max term < 1e-11).
          EXPECT_LE(std::abs(c.measured - c.all_aliases), c.tail_bound + c.design_bound + 1e-11)
              << where;
        }
      }
    }
  }
}

}  // namespace
}  // namespace tjc::control
