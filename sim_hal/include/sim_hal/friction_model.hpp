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

// Ground truth with libm (used by the reference plant and by tests). Opposes v: sign(tau_F) =
// sign(v).
inline double friction_torque_nm(const FrictionParams& p, double motor_velocity_rad_s) {
  const double v = motor_velocity_rad_s;
  const double u = v / p.stribeck_velocity_rad_s;
  return (p.coulomb_nm + p.stribeck_nm * std::exp(-u * u)) *
             std::tanh(v / p.smoothing_velocity_rad_s) +
         p.viscous_nm_s_per_rad * v;
}

// The same model for the hot path: reciprocals precomputed, tanh/exp from fast_math, the Stribeck
// and tanh evaluations skipped where they are constant to double precision. Tested:
// |torque_nm(v) - friction_torque_nm(p, v)| <= 1e-15 (coulomb + stribeck) + 4e-16 |viscous v|.
class FastFriction {
 public:
  struct Sample {
    double torque_nm;           // Coulomb + Stribeck part, viscous excluded
    double slope_nm_s_per_rad;  // its derivative with respect to v
  };

  // What solve_implicit() remembers between calls to start Newton close to the root.
  struct WarmStart {
    double solution = 0.0;
    double target = 0.0;
    double inverse_derivative = 0.0;  // 1 / (1 + beta tau_F'(solution)); 0 = no information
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
        newton_tolerance_(kNewtonTolerance * p.smoothing_velocity_rad_s) {}

  // Coulomb + Stribeck part only.
  double nonlinear_torque_nm(double v) const {
    const Terms t = terms(v);
    return t.magnitude * t.tanh_num / t.tanh_den;
  }

  // Coulomb + Stribeck part and its slope.
  Sample nonlinear(double v) const {
    const Terms t = terms(v);
    const double inv = 1.0 / t.tanh_den;
    const double smooth_sign = t.tanh_num * inv;
    const double sech2 = t.sech2_num * inv * inv;
    return {t.magnitude * smooth_sign,
            t.magnitude * sech2 * inv_smoothing_velocity_ + smooth_sign * t.stribeck_slope};
  }

  // |v| from which nonlinear_torque_nm(v) is exactly +-coulomb (tanh rounds to 1, Stribeck <
  // 4e-18).
  double constant_velocity_rad_s() const { return constant_velocity_; }
  double coulomb_nm() const { return coulomb_nm_; }

  // Total friction, viscous included: the fast counterpart of friction_torque_nm().
  double torque_nm(double v) const { return nonlinear_torque_nm(v) + viscous_nm_s_per_rad_ * v; }

  // The v that solves v + beta * nonlinear_torque_nm(v) = target (beta >= 0): one implicit
  // (backward) friction update of the motor velocity, beta = h a_ii / Jm.
  //
  // Safeguarded Newton. The friction is bounded by coulomb + stribeck, so the root lies in
  // target -+ beta (coulomb + stribeck); a Newton step that leaves this bracket (or a non-positive
  // derivative, possible on the Stribeck branch for huge beta) is replaced by bisection, so it
  // converges for any beta. It stops when a Newton correction is below 1e-7 v_smooth: convergence
  // is quadratic, so the returned v is then ~ beta |tau_F''| / 2 * (1e-7 v_smooth)^2 ~ 1e-16 rad/s
  // from the root with the defaults. Beyond the velocity where friction is constant the solution
  // is closed form. `warm` carries the last solution and derivative: in sticking, where Newton is
  // needed, consecutive targets are close and one iteration is usually enough.
  [[gnu::always_inline]] double solve_implicit(double target, double beta, WarmStart& warm) const {
    const double reach = beta * (coulomb_nm_ + stribeck_nm_);
    if (target - reach >= constant_velocity_ || target + reach <= -constant_velocity_) {
      const double v = target > 0.0 ? target - beta * coulomb_nm_ : target + beta * coulomb_nm_;
      warm = {v, target, 1.0};
      return v;
    }
    // In sticking the warm-start prediction is within the tolerance already, so one Newton
    // iteration, inline, is the whole solve; anything else goes to the safeguarded loop.
    const double v = predict(target, reach, warm);
    const Residual res = residual(v, target, beta);
    const double next = v - res.value / res.derivative;
    if (res.derivative > 0.0 && std::fabs(next - v) <= newton_tolerance_ &&
        next >= target - reach && next <= target + reach) {
      warm = {next, target, res.scale / res.derivative};
      return next;
    }
    return solve_newton(target, beta, v, warm);  // out of line: keeps the caller's registers free
  }

  double solve_implicit(double target, double beta) const {
    WarmStart cold;
    return solve_implicit(target, beta, cold);
  }

 private:
  // exp(-40) = 4e-18: the Stribeck term is dropped below that (absolute error < 4.3e-18 stribeck).
  static constexpr double kStribeckCutoff = 40.0;
  // tanh(19.5) = 1 - 2.3e-17 rounds to 1.
  static constexpr double kTanhSaturation = 19.5;
  static constexpr double kNewtonTolerance = 1e-7;  // times v_smooth
  static constexpr int kMaxIterations = 60;  // bisection alone would need < 60 from any bracket

