// The paper's baseline (Eq. 12): model-based motor friction feed-forward
//   tau_F^ = tau_C^ tanh(alpha theta_m') + tau_V^ theta_m'.
#pragma once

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

}  // namespace tjc::control
