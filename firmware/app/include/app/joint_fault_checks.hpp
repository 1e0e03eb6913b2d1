// The joint's fault checks that keep state across ticks (fault_table.hpp): the sensor
// consistency checks (spring model, noise, stuck, encoders) and the control checks (following
// error, observer bound), with their "N ticks in a row" streaks and the signals FaultMonitor
// shows. Owned by the Joint and called from its tick, inlined there: no virtuals, no state
// beyond what the checks need. Raising and latching what they return stays with the Joint (the
// reaction changes its state machine).
#pragma once

#include <cmath>
#include <cstdint>

#include "app/fault_table.hpp"
#include "app/joint_tuning.hpp"
#include "app/joint_types.hpp"
#include "control/joint_controller.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::app {

template <typename S>
class FaultChecks {
 public:
  using Ops = control::ScalarOps<S>;
  using Tuning = JointTuning<S>;

  // After a configuration: no streak before the next tick (the "in a row" checks count it as
  // their first), no signals.
  void restart(uint32_t tick) noexcept {
    signals_ = Signals{};
    mismatch_clear_tick_ = following_clear_tick_ = dob_clear_tick_ = tick - 1u;
  }
  // A new spring model (a parameter write): zeroed against the sensor at the next tick.
  void rezero() noexcept { model_zeroed_ = false; }
  int32_t last_torque_code() const noexcept { return last_torque_code_; }
  // What CalibrationDrift reads (under the Joint's sequence count, off the tick).
  float residual_f() const noexcept { return Ops::to_float(signals_.residual); }
  float spring_f() const noexcept { return Ops::to_float(signals_.spring); }
  uint32_t zero_count() const noexcept { return zero_count_; }

  FaultMonitor monitor() const noexcept {
    FaultMonitor m;
    m.residual_nm = Ops::to_float(signals_.residual);
    m.spring_torque_nm = Ops::to_float(signals_.spring);
    m.noise_nm = Ops::to_float(noise_level_);
    m.following_error_rad = Ops::to_float(signals_.following_error);
    m.dob_excess_nm = Ops::to_float(signals_.dob_excess);
    m.motor_step_counts = magnitude(signals_.motor_change);
    m.link_step_counts = magnitude(signals_.link_delta);
    return m;
  }

  // The sensor consistency checks (fault_table.hpp): torque sensor against the spring deflection
  // the two encoders see, stuck and noise, encoder slip and disagreement. Per tick: two
  // integer-times-coefficient products, one multiply-add and a few comparisons.
  // `tick`: the ticks before this one; `motor_counts`, `link_counts`: the multi-turn counts.
  uint32_t check_sensors(const Tuning& tuning, uint32_t tick, const control::ControlInput<S>& in,
                         int32_t motor_counts, int32_t link_counts, int32_t torque_code,
                         int32_t motor_delta, int32_t link_delta) noexcept {
    uint32_t f = 0;
    const S spring_raw = Ops::scale_int(motor_counts, tuning.ks_per_motor_count) -
                         Ops::scale_int(link_counts, tuning.ks_per_link_count);
    if (!model_zeroed_) {  // boot or new model: the deflection now is what the sensor reads
      spring_zero_ = spring_raw - in.joint_torque_nm;
      last_spring_ = spring_raw - spring_zero_;
      last_residual_ = S{};
      noise_level_ = S{};
      spring_at_code_change_ = last_spring_;
      last_torque_code_ = torque_code;
      code_change_tick_ = tick;
      mismatch_clear_tick_ = tick - 1u;  // this tick is the first that counts
      last_motor_delta_ = motor_delta;
      model_zeroed_ = true;
      ++zero_count_;
    }
    const S spring = spring_raw - spring_zero_;
    const S model = spring + (spring - last_spring_) * tuning.kd_over_ks_period;
    last_spring_ = spring;
    const S residual = in.joint_torque_nm - model;
    // Deflection mismatch: the sensor against the spring model, for tuning.mismatch_ticks in a
    // row.
    if (tuning.mismatch_nm < abs(residual)) {
      if (tick - mismatch_clear_tick_ >= tuning.mismatch_ticks) f |= kFaultDeflectionMismatch;
    } else {
      mismatch_clear_tick_ = tick;
    }
    // Noise: the mean tick-to-tick change of the residual (the model follows the real torque, so
    // what is left is the sensor's own noise).
    // Each step counts at most 2x the limit: one outlier (an impact, a glitch) moves the level by
    // at most half the limit, sustained noise beyond the limit gets there in three ticks.
    const S step = abs(residual - last_residual_);
    last_residual_ = residual;
    noise_level_ = noise_level_ +
                   ((tuning.noise_clip_nm < step ? tuning.noise_clip_nm : step) - noise_level_) *
                       tuning.noise_alpha;
    if (tuning.noise_limit_nm < noise_level_) f |= kFaultTorqueSensorNoise;
    // Stuck: the code frozen while the modelled joint torque moved.
    // The code's age is the tick count since it changed (wraps after 49 days at 1 kHz: a code
    // frozen that long while the model moved latched the fault long before).
    if (torque_code == last_torque_code_) {
      if (tick - code_change_tick_ >= tuning.stuck_ticks &&
          tuning.stuck_change_nm < abs(model - spring_at_code_change_)) {
        f |= kFaultTorqueSensorStuck;
      }
    } else {
      code_change_tick_ = tick;
      spring_at_code_change_ = model;
      last_torque_code_ = torque_code;
    }
    // Encoders: an increment no motion can make in one tick (slip, a glitch), or a deflection
    // beyond the spring's range (the two encoders disagree).
    // Motor: the change of the increment (an acceleration) beyond what the drive's largest torque
    // and the joint's largest reaction can give the motor's inertia. Link: an increment beyond
    // twice the over-speed limit (tested with the raw over-speed in Joint::tick_body).
    const int32_t motor_change = motor_delta - last_motor_delta_;
    last_motor_delta_ = motor_delta;
    if (beyond(motor_change, tuning.motor_jump_counts) ||
        tuning.encoder_spring_limit_nm < abs(spring)) {
      f |= kFaultEncoderMismatch;
    }
    signals_.residual = residual;
    signals_.spring = spring;
    signals_.motor_change = motor_change;  // monitor() shows the magnitudes
    signals_.link_delta = link_delta;
    return f;
  }