  // The pieces tanh, sech^2 and the Stribeck term are built from, without any division:
  // tanh(z) = tanh_num / tanh_den, sech^2(z) = sech2_num / tanh_den^2 (tanh_den > 0).
  struct Terms {
    double magnitude;       // coulomb + stribeck exp(-u^2)
    double stribeck_slope;  // d/dv of stribeck exp(-u^2)
    double tanh_num;
    double tanh_den;
    double sech2_num;  // tanh_den^2 - tanh_num^2
  };

  // Residual and derivative of v + beta tau(v) - target, both times tanh_den^2 (= scale) so that a
  // Newton step needs one division.
  struct Residual {
    double value;
    double derivative;
    double scale;
  };
  [[gnu::always_inline]] Residual residual(double v, double target, double beta) const {
    const Terms t = terms(v);
    const double d2 = t.tanh_den * t.tanh_den;
    return {(v - target) * d2 + beta * t.magnitude * t.tanh_num * t.tanh_den,
            d2 + beta * (t.magnitude * t.sech2_num * inv_smoothing_velocity_ +
                         t.stribeck_slope * t.tanh_num * t.tanh_den),
            d2};
  }
  // Start point: the last solution moved along the last derivative; the target if off-bracket.
  static double predict(double target, double reach, const WarmStart& warm) {
    const double v = warm.solution + (target - warm.target) * warm.inverse_derivative;
    return v >= target - reach && v <= target + reach ? v : target;
  }
  double solve_newton(double target, double beta, double start, WarmStart& warm) const;

  // exp(-u^2) given u^2. Near standstill (u^2 <= 1/64) a Taylor polynomial (to s^7, truncation
  // < 1e-19) replaces exp(): it is on Newton's critical path there.
  [[gnu::always_inline]] static double stribeck_shape(double u2) {
    if (u2 <= 1.0 / 64.0) {
      const double s2 = u2 * u2;
      const double s4 = s2 * s2;
      return ((1.0 - u2) + s2 * (0.5 - u2 * 1.6666666666666666667e-1)) +
             s4 * ((4.1666666666666666667e-2 - u2 * 8.3333333333333333333e-3) +
                   s2 * (1.3888888888888888889e-3 - u2 * 1.9841269841269841270e-4));
    }
    return u2 < kStribeckCutoff ? fast_math::exp_nonpositive(-u2) : 0.0;
  }

  // Inlined on purpose: called out of line, its 5-double result goes through memory.
  [[gnu::always_inline]] Terms terms(double v) const {
    const double u = v * inv_stribeck_velocity_;
    const double u2 = u * u;
    const double stribeck = stribeck_nm_ * stribeck_shape(u2);
    const double magnitude = coulomb_nm_ + stribeck;
    const double stribeck_slope = -2.0 * u * inv_stribeck_velocity_ * stribeck;
    const double z = v * inv_smoothing_velocity_;
    const double az = std::fabs(z);
    if (az <= 1.0) {
      // Near standstill, where the motor sticks and Newton runs every substep: Lambert's continued
      // fraction for tanh cut at 19, z P(z^2) / Q(z^2), |error| < 2.3e-16 on |z| <= 1 (tested).
      // Shorter than the exp() route; Estrin's scheme in s = z^2.
      const double s = z * z;
      const double s2 = s * s;
      const double s4 = s2 * s2;
      const double p = (1.0 + 0.14035087719298245 * s) +
                       s2 * (0.0043343653250774 + 3.9313971202516095e-05 * s) +
                       s4 * 8.400421197118823e-08;
      const double q = (1.0 + 0.47368421052631576 * s) +
                       s2 * (0.02889576883384933 + 0.00048159614723082214 * s) +
                       s4 * (2.2681137232220826e-06 + 1.5273493085670588e-09 * s);
      const double num = z * p;
      return {magnitude, stribeck_slope, num, q, (q - num) * (q + num)};
    }
    const double sign = std::copysign(1.0, v);
    if (az <= kTanhSaturation) {
      // tanh |z| = (1 - e) / (1 + e), sech^2 z = 4 e / (1 + e)^2, e = exp(-2 |z|).
      const double e = fast_math::exp_nonpositive(-2.0 * az);
      return {magnitude, stribeck_slope, sign * (1.0 - e), 1.0 + e, 4.0 * e};
    }
    return {magnitude, stribeck_slope, sign, 1.0, 0.0};
  }

  double coulomb_nm_;
  double stribeck_nm_;
  double viscous_nm_s_per_rad_;
  double inv_stribeck_velocity_;
  double inv_smoothing_velocity_;
  double constant_velocity_;  // beyond +-this, nonlinear_torque_nm(v) == +-coulomb exactly
  double newton_tolerance_;
};

}  // namespace tjc::sim
