// PI torque controller (paper Eq. 8) with output saturation, anti-windup by conditional
// integration and a bumpless reset. The integral is kept as the plain sum of errors (exact in
// fixed point, as the paper's per-sample I += KI e), scaled by Ki*T on output.
#pragma once

#include "control/config_error.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

struct PiConfig {
  double kp = 0.0109;  // Nm motor per Nm joint-torque error (paper KP = 420, see paper_gains.hpp)
  double ki = 1.04;    // 1/s                                  (paper KI = 40)
  double output_min_nm = -0.3;
  double output_max_nm = 0.3;
};

ConfigError validate(const PiConfig& config, double period_s) noexcept;

template <typename S>
struct PiOutput {
  S total;         // clamped to [min, max]: PI + offset
  bool saturated;  // the unclamped total was outside the limits
};

template <typename S>
class PiController {
 public:
  using Ops = ScalarOps<S>;

  // Precondition: validate(config, period_s) passed.
  void configure(const PiConfig& config, double period_s) noexcept {
    kp_ = Ops::coef(config.kp);
    const double ki_t = config.ki * period_s;
    ki_t_ = Ops::coef(ki_t);
    inv_ki_t_ = Ops::coef(ki_t > 0.0 ? 1.0 / ki_t : 0.0);
    min_ = Ops::from_double(config.output_min_nm);
    max_ = Ops::from_double(config.output_max_nm);
    reset(S{});
    sum_at_zero_ = error_sum_;
  }

  // `offset` is added to the PI output before the limits (the DOB or friction compensation), so
  // anti-windup sees the command the motor actually gets.
  PiOutput<S> step(S error, S offset) noexcept {
    // The integral term is always the exact sum of errors times Ki T (one rounding, no drift);
    // the other terms are added once for both outputs below.
    const S rest = error * kp_ + offset;
    // Integrate only while that does not drive the output further into a limit: the test is on
    // the output before this step's integration, so the output can still reach the limit (a
    // test on the integrated candidate would stop it up to Ki T |e| short, forever).
    const S before = rest + error_sum_ * ki_t_;
    const bool winds_up = (max_ < before && S{} < error) || (before < min_ && error < S{});
    S unclamped = before;
    if (!winds_up) {
      error_sum_ = error_sum_ + error;
      unclamped = rest + error_sum_ * ki_t_;
    }
    return {clamp(unclamped, min_, max_), unclamped < min_ || max_ < unclamped};
  }

  // Bumpless transfer: choose the integral so that, with zero error, the output is `output`.
  void reset(S integral_output) noexcept {
    error_sum_ = clamp(integral_output, min_, max_) * inv_ki_t_;
  }

  // reset(0), from a value configure() computed: one load and one store (the drive coming on).
  void reset_to_zero() noexcept { error_sum_ = sum_at_zero_; }

  S integral_output() const noexcept { return error_sum_ * ki_t_; }
  // An output step() returned is at a limit (step() flagged it saturated, or it is the limit).
  bool at_limit(S output) const noexcept { return !(min_ < output && output < max_); }

 private:
  CoefOf<S> kp_{};
  CoefOf<S> ki_t_{};
  CoefOf<S> inv_ki_t_{};
  S min_{};
  S max_{};
  S error_sum_{};
  S sum_at_zero_{};  // error_sum_ after reset(0)
};

}  // namespace tjc::control
