// Disturbance observer (paper Eq. 6-7), realised with proper filters only:
//   tau_e = Q[tau_m applied] - (Q/Pn)[theta_m],   Pn(s) = 1 / (Jm^ s^2 + bm^ s).
// The encoder is never differentiated twice: (Q/Pn)[theta] = Q(s) (Jm^ s + bm^) [s theta], and
// s theta enters as the encoder increment per period (counts), i.e. the velocity averaged over the
// period. That keeps accuracy independent of the absolute angle, in float as in fixed point.
#pragma once

#include <cstdint>

#include "control/cascade_filter.hpp"
#include "control/config_error.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

struct DobConfig {
  double nominal_inertia_kg_m2 = 33.3e-7;         // Jm^ (motor side); err towards low
  double nominal_damping_nm_s_per_rad = 1.14e-5;  // bm^
  double filter_time_constant_s = 0.003;          // fc of Q; 2-4 ms is robust at 1 kHz
  BinomialQShape q_shape{};                       // the paper's Q31 by default
  double estimate_limit_nm = 0.3;                 // |tau_e| bound (motor side)
  friend constexpr bool operator==(const DobConfig&, const DobConfig&) noexcept = default;
};

// What the observer needs to know about the signals it sees.
struct DobSignals {
  double period_s = 1e-3;
  double motor_rad_per_count = 0.0;
  double max_motor_torque_nm = 0.3;    // largest applied torque (sets fixed-point scaling)
  double max_counts_per_period = 0.0;  // largest encoder increment per period
  friend constexpr bool operator==(const DobSignals&, const DobSignals&) noexcept = default;
};

ConfigError validate(const DobConfig& config, double period_s) noexcept;

template <typename S>
class DisturbanceObserver {
 public:
  using Ops = ScalarOps<S>;

  // Precondition: validate(config, signals.period_s) passed.
  void configure(const DobConfig& config, const DobSignals& signals) noexcept {
    const double tau = config.filter_time_constant_s;
    const PolynomialInP q = binomial_q_numerator(config.q_shape);
    torque_branch_.configure(design_cascade(q, config.q_shape.order, tau, signals.period_s),
                             signals.max_motor_torque_nm);
    // Q(s) (Jm s + bm) acting on the velocity counts/period * rad_per_count / T.
    const double velocity_per_count = signals.motor_rad_per_count / signals.period_s;
    PolynomialInP inverse_plant;
    inverse_plant.degree = 1;
    inverse_plant.coeff[0] = config.nominal_damping_nm_s_per_rad * velocity_per_count;
    inverse_plant.coeff[1] = config.nominal_inertia_kg_m2 / tau * velocity_per_count;
    velocity_branch_.configure(
        design_cascade(multiply(q, inverse_plant), config.q_shape.order, tau, signals.period_s),
        signals.max_counts_per_period);
    limit_ = Ops::from_double(config.estimate_limit_nm);
    step_ = unheld_step_ = nullptr;  // chosen by the first update(), see there
    reset(S{});
  }

  // At rest with `applied_torque` held: the estimate starts at the torque the motor holds.
  void reset(S applied_torque) noexcept {
    torque_branch_.reset(applied_torque);
    velocity_branch_.reset(S{});
    // The velocity branch's steady output at 0 is 0.
    estimate_ = clamp(torque_branch_.steady_output(applied_torque), -limit_, limit_);
  }

  // One period. `applied_torque`: motor torque held over the period that just ended;
  // `counts_delta`: motor encoder increment over that period. Returns tau_e, bounded.
  // The step for Q's order is chosen here, at the first update after configure, not in
  // configure(): the function that takes a step's address instantiates it, and this is the
  // control tick's translation unit (compiled for speed) where configure's may be one compiled
  // for size. One indirect call per tick instead of a dispatch.
  S update(S applied_torque, int32_t counts_delta) noexcept {
    if (step_ == nullptr) [[unlikely]]
      choose_steps();
    return step_(*this, applied_torque, counts_delta);
  }
  // The same with the drive off: it held no feed-forward, so none is taken out. (Set and cleared
  // with step_: testing the pointer it calls saves reloading it.)
  S update_unheld(S applied_torque, int32_t counts_delta) noexcept {
    if (unheld_step_ == nullptr) [[unlikely]]
      choose_steps();
    return unheld_step_(*this, applied_torque, counts_delta);
  }
  // A friction feed-forward is in the applied torque: update() takes the held part out (hold()),
  // so the observer sees the plant without it. A separate step function, not a branch: the tick
  // of a joint without the feed-forward runs the step it ran before (one indirect call).
  void subtract_held(bool on) noexcept {
    subtract_held_ = on;
    held_ = S{};
    step_ = unheld_step_ = nullptr;
  }
  void hold(S torque) noexcept { held_ = torque; }
  S held() const noexcept { return held_; }

  S estimate() const noexcept { return estimate_; }
  bool saturated() const noexcept { return saturated_; }

 private:
  // Both branches have Q's order: one period of both.
  using StepFn = S (*)(DisturbanceObserver&, S, int32_t) noexcept;
  template <std::size_t N>
  static S step(DisturbanceObserver& d, S applied_torque, int32_t counts_delta) noexcept {
    return d.finish(d.template step_both<N>(applied_torque, counts_delta));
  }
  template <std::size_t N>
  static S step_held(DisturbanceObserver& d, S applied_torque, int32_t counts_delta) noexcept {
    return d.finish(d.template step_both<N>(applied_torque - d.held_, counts_delta));
  }
  static S not_configured(DisturbanceObserver& d, S, int32_t) noexcept { return d.estimate_; }
  void choose_steps() noexcept {
    unheld_step_ = step_for<false>(torque_branch_.order());
    step_ = subtract_held_ ? step_for<true>(torque_branch_.order()) : unheld_step_;
  }
  template <bool kHeld>
  static StepFn step_for(std::size_t order) noexcept {
    switch (order) {
      case 1:
        return kHeld ? &step_held<1> : &step<1>;
      case 2:
        return kHeld ? &step_held<2> : &step<2>;
      case 3:
        return kHeld ? &step_held<3> : &step<3>;
      case 4:
        return kHeld ? &step_held<4> : &step<4>;
      case 5:
        return kHeld ? &step_held<5> : &step<5>;
      case 6:
        return kHeld ? &step_held<6> : &step<6>;
      default:
        return &not_configured;
    }
  }

  template <std::size_t N>
  S step_both(S applied_torque, int32_t counts_delta) noexcept {
    static_assert(kMaxCascadeOrder == 6, "one case per order in step_for()");
    return torque_branch_.template step_n<N>(applied_torque) -
           velocity_branch_.template step_n<N>(Ops::from_int(counts_delta));
  }
  S finish(S raw) noexcept {
    estimate_ = clamp_symmetric(raw, limit_, saturated_);
    return estimate_;
  }

  CascadeFilter<S> torque_branch_;
  CascadeFilter<S> velocity_branch_;
  S limit_{};
  S estimate_{};
  bool saturated_ = false;
  StepFn step_ = nullptr;
  StepFn unheld_step_ = nullptr;
  S held_{};  // the feed-forward in the torque the drive holds (subtract_held)
  bool subtract_held_ = false;
};

}  // namespace tjc::control
