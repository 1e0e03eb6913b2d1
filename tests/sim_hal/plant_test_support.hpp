#pragma once
// Shared scenario for the plant tests: the paper's experiment driven by a simple motor-side PD, so
// that both integrators can be run closed loop on the same excitation.

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "sim_hal/flexible_joint_plant.hpp"

namespace tjc::sim::test {

// Motor-side PD to n q_r with gravity feedforward, q_r = amplitude sin(2 pi f t). The motor
// reverses at every peak of q_r, passing through the stiff friction band.
struct PaperExcitation {
  double amplitude_rad = 0.5;
  double frequency_hz = 0.5;
  double kp_nm_per_rad = 0.01;  // motor side: ~20 rad/s with Jm + Jl/n^2
  double kd_nm_s_per_rad = 7e-4;

  double torque_nm(const PlantParams& p, double t, const PlantState& s) const {
    const double w = 2.0 * std::numbers::pi * frequency_hz;
    const double q_ref = amplitude_rad * std::sin(w * t);
    const double qd_ref = amplitude_rad * w * std::cos(w * t);
    const double n = p.gear_ratio;
    const double gravity = p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * std::sin(q_ref);
    return kp_nm_per_rad * (n * q_ref - s.motor_angle_rad) +
           kd_nm_s_per_rad * (n * qd_ref - s.motor_velocity_rad_s) + gravity / n;
  }

  // The state on the reference trajectory at t = 0: no start-up kick from standstill.
  PlantState start_in_motion(const PlantParams& p) const {
    const double qd = amplitude_rad * 2.0 * std::numbers::pi * frequency_hz;
    return {0.0, p.gear_ratio * qd, 0.0, qd};
  }
};

template <typename Plant>
std::vector<PlantState> run(Plant& plant, const PaperExcitation& excitation, int steps) {
  std::vector<PlantState> states;
  states.reserve(static_cast<std::size_t>(steps));
  for (int k = 0; k < steps; ++k) {
    plant.step(excitation.torque_nm(plant.params(), plant.time_s(), plant.state()));
    states.push_back(plant.state());
  }
  return states;
}

// Largest |joint torque difference| over two equally long trajectories.
inline double max_joint_torque_deviation(const PlantParams& p, const std::vector<PlantState>& a,
                                         const std::vector<PlantState>& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) {
    worst = std::fmax(worst, std::fabs(joint_torque_nm(p, a[k]) - joint_torque_nm(p, b[k])));
  }
  return worst;
}

// Mechanical energy: kinetic + spring + gravity (zero at rest hanging down, undeflected).
inline double energy_j(const PlantParams& p, const PlantState& s) {
  const double deflection = s.motor_angle_rad / p.gear_ratio - s.link_angle_rad;
  return 0.5 * p.motor_inertia_kg_m2 * s.motor_velocity_rad_s * s.motor_velocity_rad_s +
         0.5 * p.link_inertia_kg_m2 * s.link_velocity_rad_s * s.link_velocity_rad_s +
         0.5 * p.joint_stiffness_nm_per_rad * deflection * deflection +
         p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * (1.0 - std::cos(s.link_angle_rad));
}

// Parameters with every loss switched off: bm, kd, viscous, Coulomb and Stribeck friction.
inline PlantParams lossless_params() {
  PlantParams p;
  p.motor_damping_nm_s_per_rad = 0.0;
  p.joint_damping_nm_s_per_rad = 0.0;
  p.friction.coulomb_nm = 0.0;
  p.friction.viscous_nm_s_per_rad = 0.0;
  p.friction.stribeck_nm = 0.0;
  return p;
}

// For RecordProperty: measured numbers land in the test XML (ctest --output-junit, --gtest_output).
inline std::string sci(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3e", v);
  return buffer;
}

}  // namespace tjc::sim::test
