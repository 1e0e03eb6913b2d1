// The paper's controller, composed (Fig. 3, Eq. 9-11): [PD position loop ->] PI torque loop, plus
// one compensation: the disturbance observer, the friction compensator (the baseline) or none.
// One template for float and fixed point; O(1), noexcept, no allocation, no virtual calls.
#pragma once

#include <cmath>
#include <cstdint>

#include "control/config_error.hpp"
#include "control/dob.hpp"
#include "control/friction_compensator.hpp"
#include "control/math.hpp"
#include "control/pd_position_controller.hpp"
#include "control/pi_controller.hpp"
#include "control/reference_feedforward.hpp"
#include "control/scalar.hpp"
#include "control/velocity_estimator.hpp"

namespace tjc::control {

enum class Compensation : uint8_t { none, dob, friction };
enum class LoopMode : uint8_t { torque, position };

struct ControllerConfig {
  double period_s = 1e-3;
  Compensation compensation = Compensation::dob;
  double motor_counts_per_rev = 16384;  // quadrature counts per motor revolution
  double link_counts_per_rev = 524288;  // absolute link encoder, 19 bit
  // Encoder directions: counts falling as a positive drive torque turns the motor (and the link
  // with it). Folded into the counts' scale factors here and in app::JointTuning.
  bool motor_encoder_inverted = false;
  bool link_encoder_inverted = false;
  double max_motor_velocity_rad_s = 900;
  double motor_velocity_filter_s = 0.002;  // for the friction compensator
  double link_velocity_filter_s = 0.005;   // for the PD loop
  double torque_ref_limit_nm = 40.0;       // |tau_r| bound in both modes (joint side)
  PiConfig pi{};
  DobConfig dob{};
  PdConfig pd{};
  FrictionCompensatorConfig friction{};
  // With the DOB only: friction feed-forward from `friction`'s model (off by default).
  FrictionFeedforwardConfig friction_ff{};
  // Any compensation: the reference through a prefilter and the locked joint's nominal model
  // (2-DOF; off by default).
  ReferenceFeedforwardConfig reference_ff{};
};

// Rejects anything non-finite, out of range or inconsistent, naming the field.
ConfigError validate(const ControllerConfig& config) noexcept;

template <typename S>
struct ControlInput {
  S torque_ref_nm{};               // torque mode: joint torque reference
  S angle_ref_rad{};               // position mode: q_r
  S velocity_ref_rad_s{};          // position mode: q_r'
  S torque_ff_nm{};                // position mode: feed-forward added to the PD output
  S joint_torque_nm{};             // torque sensor
  S link_angle_rad{};              // q
  int32_t link_counts_delta = 0;   // link encoder increment over the last period
  int32_t motor_counts_delta = 0;  // motor encoder increment over the last period
  S applied_motor_torque_nm{};     // what the drive held over the last period
};

template <typename S>
struct ControlOutput {
  S motor_torque_nm{};  // tau_m command, within the PI output limits
  S torque_ref_nm{};    // tau_r the torque loop tracked
  S compensation_nm{};  // tau_e (DOB) or tau_F^ (friction), 0 for none; + u_ff (reference_ff)
  S link_velocity_rad_s{};
  S motor_velocity_rad_s{};  // the friction compensator's input: 0 with the other compensations
  bool output_saturated = false;
  bool torque_ref_limited = false;
  bool dob_saturated = false;
};

template <typename S>
class JointController {
 public:
  using Ops = ScalarOps<S>;

  // Rejects an invalid configuration (nothing changes then); the state starts afresh. `spring`:
  // the joint's gear and stiffness, for the friction feed-forward's reference velocity.
  ConfigError configure(const ControllerConfig& config, const SpringGear& spring = {}) noexcept {
    if (const ConfigError e = validate(config)) return e;
    if (const ConfigError e = validate(spring)) return e;
    if (config.reference_ff.enabled) {
      if (const ConfigError e = validate_reference_spring(spring, config.period_s)) return e;
    }
    compensation_ = config.compensation;
    torque_ref_limit_ = Ops::from_double(config.torque_ref_limit_nm);
    const double motor_rad_per_count = motor_sign(config) * 2.0 * kPi / config.motor_counts_per_rev;
    const double link_rad_per_count =
        (config.link_encoder_inverted ? -1.0 : 1.0) * 2.0 * kPi / config.link_counts_per_rev;
    pi_.configure(config.pi, config.period_s);
    pd_.configure(config.pd);
    friction_.configure(config.friction);
    feedforward_.configure(config.friction_ff, config.friction, spring, config.period_s);
    reference_.configure(design_reference_feedforward(
        config.reference_ff, config.dob.nominal_inertia_kg_m2,
        config.dob.nominal_damping_nm_s_per_rad, spring, config.period_s));
    path_ = path_of(config);
    reference_on_ = config.reference_ff.enabled;
    dob_.configure(config.dob, dob_signals(config));
    dob_.subtract_held(subtracts_held(path_));
    motor_velocity_.configure(motor_rad_per_count, config.period_s, config.motor_velocity_filter_s);
    link_velocity_.configure(link_rad_per_count, config.period_s, config.link_velocity_filter_s);
    configured_ = true;
    return {};
  }

