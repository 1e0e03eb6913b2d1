// The joint's side of the parameter table: which JointConfig field each parameter id of the spec
// is, and its 32-bit wire value. One binding per field (with_joint_field) serves reads, writes and
// the list of stored parameters, so a field cannot be readable but not writable or stored.
// Parameters the CAN endpoint owns (node id, telemetry rates, raw stream, counters) are in
// can_endpoint.hpp.
#pragma once

#include <cstdint>

#include "app/joint_config.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

namespace param_detail {

using protocol::ParamId;

// Calls f(field) for the JointConfig field bound to `id`; false if `id` is not a joint field.
template <class Config, class F>
constexpr bool with_joint_field(Config& c, uint16_t id, F&& f) noexcept {
  switch (static_cast<ParamId>(id)) {
    case ParamId::compensation:
      f(c.control.compensation);
      return true;
    case ParamId::torque_ref_limit_nm:
      f(c.control.torque_ref_limit_nm);
      return true;
    case ParamId::pi_kp:
      f(c.control.pi.kp);
      return true;
    case ParamId::pi_ki:
      f(c.control.pi.ki);
      return true;
    case ParamId::pi_output_min_nm:
      f(c.control.pi.output_min_nm);
      return true;
    case ParamId::pi_output_max_nm:
      f(c.control.pi.output_max_nm);
      return true;
    case ParamId::dob_nominal_inertia_kg_m2:
      f(c.control.dob.nominal_inertia_kg_m2);
      return true;
    case ParamId::dob_nominal_damping_nm_s_per_rad:
      f(c.control.dob.nominal_damping_nm_s_per_rad);
      return true;
    case ParamId::dob_filter_time_constant_s:
      f(c.control.dob.filter_time_constant_s);
      return true;
    case ParamId::dob_estimate_limit_nm:
      f(c.control.dob.estimate_limit_nm);
      return true;
    case ParamId::pd_kp_nm_per_rad:
      f(c.control.pd.kp_nm_per_rad);
      return true;
    case ParamId::pd_kd_nm_s_per_rad:
      f(c.control.pd.kd_nm_s_per_rad);
      return true;
    case ParamId::gravity_torque_nm:
      f(c.control.pd.gravity_torque_nm);
      return true;
    case ParamId::max_joint_torque_nm:
      f(c.limits.max_joint_torque_nm);
      return true;
    case ParamId::max_link_velocity_rad_s:
      f(c.limits.max_link_velocity_rad_s);
      return true;
    case ParamId::min_angle_rad:
      f(c.limits.min_angle_rad);
      return true;
    case ParamId::max_angle_rad:
      f(c.limits.max_angle_rad);
      return true;
    case ParamId::angle_margin_rad:
      f(c.limits.angle_margin_rad);
      return true;
    case ParamId::torque_sensor_offset_code:
      f(c.torque_sensor.offset_code);
      return true;
    case ParamId::torque_sensor_nm_per_code:
      f(c.torque_sensor.nm_per_code);
      return true;
    case ParamId::command_timeout_s:
      f(c.safety.command_timeout_s);
      return true;
    case ParamId::command_timeout_reaction:
      f(c.safety.command_timeout_reaction);
      return true;
    case ParamId::heartbeat_timeout_s:
      f(c.safety.heartbeat_timeout_s);
      return true;
    case ParamId::heartbeat_reaction:
      f(c.safety.heartbeat_reaction);
      return true;
    case ParamId::limit_fault_reaction:
      f(c.safety.limit_fault_reaction);
      return true;
    case ParamId::damping_nm_s_per_rad:
      f(c.safety.damping_nm_s_per_rad);
      return true;
    case ParamId::quick_stop_hold_velocity_rad_s:
      f(c.safety.quick_stop_hold_velocity_rad_s);
      return true;
    case ParamId::joint_stiffness_nm_per_rad:
      f(c.model.stiffness_nm_per_rad);
      return true;
    case ParamId::joint_damping_nm_s_per_rad:
      f(c.model.damping_nm_s_per_rad);
      return true;
    case ParamId::gear_ratio:
      f(c.model.gear_ratio);
      return true;
    case ParamId::friction_coulomb_nm:
      f(c.control.friction.coulomb_nm);
      return true;
    case ParamId::friction_viscous_nm_s_per_rad:
      f(c.control.friction.viscous_nm_s_per_rad);
      return true;
    case ParamId::friction_tanh_sharpness_s_per_rad:
      f(c.control.friction.tanh_sharpness_s_per_rad);
      return true;
    case ParamId::friction_feedforward:
      f(c.control.friction_ff.enabled);
      return true;
    case ParamId::friction_ff_velocity_band_rad_s:
      f(c.control.friction_ff.velocity_band_rad_s);
      return true;
    case ParamId::reference_feedforward:
      f(c.control.reference_ff.enabled);
      return true;
    case ParamId::reference_prefilter_s:
      f(c.control.reference_ff.prefilter_time_constant_s);
      return true;
    case ParamId::motor_encoder_inverted:
      f(c.control.motor_encoder_inverted);
      return true;
    case ParamId::link_encoder_inverted:
      f(c.control.link_encoder_inverted);
      return true;
    case ParamId::torque_sensor_inverted:
      f(c.torque_sensor.inverted);
      return true;
    case ParamId::link_zero_offset_rad:
      f(c.link.zero_offset_rad);
      return true;
    case ParamId::following_error_reaction:
      f(c.safety.following_error_reaction);
      return true;
    case ParamId::dob_fault_reaction:
      f(c.safety.dob_fault_reaction);
      return true;
    case ParamId::bus_off_reaction:
      f(c.safety.bus_off_reaction);
      return true;
    case ParamId::deflection_mismatch_nm:
      f(c.detection.deflection_mismatch_nm);
      return true;
    case ParamId::deflection_mismatch_time_s:
      f(c.detection.deflection_mismatch_time_s);
      return true;
    case ParamId::torque_stuck_change_nm:
      f(c.detection.torque_stuck_change_nm);
      return true;
    case ParamId::torque_stuck_time_s:
      f(c.detection.torque_stuck_time_s);
      return true;
    case ParamId::torque_noise_limit_nm:
      f(c.detection.torque_noise_limit_nm);
      return true;
    case ParamId::encoder_deflection_limit_nm:
      f(c.detection.encoder_deflection_limit_nm);
      return true;
    case ParamId::following_error_rad:
      f(c.detection.following_error_rad);
      return true;
    case ParamId::following_error_time_s:
      f(c.detection.following_error_time_s);
      return true;
    case ParamId::dob_fault_limit_nm:
      f(c.detection.dob_fault_limit_nm);
      return true;
    case ParamId::dob_fault_time_s:
      f(c.detection.dob_fault_time_s);
      return true;
    case ParamId::deflection_drift_nm:
      f(c.detection.deflection_drift_nm);
      return true;
    case ParamId::torque_gain_drift:
      f(c.detection.torque_gain_drift);
      return true;
    default:
      break;
  }
  return false;
}

// Field <-> wire bits. Float parameters travel as float32: a double field reads back as the
// float nearest it, and a write stores exactly the float the host sent.
constexpr uint32_t to_bits(double v) noexcept {
  return protocol::param_bits(static_cast<float>(v));
}
constexpr uint32_t to_bits(int32_t v) noexcept {
  return protocol::param_bits(v);
}
constexpr uint32_t to_bits(bool v) noexcept {
  return v ? 1u : 0u;
}
template <class E>
requires std::is_enum_v<E>
constexpr uint32_t to_bits(E v) noexcept {
  return static_cast<uint32_t>(v);
}

constexpr void from_bits(double& field, uint32_t bits) noexcept {
  field = static_cast<double>(protocol::param_float(bits));
}
constexpr void from_bits(int32_t& field, uint32_t bits) noexcept {
  field = protocol::param_int(bits);
}
constexpr void from_bits(bool& field, uint32_t bits) noexcept {
  field = bits != 0;  // the spec range (0..1) was checked before
}
template <class E>
requires std::is_enum_v<E>
constexpr void from_bits(E& field, uint32_t bits) noexcept {
  field = static_cast<E>(bits);  // the spec range (0..2) was checked before
}

}  // namespace param_detail

// True if `id` is one of the joint's configuration parameters.
constexpr bool is_joint_parameter(uint16_t id) noexcept {
  JointConfig probe{};
  return param_detail::with_joint_field(probe, id, [](auto&) {});
}

// The wire value of a joint parameter; false if `id` is not one.
constexpr bool read_joint_parameter(const JointConfig& c, uint16_t id, uint32_t& bits) noexcept {
  return param_detail::with_joint_field(
      c, id, [&](const auto& field) { bits = param_detail::to_bits(field); });
}

// `config` with one parameter changed. The write must already have passed
// protocol::check_param_write (id, access, type, range); consistency is validate()'s job.
constexpr bool write_joint_parameter(JointConfig& c, uint16_t id, uint32_t bits) noexcept {
  return param_detail::with_joint_field(c, id,
                                        [&](auto& field) { param_detail::from_bits(field, bits); });
}

}  // namespace tjc::app
