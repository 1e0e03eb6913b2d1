// Configuration-time design of filters with an N-fold real pole, G(s) = n(tau s) / (tau s + 1)^N,
// realised as N cascaded first-order sections plus an output combination of their states.
// Runs in double, once, when the controller is configured; never in the tick.
#pragma once

#include <array>

#include "control/config_error.hpp"

namespace tjc::control {

inline constexpr int kMaxCascadeOrder = 6;

// A polynomial in p = tau*s, coefficient k multiplies p^k.
struct PolynomialInP {
  std::array<double, kMaxCascadeOrder + 1> coeff{};
  int degree = 0;
};

// The discrete realisation. Sections: w_i[k] = w_i[k-1] + b (w_{i-1}[k-1] - w_i[k-1]), w_0 = the
// input held over the last period; output y[k] = sum_i output[i] * w_i[k].
// With these coefficients the sampled response equals the exact zero-order-hold discretisation
// of G(s); the pole 1 - b is shared by the sections, so the N-fold pole stays exact.
struct CascadeDesign {
  int order = 0;
  double section_gain = 0.0;  // b = 1 - exp(-T / tau)
  std::array<double, kMaxCascadeOrder> output{};
};

// Binomial Q-filter of the DOB literature: Q_NM(s) = sum_{k<=M} C(N,k) (tau s)^k / (tau s + 1)^N.
// N is the order, M the numerator order; the relative degree is N - M. The paper's Q31 is
// (3 tau s + 1) / (tau s + 1)^3 (N = 3, M = 1, relative degree 2). 1 - Q has a zero of order
// M + 1 at s = 0, so the DOB rejects disturbances of polynomial order M.
struct BinomialQShape {
  int order = 3;
  int numerator_order = 1;
  constexpr int relative_degree() const noexcept { return order - numerator_order; }
  friend constexpr bool operator==(const BinomialQShape&, const BinomialQShape&) noexcept = default;
};

ConfigError validate_q_shape(const BinomialQShape& shape) noexcept;

// Numerator of Q_NM in powers of p = tau s.
PolynomialInP binomial_q_numerator(const BinomialQShape& shape) noexcept;

// Product of two polynomials in p (precondition: the degree stays <= kMaxCascadeOrder).
PolynomialInP multiply(const PolynomialInP& a, const PolynomialInP& b) noexcept;

// Exact-ZOH cascade design of n(p) / (p + 1)^order sampled at period_s.
// Preconditions (checked by the callers' validation): 1 <= order <= kMaxCascadeOrder,
// numerator degree < order (strictly proper), tau_s > 0, period_s > 0.
CascadeDesign design_cascade(const PolynomialInP& numerator, int order, double tau_s,
                             double period_s) noexcept;

// Continuous frequency response of n(p)/(p+1)^order at w rad/s (for tests and tools):
// writes real and imaginary parts.
void continuous_response(const PolynomialInP& numerator, int order, double tau_s, double w_rad_s,
                         double* re, double* im) noexcept;

}  // namespace tjc::control
