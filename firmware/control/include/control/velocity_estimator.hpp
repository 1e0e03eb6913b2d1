// Velocity from encoder increments: the increment per period is the exact mean velocity over the
// period; a first-order low-pass (exact ZOH pole) takes out the quantisation noise.
#pragma once

#include <cmath>
#include <cstdint>

#include "control/config_error.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

template <typename S>
class VelocityEstimator {
 public:
  using Ops = ScalarOps<S>;

  // filter_time_constant_s == 0 means no filtering. Precondition: finite, >= 0, period_s > 0.
  void configure(double rad_per_count, double period_s, double filter_time_constant_s) noexcept {
    const double gain =
        filter_time_constant_s > 0.0 ? -std::expm1(-period_s / filter_time_constant_s) : 1.0;
    rad_s_per_count_ = Ops::coef(rad_per_count / period_s);
    gain_ = Ops::coef(gain);
    keep_ = Ops::coef(1.0 - gain);
    counts_gain_ = Ops::coef(gain * rad_per_count / period_s);
    velocity_ = S{};
  }
  S update(int32_t counts_delta) noexcept {
    if constexpr (Ops::kIsFloatingPoint) {
      // v (1 - g) + n (g k): a multiply and a multiply-add, no copy of v for the FPU's
      // accumulate-in-place (v + (n k - v) g needs one).
      velocity_ = velocity_ * keep_ + Ops::from_int(counts_delta) * counts_gain_;
    } else {
      const S raw = Ops::from_int(counts_delta) * rad_s_per_count_;
      velocity_ = velocity_ + (raw - velocity_) * gain_;
    }
    return velocity_;
  }
  void reset(S velocity) noexcept { velocity_ = velocity; }
  S velocity() const noexcept { return velocity_; }

 private:
  CoefOf<S> rad_s_per_count_{};
  CoefOf<S> gain_{};
  CoefOf<S> keep_{};         // 1 - gain (floating point)
  CoefOf<S> counts_gain_{};  // gain x rad_s_per_count (floating point)
  S velocity_{};
};

}  // namespace tjc::control
