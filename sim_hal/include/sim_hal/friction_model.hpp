#pragma once
// Motor-side friction of the flexible joint (the tau_F of PAPER.md Eq. 2).
//
//   tau_F(v) = (coulomb + stribeck * exp(-(v / v_s)^2)) * tanh(v / v_smooth) + viscous * v
//
// tanh is the smooth sign: it keeps the right-hand side Lipschitz so an ODE solver can integrate
// through velocity reversals; v_smooth sets how sharp the reversal is.

#include <cmath>

#include "sim_hal/fast_math.hpp"

namespace tjc::sim {

struct FrictionParams {
  double coulomb_nm = 4e-3;
  double viscous_nm_s_per_rad = 2e-5;
  double stribeck_nm = 2e-3;  // extra breakaway torque at standstill
  double stribeck_velocity_rad_s = 0.5;
  double smoothing_velocity_rad_s = 0.05;  // tanh(v / this) replaces sign(v)
};

// Ground truth with libm (used by the reference plant and by tests). Opposes v: sign(tau_F) = sign(v).
inline double friction_torque_nm(const FrictionParams& p, double motor_velocity_rad_s) {
  const double v = motor_velocity_rad_s;
  const double u = v / p.stribeck_velocity_rad_s;
  return (p.coulomb_nm + p.stribeck_nm * std::exp(-u * u)) * std::tanh(v / p.smoothing_velocity_rad_s) +
         p.viscous_nm_s_per_rad * v;
}

// The same model for the hot path: reciprocals precomputed, tanh/exp from fast_math, the Stribeck
// and tanh evaluations skipped where they are constant to double precision. Also returns the slope
// d tau_F / dv of the nonlinear part, which the fast plant needs to treat friction semi-implicitly.
// |torque_nm(v) - friction_torque_nm(p, v)| <= 4e-16 * (coulomb + stribeck) + rounding (tested).
class FastFriction {
 public:
  struct Sample {
    double torque_nm;           // Coulomb + Stribeck part, viscous excluded
    double slope_nm_s_per_rad;  // its derivative with respect to v
  };

  explicit FastFriction(const FrictionParams& p)
      : coulomb_nm_(p.coulomb_nm),
        stribeck_nm_(p.stribeck_nm),
        viscous_nm_s_per_rad_(p.viscous_nm_s_per_rad),
        inv_stribeck_velocity_(1.0 / p.stribeck_velocity_rad_s),
        inv_smoothing_velocity_(1.0 / p.smoothing_velocity_rad_s),
        constant_velocity_(p.stribeck_nm > 0.0
                               ? std::fmax(kTanhSaturation * p.smoothing_velocity_rad_s,
                                           std::sqrt(kStribeckCutoff) * p.stribeck_velocity_rad_s)
                               : kTanhSaturation * p.smoothing_velocity_rad_s),
        newton_tolerance_(1e-10 * p.smoothing_velocity_rad_s) {}

  // Coulomb + Stribeck part only.
  double nonlinear_torque_nm(double v) const {
    const double u = v * inv_stribeck_velocity_;
    const double u2 = u * u;
    const double magnitude =
        coulomb_nm_ + (u2 < kStribeckCutoff ? stribeck_nm_ * fast_math::exp_nonpositive(-u2) : 0.0);
    return magnitude * fast_math::tanh(v * inv_smoothing_velocity_);
  }

  // Coulomb + Stribeck part and its slope.
  Sample nonlinear(double v) const {
    const double u = v * inv_stribeck_velocity_;
    const double u2 = u * u;
    const double stribeck = u2 < kStribeckCutoff ? stribeck_nm_ * fast_math::exp_nonpositive(-u2) : 0.0;
    const double magnitude = coulomb_nm_ + stribeck;
    const double z = v * inv_smoothing_velocity_;
    const double az = std::fabs(z);
    double smooth_sign = std::copysign(1.0, z);
    double smooth_sign_slope = 0.0;  // d tanh(z) / dz = sech^2 z = 4 e / (1 + e)^2, e = exp(-2|z|)
    if (az <= kTanhSaturation) {
      const double e = fast_math::exp_nonpositive(-2.0 * az);
      const double inv = 1.0 / (1.0 + e);
      smooth_sign = std::copysign((1.0 - e) * inv, z);
      smooth_sign_slope = 4.0 * e * inv * inv;
    }
    const double slope = magnitude * smooth_sign_slope * inv_smoothing_velocity_ -
                         smooth_sign * stribeck * 2.0 * u * inv_stribeck_velocity_;
    return {magnitude * smooth_sign, slope};
  }

  // Total friction, viscous included: the fast counterpart of friction_torque_nm().
  double torque_nm(double v) const { return nonlinear_torque_nm(v) + viscous_nm_s_per_rad_ * v; }

  // The v that solves v + beta * nonlinear_torque_nm(v) = target (beta >= 0): one implicit
  // (backward) friction update of the motor velocity, beta = h a_ii / Jm. Safeguarded Newton:
  // the root is bracketed by target -+ beta (coulomb + stribeck) because the friction is bounded,
  // and any Newton step leaving the bracket is replaced by bisection, so it converges for any
  // beta. Converged means the last Newton correction was below 1e-10 v_smooth (quadratic
  // convergence leaves the result ~1e-20 v_smooth from the root).
  double solve_implicit(double target, double beta) const {
    const double reach = beta * (coulomb_nm_ + stribeck_nm_);
    double lo = target - reach;
    double hi = target + reach;
    // Friction is a constant +-coulomb (to double precision) over the whole bracket: closed form.
    if (lo >= constant_velocity_) return target - beta * coulomb_nm_;
    if (hi <= -constant_velocity_) return target + beta * coulomb_nm_;
    double v = target;
    for (int i = 0; i < kMaxIterations; ++i) {
      const Sample f = nonlinear(v);
      const double residual = v + beta * f.torque_nm - target;
      if (residual == 0.0) return v;
      (residual > 0.0 ? hi : lo) = v;
      const double derivative = 1.0 + beta * f.slope_nm_s_per_rad;
      double next = v - residual / derivative;
      if (!(derivative > 0.0) || !(next > lo && next < hi)) next = 0.5 * (lo + hi);
      const double change = next - v;
      v = next;
      if (std::fabs(change) <= newton_tolerance_) break;
    }
    return v;
  }

 private:
  // exp(-40) = 4e-18: the Stribeck term is dropped below that (absolute error < 4.3e-18 stribeck).
  static constexpr double kStribeckCutoff = 40.0;
  // tanh(19.5) = 1 - 2.3e-17 rounds to 1.
  static constexpr double kTanhSaturation = 19.5;

  double coulomb_nm_;
  double stribeck_nm_;
  double viscous_nm_s_per_rad_;
  double inv_stribeck_velocity_;
  double inv_smoothing_velocity_;
  double constant_velocity_;  // beyond +-this, nonlinear_torque_nm(v) == +-coulomb exactly
  double newton_tolerance_;
  static constexpr int kMaxIterations = 60;  // bisection alone would need < 60 from any bracket
};

}  // namespace tjc::sim
