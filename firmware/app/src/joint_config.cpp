#include "app/joint_config.hpp"

#include <tuple>
#include <utility>

namespace tjc::app {

using control::check_range;
using control::ConfigError;

ConfigError validate(const JointConfig& c) noexcept {
  if (auto e = control::validate(c.control)) return e;
  if (auto e = check_range("torque_sensor.nm_per_code", c.torque_sensor.nm_per_code, 1e-9, 1.0,
                           "1e-9..1 Nm per code (> 0)")) {
    return e;
  }
  const JointLimits& l = c.limits;
  if (auto e = check_range("limits.max_joint_torque_nm", l.max_joint_torque_nm, 1e-3, 1e4,
                           "1e-3..1e4 Nm")) {
    return e;
  }
  if (auto e = check_range("limits.max_link_velocity_rad_s", l.max_link_velocity_rad_s, 1e-3, 1e3,
                           "1e-3..1e3 rad/s")) {
    return e;
  }
  if (auto e = check_range("limits.min_angle_rad", l.min_angle_rad, -1e4, 1e4, "-1e4..1e4 rad")) {
    return e;
  }
  if (auto e = check_range("limits.max_angle_rad", l.max_angle_rad, -1e4, 1e4, "-1e4..1e4 rad")) {
    return e;
  }
  if (l.max_angle_rad <= l.min_angle_rad) {
    return {"limits.max_angle_rad", "greater than limits.min_angle_rad", l.max_angle_rad};
  }
  if (auto e = check_range("limits.angle_margin_rad", l.angle_margin_rad, 0.0, 10.0, "0..10 rad")) {
    return e;
  }
  const SafetyConfig& f = c.safety;
  if (auto e = check_range("safety.command_timeout_s", f.command_timeout_s, 0.0, 60.0,
                           "0 (off) or up to 60 s")) {
    return e;
  }
  if (auto e = check_range("safety.heartbeat_timeout_s", f.heartbeat_timeout_s, 0.0, 60.0,
                           "0 (off) or up to 60 s")) {
    return e;
  }
  for (const auto& [field, r] :
       {std::pair{"safety.command_timeout_reaction", f.command_timeout_reaction},
        std::pair{"safety.heartbeat_reaction", f.heartbeat_reaction},
        std::pair{"safety.limit_fault_reaction", f.limit_fault_reaction},
        std::pair{"safety.following_error_reaction", f.following_error_reaction},
        std::pair{"safety.dob_fault_reaction", f.dob_fault_reaction},
        std::pair{"safety.bus_off_reaction", f.bus_off_reaction}}) {
    if (static_cast<unsigned>(r) > static_cast<unsigned>(Reaction::quick_stop)) {
      return {field, "zero_torque (0), damp (1), hold_position (2) or quick_stop (3)",
              static_cast<double>(r)};
    }
  }
  if (auto e = check_range("safety.damping_nm_s_per_rad", f.damping_nm_s_per_rad, 0.0, 1e3,
                           "0..1e3 Nm s/rad")) {
    return e;
  }
  if (auto e = check_range("safety.quick_stop_hold_velocity_rad_s",
                           f.quick_stop_hold_velocity_rad_s, 1e-4, 10.0, "1e-4..10 rad/s")) {
    return e;
  }
  if (auto e =
          check_range("link.zero_offset_rad", c.link.zero_offset_rad, -3.2, 3.2, "-3.2..3.2 rad")) {
    return e;
  }
  const JointModel& m = c.model;
  if (auto e = check_range("model.stiffness_nm_per_rad", m.stiffness_nm_per_rad, 1e-3, 1e6,
                           "1e-3..1e6 Nm/rad")) {
    return e;
  }
  if (auto e = check_range("model.damping_nm_s_per_rad", m.damping_nm_s_per_rad, 0.0, 1e4,
                           "0..1e4 Nm s/rad")) {
    return e;
  }
  if (auto e = check_range("model.gear_ratio", m.gear_ratio, 1e-3, 1e4, "1e-3..1e4")) return e;
  const FaultDetectionConfig& d = c.detection;
  for (const auto& [field, v, hi] :
       {std::tuple{"detection.deflection_mismatch_nm", d.deflection_mismatch_nm, 1e3},
        std::tuple{"detection.torque_stuck_change_nm", d.torque_stuck_change_nm, 1e3},
        std::tuple{"detection.torque_noise_limit_nm", d.torque_noise_limit_nm, 1e3},
        std::tuple{"detection.encoder_deflection_limit_nm", d.encoder_deflection_limit_nm, 1e5},
        std::tuple{"detection.following_error_rad", d.following_error_rad, 10.0},
        std::tuple{"detection.dob_fault_limit_nm", d.dob_fault_limit_nm, 100.0},
        std::tuple{"detection.deflection_mismatch_time_s", d.deflection_mismatch_time_s, 1.0},
        std::tuple{"detection.torque_stuck_time_s", d.torque_stuck_time_s, 1.0},
        std::tuple{"detection.following_error_time_s", d.following_error_time_s, 1.0},
        std::tuple{"detection.dob_fault_time_s", d.dob_fault_time_s, 1.0}}) {
    if (auto e = check_range(field, v, 0.0, hi, "0 (off) up to the spec's maximum")) return e;
  }
  if (c.control.torque_ref_limit_nm > l.max_joint_torque_nm) {
    return {"control.torque_ref_limit_nm", "at most limits.max_joint_torque_nm",
            c.control.torque_ref_limit_nm};
  }
  return {};
}

}  // namespace tjc::app
