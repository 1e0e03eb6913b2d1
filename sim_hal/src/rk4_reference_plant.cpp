// Classic RK4 on Eq. 1-3: the ground truth the fast plant is tested against. Deliberately plain.

#include <cmath>
#include <cstddef>

#include "sim_hal/flexible_joint_plant.hpp"

namespace tjc::sim {

Rk4ReferencePlant::Rk4ReferencePlant(const PlantParams& params, double control_period_s,
                                     int substeps)
    : PlantBase(params, control_period_s, substeps) {}

Rk4ReferencePlant::Vec Rk4ReferencePlant::derivative(const Vec& x, double time_s,
                                                     double motor_torque_nm) const {
  const PlantParams& p = params_;
  const double th = x[0];
  const double w = x[1];
  const double q = x[2];
  const double r = x[3];
  const double n = p.gear_ratio;
  const double tau =
      p.joint_stiffness_nm_per_rad * (th / n - q) + p.joint_damping_nm_s_per_rad * (w / n - r);
  const double rho = sim::disturbance_torque_nm(p.disturbance, time_s, th);
  const double tau_f = sim::friction_torque_nm(p.friction, w);
  const double motor_accel =
      (motor_torque_nm - p.motor_damping_nm_s_per_rad * w - tau / n - rho - tau_f) /
      p.motor_inertia_kg_m2;
  if (p.link_locked) return {w, motor_accel, 0.0, 0.0};
  const double gravity = p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * std::sin(q);
  const double link_accel = (tau - gravity) / p.link_inertia_kg_m2;
  return {w, motor_accel, r, link_accel};
}

void Rk4ReferencePlant::step(double motor_torque_nm) {
  Vec x{state_.motor_angle_rad, state_.motor_velocity_rad_s, state_.link_angle_rad,
        state_.link_velocity_rad_s};
  const double h = substep_s_;
  const double t0 = time_s();
  // x + a k, componentwise
  const auto along = [](const Vec& v, double a, const Vec& k) {
    return Vec{v[0] + a * k[0], v[1] + a * k[1], v[2] + a * k[2], v[3] + a * k[3]};
  };
  for (int i = 0; i < substeps_; ++i) {
    const double t = t0 + i * h;
    const Vec k1 = derivative(x, t, motor_torque_nm);
    const Vec k2 = derivative(along(x, 0.5 * h, k1), t + 0.5 * h, motor_torque_nm);
    const Vec k3 = derivative(along(x, 0.5 * h, k2), t + 0.5 * h, motor_torque_nm);
    const Vec k4 = derivative(along(x, h, k3), t + h, motor_torque_nm);
    for (std::size_t j = 0; j < 4; ++j)
      x[j] += (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
  }
  state_ = {x[0], x[1], x[2], x[3]};
  ++step_count_;
  apply_lock();
}

}  // namespace tjc::sim