  // Following error (position mode) and the DOB bound (drive on), each for N ticks in a row.
  // `position_enabled`: enabled in position mode; `controller`: the joint's, for its observer.
  uint32_t check_control(const Tuning& tuning, uint32_t tick, bool position_enabled, bool drive_on,
                         const control::ControlInput<S>& in,
                         const control::JointController<S>& controller) noexcept {
    uint32_t f = 0;
    S error{};
    if (position_enabled) {
      error = abs(in.angle_ref_rad - in.link_angle_rad);
      if (tuning.following_error_rad < error) {
        if (tick - following_clear_tick_ >= tuning.following_ticks) f |= kFaultFollowingError;
      } else {
        following_clear_tick_ = tick;
      }
    } else {
      following_clear_tick_ = tick;
    }
    signals_.following_error = error;
    if (drive_on) {
      // tau_e estimates everything on the motor beyond its inertia, the joint torque's reaction
      // tau / n included: what is left after that (measured) part, within the observer's own
      // bound, is the load nobody commanded.
      bool beyond = false;  // the observer's bound caps the part it can explain
      const S reaction = control::clamp_symmetric(in.joint_torque_nm * tuning.inv_gear_ratio,
                                                  tuning.dob_estimate_limit, beyond);
      const S estimate = abs(controller.dob_estimate() - reaction);
      signals_.dob_excess = estimate;
      if (tuning.dob_limit_nm < estimate) {
        if (tick - dob_clear_tick_ >= tuning.dob_ticks) f |= kFaultDobBound;
      } else {
        dob_clear_tick_ = tick;
      }
    } else {
      dob_clear_tick_ = tick;
      signals_.dob_excess = S{};
    }
    return f;
  }

  static S abs(S v) noexcept {
    if constexpr (Ops::kIsFloatingPoint) {
      return std::fabs(v);
    } else {
      return v < S{} ? -v : v;
    }
  }

  // |x| > limit (limit < 2^31), as one unsigned compare: x + limit wraps above 2 limit when
  // x < -limit. Kept for the fault tick's budget (the plain two-sided test measured more there).
  static bool beyond(int32_t x, uint32_t limit) noexcept {
    return static_cast<uint32_t>(x) + limit > 2u * limit;
  }
  static int32_t magnitude(int32_t x) noexcept {
    return x < 0 ? static_cast<int32_t>(0u - static_cast<uint32_t>(x)) : x;
  }

