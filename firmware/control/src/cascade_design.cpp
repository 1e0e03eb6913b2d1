#include "control/cascade_design.hpp"

#include <cmath>

namespace tjc::control {
namespace {

double binomial(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

double factorial(int n) {
  double r = 1.0;
  for (int i = 2; i <= n; ++i) r *= i;
  return r;
}

// x^k for the small whole k here (k <= 2 kMaxCascadeOrder): products, not std::pow, whose double
// version is large and slow in the MCU image (docs/FIRMWARE.md, "Code generation, as measured").
double int_pow(double x, int k) {
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= x;
  return r;
}

}  // namespace

ConfigError validate_q_shape(const BinomialQShape& shape) noexcept {
  if (shape.order < 2 || shape.order > kMaxCascadeOrder) {
    return {"dob.q_order", "2..6", static_cast<double>(shape.order)};
  }
  // The DOB needs Q/Pn proper with Pn of relative degree 2: Q's relative degree must be >= 2.
  if (shape.numerator_order < 0 || shape.relative_degree() < 2) {
    return {"dob.q_numerator_order", "0..q_order-2 (Q needs relative degree >= 2)",
            static_cast<double>(shape.numerator_order)};
  }
  return {};
}

PolynomialInP binomial_q_numerator(const BinomialQShape& shape) noexcept {
  PolynomialInP p;
  p.degree = shape.numerator_order;
  for (int k = 0; k <= shape.numerator_order; ++k) p.coeff[k] = binomial(shape.order, k);
  return p;
}

PolynomialInP multiply(const PolynomialInP& a, const PolynomialInP& b) noexcept {
  PolynomialInP r;
  r.degree = a.degree + b.degree;
  for (int i = 0; i <= a.degree; ++i) {
    for (int j = 0; j <= b.degree; ++j) r.coeff[i + j] += a.coeff[i] * b.coeff[j];
  }
  return r;
}

CascadeDesign design_cascade(const PolynomialInP& numerator, int order, double tau_s,
                             double period_s) noexcept {
  const int n = order;
  // 1. Continuous cascade x_i = u / (p+1)^i; write n(p) = sum_i gamma_i (p+1)^(n-i) by expanding
  //    n(r - 1) in powers of r = p + 1. Then y = sum_i gamma_i x_i.
  std::array<double, kMaxCascadeOrder + 1> in_r{};
  for (int k = 0; k <= numerator.degree; ++k) {
    for (int j = 0; j <= k; ++j) {
      // (r - 1)^k = sum_j C(k,j) r^j (-1)^(k-j)
      in_r[j] += numerator.coeff[k] * binomial(k, j) * (((k - j) % 2) ? -1.0 : 1.0);
    }
  }
  std::array<double, kMaxCascadeOrder> gamma{};
  for (int i = 1; i <= n; ++i) gamma[i - 1] = in_r[n - i];

  // 2. Exact ZOH of the continuous cascade: Phi_ij = e^-h h^(i-j)/(i-j)!, Gamma_i = Erlang CDF.
  const double h = period_s / tau_s;
  const double a = std::exp(-h);
  double phi[kMaxCascadeOrder][kMaxCascadeOrder] = {};
  double gam[kMaxCascadeOrder] = {};
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j <= i; ++j) phi[i][j] = a * int_pow(h, i - j) / factorial(i - j);
    double partial = 0.0;
    for (int k = 0; k <= i; ++k) partial += int_pow(h, k) / factorial(k);
    gam[i] = -std::expm1(-h) - a * (partial - 1.0);  // 1 - e^-h * partial, accurate for small h
  }

  // 3. Markov parameters m_k = gamma' Phi^(k-1) Gamma, k = 1..n.
  double markov[kMaxCascadeOrder] = {};
  double state[kMaxCascadeOrder];
  for (int i = 0; i < n; ++i) state[i] = gam[i];
  for (int k = 0; k < n; ++k) {
    double y = 0.0;
    for (int i = 0; i < n; ++i) y += gamma[i] * state[i];
    markov[k] = y;
    double next[kMaxCascadeOrder] = {};
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j) next[i] += phi[i][j] * state[j];
    }
    for (int i = 0; i < n; ++i) state[i] = next[i];
  }

  // 4. The discrete sections' impulse responses g_i[k] = b^i C(k-1, i-1) a^(k-i) (k >= i) form a
  //    triangular basis: match the Markov parameters by forward substitution.
  const double b = -std::expm1(-h);
  CascadeDesign d;
  d.order = n;
  d.section_gain = b;
  for (int k = 1; k <= n; ++k) {
    double rest = markov[k - 1];
    for (int i = 1; i < k; ++i) {
      rest -= d.output[i - 1] * int_pow(b, i) * binomial(k - 1, i - 1) * int_pow(a, k - i);
    }
    d.output[k - 1] = rest / int_pow(b, k);
  }
  return d;
}

void continuous_response(const PolynomialInP& numerator, int order, double tau_s, double w_rad_s,
                         double* re, double* im) noexcept {
  // n(j w tau) / (j w tau + 1)^order in complex arithmetic written out (no <complex> on the MCU).
  const double x = w_rad_s * tau_s;
  double nr = 0.0, ni = 0.0, pr = 1.0, pi = 0.0;  // p^k = (j x)^k
  for (int k = 0; k <= numerator.degree; ++k) {
    nr += numerator.coeff[k] * pr;
    ni += numerator.coeff[k] * pi;
    const double t = -pi * x;
    pi = pr * x;
    pr = t;
  }
  double dr = 1.0, di = 0.0;
  for (int k = 0; k < order; ++k) {  // times (1 + j x)
    const double t = dr - di * x;
    di = di + dr * x;
    dr = t;
  }
  const double den = dr * dr + di * di;
  *re = (nr * dr + ni * di) / den;
  *im = (ni * dr - nr * di) / den;
}

}  // namespace tjc::control
