// The joint configuration the images run with: the paper's Table 2 gains in SI and the sensor
// resolutions, built the way the host SIL builds it (tools/joint_sil/sil_config.cpp:
// default_config() + joint_config_for()). The target-SIL comparison test fails if the two drift.
#pragma once

#include <cmath>
#include <cstdint>

#include "app/joint_config.hpp"
#include "control/paper_gains.hpp"

namespace tjc::target {

struct SensorResolution {
  double motor_counts_per_rev = 16384;
  int link_bits = 19;
  double torque_range_nm = 50.0;  // codes cover [-range, range)
  int torque_bits = 16;
};

inline app::JointConfig paper_joint_config(control::Compensation compensation,
                                           const SensorResolution& sensors = {},
                                           double max_motor_torque_nm = 0.3,
                                           double period_s = 1e-3) {
  const control::PaperGains& paper = compensation == control::Compensation::dob
                                         ? control::kPaperDobGains
                                         : control::kPaperFrictionGains;
  const auto si = control::to_si(paper, control::kPaperTorqueConstantNmPerA, period_s);
  app::JointConfig j{};
  control::ControllerConfig& k = j.control;
  k.period_s = period_s;
  k.compensation = compensation;
  k.pi.kp = si.kp;
  k.pi.ki = si.ki;
  k.pi.output_max_nm = max_motor_torque_nm;
  k.pi.output_min_nm = -max_motor_torque_nm;
  k.pd.kp_nm_per_rad = paper.kpp;
  k.pd.kd_nm_s_per_rad = paper.kpd;
  k.pd.gravity_torque_nm = 0.0;
  k.motor_counts_per_rev = sensors.motor_counts_per_rev;
  k.link_counts_per_rev = std::ldexp(1.0, sensors.link_bits);
  j.torque_sensor.nm_per_code = sensors.torque_range_nm / std::ldexp(1.0, sensors.torque_bits - 1);
  j.torque_sensor.offset_code = 0;
  return j;
}

}  // namespace tjc::target