 private:
  S spring_zero_{}, last_spring_{}, last_residual_{}, noise_level_{}, spring_at_code_change_{};
  int32_t last_motor_delta_ = 0;
  int32_t last_torque_code_ = 0;
  uint32_t code_change_tick_ = 0;  // the tick count when the torque code last changed
  // "For N ticks in a row": the last tick the condition did not hold (the tick count, which
  // counts the ticks before this one); the streak is the tick count minus it. One store per tick
  // while the condition does not hold, no counter to saturate.
  uint32_t mismatch_clear_tick_ = 0, following_clear_tick_ = 0, dob_clear_tick_ = 0;
  uint32_t zero_count_ = 0;  // spring zeroings so far: CalibrationDrift starts over at each
  bool model_zeroed_ = false;
  struct Signals {  // FaultMonitor's, in S
    S residual{}, spring{}, following_error{}, dob_excess{};
    int32_t motor_change = 0, link_delta = 0;
  };
  Signals signals_{};
};

// The slow rule of deflection_mismatch (fault_table.hpp): the torque sensor's calibration drifting
// after the spring model was zeroed against it. Over an exponential window (0.5 s) it keeps the
// mean residual r (sensor - spring model) and the regression of r on the spring torque s, both
// low-passed (30 ms) first: an offset drift moves the mean, a gain error shows as a slope once
// the joint moves (s's standard deviation above 1.4 Nm: below it the model's own high-frequency
// error shows as slopes of ~0.03 in a chirp; above it, under 0.004 in every scenario). Too small
// for the fast rule (2 Nm), too slow to need the tick: it runs in the main loop
// (Joint::background), once per tick, in float, and costs the tick nothing.
class CalibrationDrift {
 public:
  struct Sample {
    uint32_t tick = 0, zero_count = 0;
    float residual = 0, spring = 0;
    float drift_nm = 0, gain_drift = 0, alpha = 0, filter_alpha = 0;  // JointTuning's
  };
  // kFaultDeflectionMismatch when a limit is exceeded, else 0. A sample of the tick already seen
  // changes nothing; a new spring zero starts the window over.
  uint16_t update(const Sample& s) noexcept {
    if (s.tick == last_tick_) return 0;
    last_tick_ = s.tick;
    if (s.zero_count != zero_count_ || count_ == 0) {
      zero_count_ = s.zero_count;
      mean_r_ = mean_s_ = mean_ss_ = mean_rs_ = 0.0f;
      r_ = s.residual;
      s_ = s.spring;
      count_ = 1;  // the window fills from here: weights 1, 1/2, 1/3 ... down to alpha
    }
    const float w =
        1.0f / static_cast<float>(count_) > s.alpha ? 1.0f / static_cast<float>(count_) : s.alpha;
    if (count_ < 0xFFFF) ++count_;
    r_ += (s.residual - r_) * s.filter_alpha;
    s_ += (s.spring - s_) * s.filter_alpha;
    mean_r_ += (r_ - mean_r_) * w;
    mean_s_ += (s_ - mean_s_) * w;
    mean_ss_ += (s_ * s_ - mean_ss_) * w;
    mean_rs_ += (r_ * s_ - mean_rs_) * w;
    // A full window before judging: the first samples are too few to average the noise.
    if (static_cast<float>(count_) * s.alpha < 1.0f) return 0;
    const float mean_r = mean_r_ < 0.0f ? -mean_r_ : mean_r_;
    if (s.drift_nm > 0.0f && mean_r > s.drift_nm) return kFaultDeflectionMismatch;
    const float var_s = mean_ss_ - mean_s_ * mean_s_;
    if (s.gain_drift > 0.0f && var_s > kMinSpringVariance) {
      const float slope = (mean_rs_ - mean_r_ * mean_s_) / var_s;
      if ((slope < 0.0f ? -slope : slope) > s.gain_drift) return kFaultDeflectionMismatch;
    }
    return 0;
  }

 private:
  static constexpr float kMinSpringVariance = 2.0f;  // (1.4 Nm)^2: the joint moves
  float r_ = 0, s_ = 0;                              // low-passed
  float mean_r_ = 0, mean_s_ = 0, mean_ss_ = 0, mean_rs_ = 0;
  uint32_t last_tick_ = UINT32_MAX, zero_count_ = 0, count_ = 0;
};

}  // namespace tjc::app