  // Nothing the observer depends on differs: a controller going from `current` to `next` may keep
  // its observer, design and state (a converged estimate need not restart because, say, a gain
  // changed).
  static bool observer_unchanged(const ControllerConfig& next,
                                 const ControllerConfig& current) noexcept {
    // A feed-forward switched on or off changes what the observer takes out of its input.
    const bool next_ff = subtracts_held(path_of(next));
    const bool current_ff = subtracts_held(path_of(current));
    return next.dob == current.dob && dob_signals(next) == dob_signals(current) &&
           next_ff == current_ff;
  }

  // Takes over `prepared` (configured in another context: the observer's design is most of a
  // configuration's cost), keeping this controller's observer when `keep_observer`: copies only.
  void install(const JointController& prepared, bool keep_observer) noexcept {
    pi_ = prepared.pi_;
    pd_ = prepared.pd_;
    friction_ = prepared.friction_;
    feedforward_ = prepared.feedforward_;
    reference_ = prepared.reference_;
    if (!keep_observer) dob_ = prepared.dob_;
    motor_velocity_ = prepared.motor_velocity_;
    link_velocity_ = prepared.link_velocity_;
    torque_ref_limit_ = prepared.torque_ref_limit_;
    compensation_ = prepared.compensation_;
    path_ = prepared.path_;
    reference_on_ = prepared.reference_on_;
    configured_ = prepared.configured_;
  }

  bool configured() const noexcept { return configured_; }
  Compensation compensation() const noexcept { return compensation_; }

  // Bumpless start with `applied_torque` held by the motor: the observer as at rest, the loops
  // from there. The velocity estimators keep their state (they run whether the drive is on or not).
  void reset(S applied_torque) noexcept {
    dob_.reset(applied_torque);
    dob_.hold(S{});
    feedforward_.clear();
    reference_.clear();
    pi_.reset(compensation_ == Compensation::dob ? S{} : applied_torque);
  }
  // The drive comes back on after estimate() ran while it was off: the observer is live (it kept
  // running), and the torque loop restarts from the zero torque the drive held (bumpless). A few
  // stores: app::Joint calls it in the tick that turns the drive on.
  void resume() noexcept {
    pi_.reset_to_zero();
    feedforward_.clear();  // the drive held none, and the reference starts again from 0
    if (reference_on_) reference_.clear();  // a test, not its stores, when off
    dob_.hold(S{});
  }

