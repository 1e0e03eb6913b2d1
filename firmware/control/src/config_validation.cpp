// Configuration-time validation of every control-core parameter. Each check names the field and
// the accepted range, so a config typo is reported as something a user can fix.
#include <cmath>

#include "control/dob.hpp"
#include "control/friction_compensator.hpp"
#include "control/joint_controller.hpp"
#include "control/pd_position_controller.hpp"
#include "control/pi_controller.hpp"

namespace tjc::control {

ConfigError validate(const DobConfig& c, double period_s) noexcept {
  if (auto e = check_range("dob.nominal_inertia_kg_m2", c.nominal_inertia_kg_m2, 1e-10, 1.0,
                           "1e-10..1 kg m^2 (> 0)")) {
    return e;
  }
  if (auto e = check_range("dob.nominal_damping_nm_s_per_rad", c.nominal_damping_nm_s_per_rad, 0.0,
                           1.0, "0..1 Nm s/rad")) {
    return e;
  }
  // Below one period the Q filter is faster than the loop can act on; the DOB then loses damping.
  if (auto e = check_range("dob.filter_time_constant_s", c.filter_time_constant_s, period_s, 1.0,
                           "control period..1 s")) {
    return e;
  }
  if (auto e = validate_q_shape(c.q_shape)) return e;
  if (auto e = check_range("dob.estimate_limit_nm", c.estimate_limit_nm, 1e-6, 100.0,
                           "1e-6..100 Nm (> 0)")) {
    return e;
  }
  return {};
}

ConfigError validate(const PiConfig& c, double /*period_s*/) noexcept {
  if (auto e = check_range("pi.kp", c.kp, 0.0, 100.0, "0..100 Nm/Nm")) return e;
  if (auto e = check_range("pi.ki", c.ki, 0.0, 1e4, "0..1e4 1/s")) return e;
  if (auto e = check_range("pi.output_min_nm", c.output_min_nm, -100.0, 0.0, "-100..0 Nm"))
    return e;
  if (auto e = check_range("pi.output_max_nm", c.output_max_nm, 0.0, 100.0, "0..100 Nm")) return e;
  if (c.output_max_nm <= c.output_min_nm) {
    return {"pi.output_max_nm", "greater than pi.output_min_nm", c.output_max_nm};
  }
  return {};
}

ConfigError validate(const PdConfig& c) noexcept {
  if (auto e = check_range("pd.kp_nm_per_rad", c.kp_nm_per_rad, 0.0, 1e4, "0..1e4 Nm/rad"))
    return e;
  if (auto e = check_range("pd.kd_nm_s_per_rad", c.kd_nm_s_per_rad, 0.0, 1e3, "0..1e3 Nm s/rad")) {
    return e;
  }
  if (auto e = check_range("pd.gravity_torque_nm", c.gravity_torque_nm, 0.0, 1e3, "0..1e3 Nm")) {
    return e;
  }
  return {};
}

ConfigError validate(const FrictionCompensatorConfig& c) noexcept {
  if (auto e = check_range("friction.coulomb_nm", c.coulomb_nm, 0.0, 10.0, "0..10 Nm")) return e;
  if (auto e = check_range("friction.viscous_nm_s_per_rad", c.viscous_nm_s_per_rad, 0.0, 1.0,
                           "0..1 Nm s/rad")) {
    return e;
  }
  if (auto e = check_range("friction.tanh_sharpness_s_per_rad", c.tanh_sharpness_s_per_rad, 1e-3,
                           1e4, "1e-3..1e4 s/rad (> 0)")) {
    return e;
  }
  return {};
}

ConfigError validate(const FrictionFeedforwardConfig& c) noexcept {
  if (auto e = check_range("friction_ff.velocity_band_rad_s", c.velocity_band_rad_s, 1e-3, 1e4,
                           "1e-3..1e4 rad/s (> 0)")) {
    return e;
  }
  return {};
}

ConfigError validate(const SpringGear& c) noexcept {
  if (auto e = check_range("model.gear_ratio", c.gear_ratio, 1e-3, 1e4, "1e-3..1e4")) return e;
  if (auto e = check_range("model.stiffness_nm_per_rad", c.stiffness_nm_per_rad, 1e-3, 1e6,
                           "1e-3..1e6 Nm/rad (> 0)")) {
    return e;
  }
  return check_range("model.damping_nm_s_per_rad", c.damping_nm_s_per_rad, 0.0, 1e4,
                     "0..1e4 Nm s/rad");
}

ConfigError validate(const ControllerConfig& c) noexcept {
  if (auto e = check_range("period_s", c.period_s, 1e-5, 0.1, "1e-5..0.1 s")) return e;
  const auto comp = static_cast<unsigned>(c.compensation);
  if (comp > static_cast<unsigned>(Compensation::friction)) {
    return {"compensation", "none, dob or friction", static_cast<double>(comp)};
  }
  if (auto e = check_range("motor_counts_per_rev", c.motor_counts_per_rev, 4.0, 1e9, "4..1e9")) {
    return e;
  }
  if (auto e = check_range("link_counts_per_rev", c.link_counts_per_rev, 4.0, 1e10, "4..1e10")) {
    return e;
  }
  if (auto e = check_range("max_motor_velocity_rad_s", c.max_motor_velocity_rad_s, 1.0, 1e5,
                           "1..1e5 rad/s")) {
    return e;
  }
  // Encoder increments enter the filters as numbers: they must fit the scalar's range.
  const double max_counts = c.max_motor_velocity_rad_s * c.period_s * c.motor_counts_per_rev /
                            (2.0 * 3.14159265358979323846);
  if (max_counts > 16384.0) {
    return {"max_motor_velocity_rad_s",
            "at most 16384 motor encoder counts per period (lower the speed or the resolution)",
            c.max_motor_velocity_rad_s};
  }
  if (auto e =
          check_range("motor_velocity_filter_s", c.motor_velocity_filter_s, 0.0, 1.0, "0..1 s")) {
    return e;
  }
  if (auto e =
          check_range("link_velocity_filter_s", c.link_velocity_filter_s, 0.0, 1.0, "0..1 s")) {
    return e;
  }
  if (auto e =
          check_range("torque_ref_limit_nm", c.torque_ref_limit_nm, 1e-3, 1e4, "1e-3..1e4 Nm")) {
    return e;
  }
  if (auto e = validate(c.pi, c.period_s)) return e;
  if (auto e = validate(c.dob, c.period_s)) return e;
  if (auto e = validate(c.pd)) return e;
  if (auto e = validate(c.friction_ff)) return e;
  if (c.reference_ff.enabled) {
    if (auto e = validate(c.reference_ff, c.period_s)) return e;
  }
  return validate(c.friction);
}

}  // namespace tjc::control
