// Parameter validation and the read-outs both plant integrators share.

#include <cassert>
#include <cmath>
#include <string>

#include "sim_hal/flexible_joint_plant.hpp"

namespace tjc::sim {

namespace {

// Collects errors with a uniform wording; each check names the field exactly as in the struct.
class Checker {
 public:
  explicit Checker(ParamErrors& errors) : errors_(errors) {}

  void positive(const char* field, double v) {
    if (!(std::isfinite(v) && v > 0.0)) errors_.push_back({field, v, "> 0 and finite"});
  }
  void non_negative(const char* field, double v) {
    if (!(std::isfinite(v) && v >= 0.0)) errors_.push_back({field, v, ">= 0 and finite"});
  }
  void finite(const char* field, double v) {
    if (!std::isfinite(v)) errors_.push_back({field, v, "finite"});
  }

 private:
  ParamErrors& errors_;
};

}  // namespace

ParamErrors validate(const DisturbanceParams& d) {
  ParamErrors errors;
  Checker check(errors);
  check.finite("disturbance.step_nm", d.step_nm);
  check.finite("disturbance.step_time_s", d.step_time_s);
  check.finite("disturbance.ripple_amplitude_nm", d.ripple_amplitude_nm);
  check.finite("disturbance.ripple_per_motor_rev", d.ripple_per_motor_rev);
  check.finite("disturbance.ripple_phase_rad", d.ripple_phase_rad);
  return errors;
}

ParamErrors validate(const PlantParams& p) {
  ParamErrors errors;
  Checker check(errors);
  check.positive("motor_inertia_kg_m2", p.motor_inertia_kg_m2);
  check.non_negative("motor_damping_nm_s_per_rad", p.motor_damping_nm_s_per_rad);
  check.positive("link_mass_kg", p.link_mass_kg);
  check.finite("link_com_m", p.link_com_m);
  check.positive("link_inertia_kg_m2", p.link_inertia_kg_m2);
  check.positive("joint_stiffness_nm_per_rad", p.joint_stiffness_nm_per_rad);
  check.non_negative("joint_damping_nm_s_per_rad", p.joint_damping_nm_s_per_rad);
  check.positive("gear_ratio", p.gear_ratio);
  check.finite("gravity_m_s2", p.gravity_m_s2);
  check.non_negative("friction.coulomb_nm", p.friction.coulomb_nm);
  check.non_negative("friction.viscous_nm_s_per_rad", p.friction.viscous_nm_s_per_rad);
  check.non_negative("friction.stribeck_nm", p.friction.stribeck_nm);
  check.positive("friction.stribeck_velocity_rad_s", p.friction.stribeck_velocity_rad_s);
  check.positive("friction.smoothing_velocity_rad_s", p.friction.smoothing_velocity_rad_s);
  check.finite("locked_angle_rad", p.locked_angle_rad);
  ParamErrors disturbance = validate(p.disturbance);
  errors.insert(errors.end(), disturbance.begin(), disturbance.end());
  return errors;
}

double joint_torque_nm(const PlantParams& p, const PlantState& s) {
  const double n = p.gear_ratio;
  return p.joint_stiffness_nm_per_rad * (s.motor_angle_rad / n - s.link_angle_rad) +
         p.joint_damping_nm_s_per_rad * (s.motor_velocity_rad_s / n - s.link_velocity_rad_s);
}

double disturbance_torque_nm(const DisturbanceParams& d, double time_s, double motor_angle_rad) {
  const double step = time_s >= d.step_time_s ? d.step_nm : 0.0;
  const double ripple =
      d.ripple_amplitude_nm == 0.0
          ? 0.0
          : d.ripple_amplitude_nm *
                std::sin(d.ripple_per_motor_rev * motor_angle_rad + d.ripple_phase_rad);
  return step + ripple;
}

namespace detail {

PlantBase::PlantBase(const PlantParams& params, double control_period_s, int substeps)
    : params_(params),
      control_period_s_(control_period_s),
      substeps_(substeps),
      substep_s_(control_period_s / substeps) {
  assert(validate(params).empty() && "FlexibleJointPlant: validate(params) must be empty");
  assert(std::isfinite(control_period_s) && control_period_s > 0.0);
  assert(substeps >= 1);
  if (params_.link_locked) {
    // Start at rest with the spring relaxed, wherever the link is held.
    state_.link_angle_rad = params_.locked_angle_rad;
    state_.motor_angle_rad = params_.gear_ratio * params_.locked_angle_rad;
  }
}

void PlantBase::set_state(const PlantState& state) {
  state_ = state;
  apply_lock();
}

double PlantBase::friction_torque_nm() const {
  return sim::friction_torque_nm(params_.friction, state_.motor_velocity_rad_s);
}

double PlantBase::disturbance_torque_nm() const {
  return sim::disturbance_torque_nm(params_.disturbance, time_s(), state_.motor_angle_rad);
}

void PlantBase::set_link_locked(bool locked, double angle_rad) {
  assert(std::isfinite(angle_rad) || !locked);
  params_.link_locked = locked;
  if (locked) params_.locked_angle_rad = angle_rad;
  apply_lock();
}

void PlantBase::set_disturbance(const DisturbanceParams& disturbance) {
  assert(validate(disturbance).empty());
  params_.disturbance = disturbance;
}

void PlantBase::apply_lock() {
  if (!params_.link_locked) return;
  state_.link_angle_rad = params_.locked_angle_rad;
  state_.link_velocity_rad_s = 0.0;
}

}  // namespace detail

}  // namespace tjc::sim