  // One period. The inputs are finite: the caller checks what comes from outside (app::Joint:
  // integer sensors, setpoints checked when submitted, the drive's reply checked).
  ControlOutput<S> step(LoopMode mode, const ControlInput<S>& in) noexcept {
    ControlOutput<S> out;
    // Estimate (the motor velocity only for the friction compensator that uses it).
    out.link_velocity_rad_s = link_velocity_.update(in.link_counts_delta);
    // Reference.
    // The friction feed-forward's link velocity reference: none in torque mode. Chosen here, not
    // from `mode` after the observer's call: that would keep the mode in a register across it.
    S ff_velocity_ref{};
    S requested = in.torque_ref_nm;
    if (mode == LoopMode::position) {
      requested = pd_.step(in.angle_ref_rad, in.velocity_ref_rad_s, in.link_angle_rad,
                           out.link_velocity_rad_s) +
                  in.torque_ff_nm;
      ff_velocity_ref = in.velocity_ref_rad_s;
    }
    out.torque_ref_nm = clamp_symmetric(requested, torque_ref_limit_, out.torque_ref_limited);
    // Compensation; the DOB runs in every mode so it is converged when it is switched in. With
    // the friction feed-forward the observer sees the plant without it (it takes the held
    // feed-forward out of the applied torque), so it estimates what the feed-forward leaves.
    const S dob_estimate = dob_.update(in.applied_motor_torque_nm, in.motor_counts_delta);
    out.dob_saturated = dob_.saturated();
    // The paper's DOB first, tested alone: one compare with zero (Path::dob is 0).
    if (path_ == Path::dob) [[likely]] {
      out.compensation_nm = dob_estimate;
    } else if (path_ == Path::dob_friction_ff) {
      out.compensation_nm = with_feedforward(dob_estimate, out.torque_ref_nm, ff_velocity_ref);
    } else if (path_ == Path::friction) {
      out.motor_velocity_rad_s = motor_velocity_.update(in.motor_counts_delta);
      out.compensation_nm = friction_.compensation(out.motor_velocity_rad_s);
    } else if (path_ != Path::none) {  // the reference feed-forward (2-DOF), its PI included
      two_dof_step(out.torque_ref_nm, ff_velocity_ref, in.motor_counts_delta, in.joint_torque_nm,
                   dob_estimate);
      out.compensation_nm = two_dof_.compensation;
      out.motor_torque_nm = two_dof_.motor_torque;
      out.motor_velocity_rad_s = two_dof_.motor_velocity;
      out.output_saturated = two_dof_.saturated;
      return out;
    }
    // Torque loop.
    const PiOutput<S> pi = pi_.step(out.torque_ref_nm - in.joint_torque_nm, out.compensation_nm);
    out.motor_torque_nm = pi.total;
    out.output_saturated = pi.saturated;
    return out;
  }

 private:
  // The observer's estimate plus the friction feed-forward: out of line, the sum returned from
  // here (inline, or returning the feed-forward alone, it cost the default path registers).
  [[gnu::noinline]] S with_feedforward(S dob_estimate, S torque_ref, S link_velocity_ref) noexcept {
    const S ff =
        feedforward_.torque(feedforward_.reference_velocity(torque_ref, link_velocity_ref));
    dob_.hold(ff);  // the observer takes it out of the applied torque next period
    return dob_estimate + ff;
  }
  // The 2-DOF paths, out of line for the same reason, the torque loop included (the 1-DOF paths
  // keep theirs as it was): the reference through the prefilter and the nominal model, then the
  // compensation as on the 1-DOF path, and the PI on the prefiltered reference. The observer takes
  // the spring part of the feed-forward out of its input (and the friction feed-forward, when on).
  // Values in, the result in a member: nothing of the 1-DOF paths' locals escapes to memory.
  [[gnu::noinline]] void two_dof_step(S torque_ref, S link_velocity_ref, int32_t motor_counts,
                                      S joint_torque, S dob_estimate) noexcept {
    const S ff = reference_.step(torque_ref, link_velocity_ref);
    S compensation = ff;
    S motor_velocity{};
    switch (path_) {
      case Path::dob_2dof:
        dob_.hold(reference_.spring_part());
        compensation = ff + dob_estimate;
        break;
      case Path::dob_friction_ff_2dof: {
        // At the model's motor velocity for tau_f (the same motion, without a second filter).
        const S friction = feedforward_.torque(reference_.motor_velocity());
        dob_.hold(reference_.spring_part() + friction);
        compensation = ff + dob_estimate + friction;
        break;
      }
      case Path::friction_2dof:
        motor_velocity = motor_velocity_.update(motor_counts);
        compensation = ff + friction_.compensation(motor_velocity);
        break;
      default:
        break;
    }
    const PiOutput<S> pi = pi_.step(reference_.filtered() - joint_torque, compensation);
    two_dof_ = {compensation, pi.total, motor_velocity, pi.saturated};
  }

 public:
  // The drive is off: the estimators alone, the velocity estimators and the observer (their inputs
  // are integers and the torque the caller held, 0). The loops wait; resume() restarts them when
  // the drive comes on.
  ControlOutput<S> estimate(const ControlInput<S>& in) noexcept {
    ControlOutput<S> out;
    out.link_velocity_rad_s = link_velocity_.update(in.link_counts_delta);
    // The observer too (the motor torque held is 0 with the drive off): it is converged when the
    // drive comes on, estimating what loads the motor then, so resume() need not reset it.
    (void)dob_.update_unheld(in.applied_motor_torque_nm, in.motor_counts_delta);
    if (compensation_ == Compensation::friction) {
      out.motor_velocity_rad_s = motor_velocity_.update(in.motor_counts_delta);
    }
    return out;
  }

