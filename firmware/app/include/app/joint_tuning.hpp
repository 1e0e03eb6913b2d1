// What a joint configuration gives the control tick, in the tick's units (coefficients in S,
// thresholds in counts and ticks, each fault's reaction), so that each check in the tick is a
// comparison or two. Computed off the tick (soft double on the M4F), copied in by app::Joint.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app/fault_table.hpp"
#include "app/joint_behaviour.hpp"
#include "app/joint_config.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"

namespace tjc::app {

// Everything a configuration gives the tick, in the tick's units: prepared off the tick for a
// parameter write (Joint::prepare()), copied in at a tick boundary (Joint::install()).
template <typename S>
struct JointTuning {
  control::CoefOf<S> link_rad_per_count{};
  control::CoefOf<S> nm_per_code{};
  control::CoefOf<S> damping{};
  float motor_rad_per_count_f = 0;
  S max_torque{}, max_velocity{}, hold_velocity{};
  // Integer ranges (integer_ranges).
  int32_t link_cpr = 1, link_half_cpr = 0;
  // The link zero in the tick's link counts (LinkCalibration): subtracted from the absolute
  // reading once, when the tick takes its reference (Joint::start) or the zero changes.
  int32_t link_zero_counts = 0;
  uint32_t torque_code_bias = 0, torque_code_span = 0;
  uint32_t min_link_counts = 0, link_counts_span = 0;
  uint32_t command_timeout_ticks = UINT32_MAX;
  uint32_t heartbeat_timeout_ticks = UINT32_MAX;
  // Fault checks (fault_checks).
  std::array<Reaction, kFaultCount> reaction_of{};
  std::array<behaviour::Behaviour, kFaultCount>
      fault_start{};  // behaviour::fault_rule(reaction_of[i])
  control::CoefOf<S> ks_per_motor_count{}, ks_per_link_count{}, kd_over_ks_period{}, noise_alpha{};
  S mismatch_nm{}, stuck_change_nm{}, noise_limit_nm{}, noise_clip_nm{}, encoder_spring_limit_nm{};
  S following_error_rad{}, dob_limit_nm{}, dob_estimate_limit{};
  control::CoefOf<S> inv_gear_ratio{};
  uint16_t mismatch_ticks = 1, stuck_ticks = 1, following_ticks = 1, dob_ticks = 1;
  uint32_t motor_jump_counts = 1, link_jump_counts = 1;
  uint32_t overspeed_counts = 1;
  uint32_t period_us = 1000, overrun_us = 1500;
  S setpoint_torque{}, setpoint_min_angle{}, setpoint_max_angle{}, setpoint_velocity{};
};

namespace tuning_detail {

// The encoders' and the sensor's directions, as the signs of their scale factors: the tick
// multiplies by these anyway, so a direction costs it nothing.
inline double motor_sign(const JointConfig& c) noexcept {
  return c.control.motor_encoder_inverted ? -1.0 : 1.0;
}
inline double link_sign(const JointConfig& c) noexcept {
  return c.control.link_encoder_inverted ? -1.0 : 1.0;
}
inline double torque_sign(const JointConfig& c) noexcept {
  return c.torque_sensor.inverted ? -1.0 : 1.0;
}

inline uint32_t ticks_for(double seconds, double period_s) noexcept {
  return seconds > 0.0 ? static_cast<uint32_t>(seconds / period_s + 0.5) : 0u;
}

// 0 s disables the timeout: an age no tick count exceeds.
inline uint32_t timeout_ticks(double seconds, double period_s) noexcept {
  const uint32_t t = ticks_for(seconds, period_s);
  return t > 0 ? t : UINT32_MAX;
}

template <typename S>
S threshold(double v) noexcept {
  using Ops = control::ScalarOps<S>;
  if (v > 0.0) return Ops::from_double(v);
  if constexpr (Ops::kIsFloatingPoint) {
    return std::numeric_limits<S>::infinity();
  } else {
    return S::max();
  }
}

inline uint16_t at_least_one_tick(double seconds, double period_s) noexcept {
  const uint32_t t = ticks_for(seconds, period_s);
  return t < 1 ? uint16_t{1} : (t > 0xFFFF ? uint16_t{0xFFFF} : static_cast<uint16_t>(t));
}

// The fault checks' thresholds in the tick's units (counts, ticks, S), so that each check in the
// tick is a comparison or two.
template <typename S>
void fault_checks(const JointConfig& config, JointTuning<S>& t) noexcept {
  using Ops = control::ScalarOps<S>;
  const double two_pi = 2.0 * control::kPi;
  const double period = config.control.period_s;
  const JointModel& m = config.model;
  const FaultDetectionConfig& d = config.detection;
  t.period_us = period_us_of(period);
  t.overrun_us = t.period_us + t.period_us / 2;
  t.ks_per_motor_count = Ops::coef(motor_sign(config) * m.stiffness_nm_per_rad * two_pi /
                                   (config.control.motor_counts_per_rev * m.gear_ratio));
  t.ks_per_link_count = Ops::coef(link_sign(config) * m.stiffness_nm_per_rad * two_pi /
                                  config.control.link_counts_per_rev);
  t.kd_over_ks_period = Ops::coef(m.damping_nm_s_per_rad / (m.stiffness_nm_per_rad * period));
  t.noise_alpha = Ops::coef(0.25);
  // A threshold of 0 disables its check: it becomes one no value exceeds, so that the tick
  // compares once.
  t.mismatch_nm = threshold<S>(d.deflection_mismatch_nm);
  t.mismatch_ticks = at_least_one_tick(d.deflection_mismatch_time_s, period);
  t.stuck_change_nm = threshold<S>(d.torque_stuck_change_nm);
  t.stuck_ticks = at_least_one_tick(d.torque_stuck_time_s, period);
  t.noise_limit_nm = threshold<S>(d.torque_noise_limit_nm);
  t.noise_clip_nm = Ops::from_double(2.0 * d.torque_noise_limit_nm);
  t.encoder_spring_limit_nm = threshold<S>(d.encoder_deflection_limit_nm);
  t.following_error_rad = threshold<S>(d.following_error_rad);
  t.following_ticks = at_least_one_tick(d.following_error_time_s, period);
  t.dob_limit_nm = threshold<S>(d.dob_fault_limit_nm);
  t.dob_estimate_limit = Ops::from_double(config.control.dob.estimate_limit_nm);
  t.inv_gear_ratio = Ops::coef(1.0 / m.gear_ratio);
  t.dob_ticks = at_least_one_tick(d.dob_fault_time_s, period);
  // Largest motor acceleration: (|drive limit| + max joint torque / n) / Jm^ (Jm^ errs low, so
  // this errs high), twice that as the margin, over one period squared, in counts.
  const double drive_max = config.control.pi.output_max_nm > -config.control.pi.output_min_nm
                               ? config.control.pi.output_max_nm
                               : -config.control.pi.output_min_nm;
  const double motor_accel = (drive_max + config.limits.max_joint_torque_nm / m.gear_ratio) /
                             config.control.dob.nominal_inertia_kg_m2;
  const double motor_jump =
      2.0 * motor_accel * period * period * config.control.motor_counts_per_rev / two_pi;
  const double link_jump = 2.0 * config.limits.max_link_velocity_rad_s * period *
                           config.control.link_counts_per_rev / two_pi;
  const double overspeed = 1.1 * config.limits.max_link_velocity_rad_s * period *
                           config.control.link_counts_per_rev / two_pi;
  t.overspeed_counts =
      overspeed < 1.0 ? 1u
                      : (overspeed > 1e9 ? 1'000'000'000u : static_cast<uint32_t>(overspeed + 1.0));
  t.motor_jump_counts =
      motor_jump < 1.0
          ? 1u
          : (motor_jump > 1e9 ? 1'000'000'000u : static_cast<uint32_t>(motor_jump + 1.0));
  t.link_jump_counts =
      link_jump < 1.0 ? 1u
                      : (link_jump > 1e9 ? 1'000'000'000u : static_cast<uint32_t>(link_jump + 1.0));
  // tick_body tests the link jump only beyond the over-speed increment (2x vs 1.1x the limit).
  if (t.link_jump_counts < t.overspeed_counts) t.link_jump_counts = t.overspeed_counts;
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    t.reaction_of[i] = reaction_of(config.safety, kFaultTable[i].reaction);
    t.fault_start[i] = behaviour::fault_rule(t.reaction_of[i]);
  }
}

// The HAL's encoder and converter ranges and the angle limits in link counts, for the tick's
// integer range checks and the link wrap.
template <typename S>
void integer_ranges(const JointConfig& config, int32_t link_cpr, int32_t torque_full_scale,
                    JointTuning<S>& t) noexcept {
  t.link_cpr = link_cpr;
  t.link_half_cpr = t.link_cpr / 2;
  // Valid codes are -(fs - 1) .. fs - 1; a full scale below 1 leaves only 0.
  const int32_t fs = torque_full_scale;
  const uint32_t valid_max = fs > 1 ? static_cast<uint32_t>(fs) - 1u : 0u;
  t.torque_code_bias = valid_max;
  t.torque_code_span = 2u * valid_max;
  // The angle limits with their margin, rounded inwards to whole counts (at least one count).
  // An inverted link encoder counts the other way: the limits swap ends.
  const double rad_per_count = 2.0 * control::kPi / config.control.link_counts_per_rev;
  const auto to_counts = [](double c) {
    return c < -2147483648.0 ? INT32_MIN : (c > 2147483647.0 ? INT32_MAX : static_cast<int32_t>(c));
  };
  const double sign = link_sign(config);
  const double low_rad = config.limits.min_angle_rad - config.limits.angle_margin_rad;
  const double high_rad = config.limits.max_angle_rad + config.limits.angle_margin_rad;
  const int32_t lo = to_counts(std::ceil((sign > 0 ? low_rad : -high_rad) / rad_per_count));
  int32_t hi = to_counts(std::floor((sign > 0 ? high_rad : -low_rad) / rad_per_count));
  if (hi < lo) hi = lo;
  t.min_link_counts = static_cast<uint32_t>(lo);
  t.link_counts_span = static_cast<uint32_t>(hi) - static_cast<uint32_t>(lo);
  // q = sign rad_per_count (raw counts - sign zero counts); |offset| <= 2 pi (validate()).
  t.link_zero_counts =
      static_cast<int32_t>(sign * std::nearbyint(config.link.zero_offset_rad / rad_per_count));
}

}  // namespace tuning_detail

// The tuning of a configuration (validated) for a HAL with these encoder and converter ranges.
template <typename S>
void compute_tuning(const JointConfig& config, int32_t link_cpr, int32_t torque_full_scale,
                    JointTuning<S>& t) noexcept {
  using Ops = control::ScalarOps<S>;
  const double two_pi = 2.0 * control::kPi;
  using tuning_detail::link_sign, tuning_detail::motor_sign, tuning_detail::torque_sign;
  t.link_rad_per_count = Ops::coef(link_sign(config) * two_pi / config.control.link_counts_per_rev);
  t.motor_rad_per_count_f =
      static_cast<float>(motor_sign(config) * two_pi / config.control.motor_counts_per_rev);
  t.nm_per_code = Ops::coef(torque_sign(config) * config.torque_sensor.nm_per_code);
  t.max_torque = Ops::from_double(config.limits.max_joint_torque_nm);
  t.max_velocity = Ops::from_double(config.limits.max_link_velocity_rad_s);
  tuning_detail::integer_ranges(config, link_cpr, torque_full_scale, t);
  t.setpoint_torque = Ops::from_double(config.control.torque_ref_limit_nm);
  t.setpoint_min_angle = Ops::from_double(config.limits.min_angle_rad);
  t.setpoint_max_angle = Ops::from_double(config.limits.max_angle_rad);
  t.setpoint_velocity = Ops::from_double(config.limits.max_link_velocity_rad_s);
  t.damping = Ops::coef(config.safety.damping_nm_s_per_rad);
  t.hold_velocity = Ops::from_double(config.safety.quick_stop_hold_velocity_rad_s);
  const double period = config.control.period_s;
  t.command_timeout_ticks = tuning_detail::timeout_ticks(config.safety.command_timeout_s, period);
  t.heartbeat_timeout_ticks =
      tuning_detail::timeout_ticks(config.safety.heartbeat_timeout_s, period);
  tuning_detail::fault_checks(config, t);
}

}  // namespace tjc::app
