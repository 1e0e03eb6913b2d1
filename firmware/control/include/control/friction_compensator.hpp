// The paper's baseline (Eq. 12): model-based motor friction feed-forward
//   tau_F^ = tau_C^ tanh(alpha theta_m') + tau_V^ theta_m'.
#pragma once

#include <cmath>
#include <cstdint>

#include "control/config_error.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

struct FrictionCompensatorConfig {
  double coulomb_nm = 4e-3;              // tau_C^ (motor side)
  double viscous_nm_s_per_rad = 3.1e-5;  // tau_V^ (motor side, includes bm)
  double tanh_sharpness_s_per_rad = 70;  // alpha
};

ConfigError validate(const FrictionCompensatorConfig& config) noexcept;

template <typename S>
class FrictionCompensator {
 public:
  using Ops = ScalarOps<S>;

  void configure(const FrictionCompensatorConfig& config) noexcept {
    coulomb_ = Ops::coef(config.coulomb_nm);
    viscous_ = Ops::coef(config.viscous_nm_s_per_rad);
    alpha_ = Ops::coef(config.tanh_sharpness_s_per_rad);
  }
  S compensation(S motor_velocity) const noexcept {
    return tanh_approx(motor_velocity * alpha_) * coulomb_ + motor_velocity * viscous_;
  }

 private:
  CoefOf<S> coulomb_{};
  CoefOf<S> viscous_{};
  CoefOf<S> alpha_{};
};

// Friction feed-forward beside the disturbance observer (issue 18): the motor command gets
//   tau_ff = tau_C^ s(v) + tau_V^ v,   s(v) = clamp(v / band, -1, 1),
// with the friction compensator's tau_C^ and tau_V^. s is clamped-linear, not tanh: a multiply and
// a clamp in float and Q16 alike (the [7/6] tanh costs a division, a software one in Q16). v is
// the motor velocity the reference asks for, n (q_r' + d'), not the measured one
// (docs/CONTROL.md: a pure feed-forward leaves the loop's margins as tune designed them, and it
// leads the stuck motor instead of waiting for it to move). The observer is fed the applied
// torque minus tau_ff, so it estimates only what the feed-forward leaves and does not cancel it.
// d' is the spring's deflection rate that tau_r asks for: ks d + kd d' = tau_r, so
// d' = tau_r' / (ks + kd s), tau_r' through a first-order low-pass of time constant kd / ks (about
// 25 ms: at 30 Hz the deflection rate lags tau_r' by 80 degrees, and a feed-forward on tau_r'
// alone pushes against the motion for most of each half period).
struct FrictionFeedforwardConfig {
  bool enabled = false;
  double velocity_band_rad_s = 5.0;  // |v| at which s(v) reaches +-1 (motor side)
};

// The gear and spring of the reference velocity: the joint's model (app::JointModel is their one
// source; the defaults are the paper's joint).
struct SpringGear {
  double gear_ratio = 100.0;
  double stiffness_nm_per_rad = 52.846;
  double damping_nm_s_per_rad = 1.312;
};

ConfigError validate(const FrictionFeedforwardConfig& config) noexcept;
ConfigError validate(const SpringGear& spring) noexcept;

template <typename S>
class FrictionFeedforward {
 public:
  using Ops = ScalarOps<S>;

  // Precondition: both configs validated.
  void configure(const FrictionFeedforwardConfig& config, const FrictionCompensatorConfig& model,
                 const SpringGear& spring, double period_s) noexcept {
    coulomb_ = Ops::coef(model.coulomb_nm);
    viscous_ = Ops::coef(model.viscous_nm_s_per_rad);
    inv_band_ = Ops::coef(1.0 / config.velocity_band_rad_s);
    gear_ = Ops::coef(spring.gear_ratio);
    const double spring_s = spring.damping_nm_s_per_rad / spring.stiffness_nm_per_rad;
    const double keep = spring_s > 0.0 ? std::exp(-period_s / spring_s) : 0.0;
    keep_ = Ops::coef(keep);
    // The increment enters scaled by 1 - keep: the low-pass's DC gain is 1 (d' = tau_r' / ks).
    ref_rate_ =
        Ops::coef((1.0 - keep) * spring.gear_ratio / (spring.stiffness_nm_per_rad * period_s));
    clear();
  }
  // The reference's motor velocity: n q_r' (the link's reference velocity; 0 in torque mode,
  // where the reference says nothing about the link's motion) + n d' (the spring's deflection
  // rate, from the torque reference's change over the period). Not limited: it only sets s(v),
  // and the viscous term, bounded by the PI's output limits.
  S reference_velocity(S torque_ref, S link_velocity_ref) noexcept {
    deflection_rate_ = deflection_rate_ * keep_ + (torque_ref - last_ref_) * ref_rate_;
    last_ref_ = torque_ref;
    return deflection_rate_ + link_velocity_ref * gear_;
  }
  S torque(S velocity) const noexcept {
    // clamp_symmetric: clamp(x, -1, 1) with one compare of |x| (the same values, NaN included).
    bool beyond_band = false;
    const S sign = clamp_symmetric(velocity * inv_band_, Ops::from_double(1.0), beyond_band);
    return sign * coulomb_ + velocity * viscous_;
  }
  // The drive is off: the reference restarts from 0. (The feed-forward the drive holds is kept
  // once, by the observer that takes it out: DisturbanceObserver::held().)
  void clear() noexcept {
    last_ref_ = S{};
    deflection_rate_ = S{};
  }

 private:
  CoefOf<S> coulomb_{};
  CoefOf<S> viscous_{};
  CoefOf<S> inv_band_{};
  CoefOf<S> ref_rate_{};
  CoefOf<S> gear_{};
  CoefOf<S> keep_{};
  S last_ref_{};
  S deflection_rate_{};  // n d'
};

}  // namespace tjc::control
