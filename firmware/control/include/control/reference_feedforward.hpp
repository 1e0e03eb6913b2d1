// Two-degree-of-freedom torque control (issue 18): the reference goes through a prefilter and the
// locked joint's nominal model, so the motor gets the torque the model says the reference needs,
// and the feedback (PI + compensation) only corrects what the model leaves. The tracking bandwidth
// then comes from the prefilter, and the feedback can be slower and quieter against the torque
// sensor's noise. Locked link, motor angle th, joint torque tau = (ks th / n + kd th' / n):
//   tau_f = tau_r / (tf s + 1)^2                      the prefilter (what the PI tracks)
//   z     = tau_f / ((kd / ks) s + 1)                 the spring's part of tau_f
//   v     = n z' / ks,  a = (n tau_f' - ks v) / kd   the motor velocity and acceleration
//   u_ff  = Jm^ a + bm^ v + tau_f / n
// The derivatives are the filters' own increments, not differences of their outputs: a section
// y += g (u - y) moves by g (u - y) in the period, so y' = g (u - y) / T, exactly the slope of the
// samples (the continuous (u - y) / tf of the same section is 23 % short at tf = 2 T). So with
// d1 = x1 - x2 and d2 = x2 - z before their sections move: tau_f' = b d1 / T,
// v = n bz d2 / (T ks), and u_ff = A d1 + K d2 + x2 / n, every signal a joint torque (bounded by
// the reference limit, so Q16 holds them), every coefficient fixed at configuration time. In
// position mode the motor also carries the link's motion, n q: + bm^ n w + Jm^ n w', w the link's
// reference velocity through one section of the prefilter (w' = b (q_r' - w) / T likewise). The DOB
// is fed the applied torque minus x2 / n: its nominal plant Jm^ s^2 + bm^ s already accounts for
// the motion, so it sees the spring torque's deviation from the model (and the friction), not the
// feed-forward.
#pragma once

#include <cmath>

#include "control/config_error.hpp"
#include "control/friction_compensator.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

struct ReferenceFeedforwardConfig {
  bool enabled = false;
  double prefilter_time_constant_s = 0.002;  // tf; the tracking bandwidth ~ 0.1 / tf Hz
  friend constexpr bool operator==(const ReferenceFeedforwardConfig&,
                                   const ReferenceFeedforwardConfig&) noexcept = default;
};

ConfigError validate(const ReferenceFeedforwardConfig& config, double period_s) noexcept;
// The spring's time constant kd / ks must span two periods (the model divides by kd).
ConfigError validate_reference_spring(const SpringGear& spring, double period_s) noexcept;

// The coefficients, in double: the tick's (ScalarOps::coef of each) and the loop model's.
struct ReferenceFeedforwardDesign {
  double prefilter_gain = 0;       // b: x1 += b (r - x1), x2 += b (x1 - x2)
  double spring_gain = 0;          // z += bz (x2 - z)
  double rate = 0;                 // A = Jm^ n b / (T kd)
  double inverse_gear = 0;         // 1 / n
  double spring = 0;               // K = n bz (bm^ - Jm^ ks / kd) / (T ks)
  double link_velocity = 0;        // bm^ n
  double link_acceleration = 0;    // Jm^ n b / T
  double deflection_velocity = 0;  // n bz / (T ks)
  double gear = 0;                 // n
};
ReferenceFeedforwardDesign design_reference_feedforward(const ReferenceFeedforwardConfig& config,
                                                        double nominal_inertia_kg_m2,
                                                        double nominal_damping_nm_s_per_rad,
                                                        const SpringGear& spring,
                                                        double period_s) noexcept;

template <typename S>
class ReferenceFeedforward {
 public:
  using Ops = ScalarOps<S>;

  void configure(const ReferenceFeedforwardDesign& d) noexcept {
    b_ = Ops::coef(d.prefilter_gain);
    bz_ = Ops::coef(d.spring_gain);
    rate_ = Ops::coef(d.rate);
    inverse_gear_ = Ops::coef(d.inverse_gear);
    spring_ = Ops::coef(d.spring);
    link_velocity_ = Ops::coef(d.link_velocity);
    link_acceleration_ = Ops::coef(d.link_acceleration);
    deflection_velocity_ = Ops::coef(d.deflection_velocity);
    gear_ = Ops::coef(d.gear);
    clear();
  }
  // One period with the (limited) torque reference and the link's reference velocity (0 in
  // torque mode). Returns u_ff; filtered() is then what the PI tracks, spring_part() what the
  // observer takes out of the applied torque next period.
  S step(S torque_ref, S link_velocity_ref) noexcept {
    x1_ = x1_ + (torque_ref - x1_) * b_;
    const S d1 = x1_ - x2_;
    x2_ = x2_ + d1 * b_;
    deflection_ = x2_ - z_;
    z_ = z_ + deflection_ * bz_;
    const S dw = link_velocity_ref - w_;
    w_ = w_ + dw * b_;
    spring_part_ = x2_ * inverse_gear_;
    last_ = d1 * rate_ + spring_part_ + deflection_ * spring_ + w_ * link_velocity_ +
            dw * link_acceleration_;
    return last_;
  }
  S filtered() const noexcept { return x2_; }
  // The model's motor velocity for the step's tau_f, v + n w: the friction feed-forward's input
  // when both are on (the motion the feed-forward asks of the motor).
  S motor_velocity() const noexcept { return deflection_ * deflection_velocity_ + w_ * gear_; }
  S spring_part() const noexcept { return spring_part_; }
  S last() const noexcept { return last_; }
  // The drive is off: the reference restarts from 0 (deflection_ is set by the step before it is
  // read; spring_part_ is read by JointController::compensation_nm() before the next step).
  void clear() noexcept {
    spring_part_ = S{};
    x1_ = S{};
    x2_ = S{};
    z_ = S{};
    w_ = S{};
    last_ = S{};
  }

 private:
  CoefOf<S> b_{};
  CoefOf<S> bz_{};
  CoefOf<S> rate_{};
  CoefOf<S> inverse_gear_{};
  CoefOf<S> spring_{};
  CoefOf<S> link_velocity_{};
  CoefOf<S> link_acceleration_{};
  CoefOf<S> deflection_velocity_{};
  CoefOf<S> gear_{};
  S x1_{};
  S x2_{};
  S z_{};
  S w_{};           // the link's reference velocity, prefiltered
  S deflection_{};  // d2 = x2 - z before z's section moved
  S spring_part_{};
  S last_{};
};

}  // namespace tjc::control