  S dob_estimate() const noexcept { return dob_.estimate(); }
  // The status of a step from what it returned, for a caller that keeps only the values (app::Joint
  // reads them when telemetry is read, not in the tick): a limited value is the limit itself, so
  // "at the limit" is the saturation flag (a value that lands exactly on it unlimited counts too).
  bool at_torque_ref_limit(S torque_ref) const noexcept {
    return !(torque_ref < torque_ref_limit_ && -torque_ref_limit_ < torque_ref);
  }
  bool at_output_limit(S motor_torque) const noexcept { return pi_.at_limit(motor_torque); }
  bool dob_saturated() const noexcept { return dob_.saturated(); }
  // The last step's compensation_nm, from the state it left (the same value, computed again).
  S compensation_nm() const noexcept {
    const S c = compensation_only();
    return reference_on_ ? c + reference_.last() : c;
  }

 private:
  S compensation_only() const noexcept {
    switch (compensation_) {
      case Compensation::dob:
        // The friction feed-forward held (0 without it); with the reference feed-forward the
        // observer holds its spring part too, which is not compensation.
        return dob_.estimate() +
               (reference_on_ ? dob_.held() - reference_.spring_part() : dob_.held());
      case Compensation::friction:
        return friction_.compensation(motor_velocity_.velocity());
      case Compensation::none:
        break;
    }
    return S{};
  }
  static double motor_sign(const ControllerConfig& config) noexcept {
    return config.motor_encoder_inverted ? -1.0 : 1.0;
  }
  // What step() runs: the compensation, with the DOB with or without the friction feed-forward;
  // the same four with the reference feed-forward (2-DOF), 4 further (path_of adds 4).
  enum class Path : uint8_t {
    dob,
    none,
    friction,
    dob_friction_ff,
    dob_2dof,
    none_2dof,
    friction_2dof,
    dob_friction_ff_2dof
  };
  static Path path_of(const ControllerConfig& config) noexcept {
    Path p = Path::none;
    switch (config.compensation) {
      case Compensation::dob:
        p = config.friction_ff.enabled ? Path::dob_friction_ff : Path::dob;
        break;
      case Compensation::friction:
        p = Path::friction;
        break;
      case Compensation::none:
        break;
    }
    if (!config.reference_ff.enabled) return p;
    return static_cast<Path>(static_cast<uint8_t>(p) + 4);
  }
  // The observer takes a held feed-forward out of the applied torque.
  static bool subtracts_held(Path p) noexcept {
    return p == Path::dob_friction_ff || p == Path::dob_2dof || p == Path::dob_friction_ff_2dof;
  }
  static DobSignals dob_signals(const ControllerConfig& config) noexcept {
    DobSignals signals;
    signals.period_s = config.period_s;
    // A signed scale: the observer's velocity branch is linear in it.
    signals.motor_rad_per_count = motor_sign(config) * 2.0 * kPi / config.motor_counts_per_rev;
    signals.max_motor_torque_nm =
        std::fmax(std::fabs(config.pi.output_min_nm), std::fabs(config.pi.output_max_nm));
    signals.max_counts_per_period =
        config.max_motor_velocity_rad_s * config.period_s / std::fabs(signals.motor_rad_per_count);
    return signals;
  }

  PiController<S> pi_;
  PdPositionController<S> pd_;
  FrictionCompensator<S> friction_;
  DisturbanceObserver<S> dob_;
  VelocityEstimator<S> motor_velocity_;
  VelocityEstimator<S> link_velocity_;
  S torque_ref_limit_{};
  Compensation compensation_ = Compensation::dob;
  bool configured_ = false;
  Path path_ = Path::dob;
  bool reference_on_ = false;
  FrictionFeedforward<S> feedforward_;  // last: see app::Joint's member order
  ReferenceFeedforward<S> reference_;
  struct TwoDofResult {
    S compensation, motor_torque, motor_velocity;
    bool saturated;
  };
  TwoDofResult two_dof_{};  // two_dof_step()'s
};

}  // namespace tjc::control
