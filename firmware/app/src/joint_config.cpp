#include "app/joint_config.hpp"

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
  if (c.control.torque_ref_limit_nm > l.max_joint_torque_nm) {
    return {"control.torque_ref_limit_nm", "at most limits.max_joint_torque_nm",
            c.control.torque_ref_limit_nm};
  }
  return {};
}

}  // namespace tjc::app
