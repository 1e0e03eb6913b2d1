// PD position loop (paper Eq. 11) producing the joint-torque reference, with optional gravity
// feed-forward m g lc sin(q_r) (the paper's gains alone leave a large static error under gravity).
#pragma once

#include "control/config_error.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

struct PdConfig {
  double kp_nm_per_rad = 8.0;      // paper KPP
  double kd_nm_s_per_rad = 0.4;    // paper KPD
  double gravity_torque_nm = 0.0;  // m g lc; 0 disables the feed-forward
};

ConfigError validate(const PdConfig& config) noexcept;

template <typename S>
class PdPositionController {
 public:
  using Ops = ScalarOps<S>;

  void configure(const PdConfig& config) noexcept {
    kp_ = Ops::coef(config.kp_nm_per_rad);
    kd_ = Ops::coef(config.kd_nm_s_per_rad);
    gravity_ = Ops::coef(config.gravity_torque_nm);
    has_gravity_ = config.gravity_torque_nm != 0.0;
  }

  // Returns tau_r (unlimited; the caller applies the joint-torque limit).
  S step(S angle_ref, S velocity_ref, S angle, S velocity) const noexcept {
    // Without gravity feed-forward the sine is skipped (most of the PD's cost in the tick).
    // (No + 0 without it: a float add of zero is not optimised away, -0 + 0 being +0.)
    const S pd = (angle_ref - angle) * kp_ + (velocity_ref - velocity) * kd_;
    return has_gravity_ ? pd + sin_approx(angle_ref) * gravity_ : pd;
  }

 private:
  CoefOf<S> kp_{};
  CoefOf<S> kd_{};
  CoefOf<S> gravity_{};
  bool has_gravity_ = false;
};

}  // namespace tjc::control
