// The paper's joint configuration (Table 2 gains in SI, the sensors' resolutions), the one
// definition the board image, the host SIL (tools/joint_sil) and the target-SIL build theirs
// from: the target-SIL comparison (tests/qemu) needs the host and the MCU to configure the same
// joint bit for bit.
#pragma once

#include <cmath>

#include "app/joint_config.hpp"
#include "control/paper_gains.hpp"

namespace tjc::app {

// The PI (torque) and PD (position) gains of one controller variant, in SI.
struct LoopGains {
  double torque_kp = 0.0;    // Nm motor per Nm joint
  double torque_ki = 0.0;    // 1/s
  double position_kp = 0.0;  // Nm/rad
  double position_kd = 0.0;  // Nm s/rad
};

struct SensorResolution {
  double motor_counts_per_rev = 16384;  // after quadrature decoding
  int link_bits = 19;
  double torque_range_nm = 50.0;  // codes cover [-range, range)
  int torque_bits = 16;
};

// Table 2 for `compensation` (none runs the friction variant's gains), converted with the
// torque constant and the control period.
inline LoopGains paper_gains(control::Compensation compensation,
                             double torque_constant_nm_per_a = control::kPaperTorqueConstantNmPerA,
                             double period_s = 1e-3) {
  const control::PaperGains& paper = compensation == control::Compensation::dob
                                         ? control::kPaperDobGains
                                         : control::kPaperFrictionGains;
  const auto si = control::to_si(paper, torque_constant_nm_per_a, period_s);
  return {si.kp, si.ki, paper.kpp, paper.kpd};
}

// `base` (limits, safety, filters, DOB and friction model) with one variant's gains, the motor
// torque limit, the control period and the sensors' resolutions filled in. The torque sensor's
// offset is 0: the firmware does not know the sensor's offset error.
inline JointConfig joint_config_with(JointConfig base, control::Compensation compensation,
                                     const LoopGains& gains, const SensorResolution& sensors,
                                     double max_motor_torque_nm, double period_s) {
  control::ControllerConfig& k = base.control;
  k.period_s = period_s;
  k.compensation = compensation;
  k.pi.kp = gains.torque_kp;
  k.pi.ki = gains.torque_ki;
  k.pi.output_max_nm = max_motor_torque_nm;
  k.pi.output_min_nm = -max_motor_torque_nm;
  k.pd.kp_nm_per_rad = gains.position_kp;
  k.pd.kd_nm_s_per_rad = gains.position_kd;
  k.pd.gravity_torque_nm = 0.0;
  k.motor_counts_per_rev = sensors.motor_counts_per_rev;
  k.link_counts_per_rev = std::ldexp(1.0, sensors.link_bits);
  base.torque_sensor.nm_per_code =
      sensors.torque_range_nm / std::ldexp(1.0, sensors.torque_bits - 1);
  base.torque_sensor.offset_code = 0;
  return base;
}

// The paper configuration: JointConfig's defaults with the paper's gains.
inline JointConfig paper_joint_config(control::Compensation compensation,
                                      const SensorResolution& sensors = {},
                                      double max_motor_torque_nm = 0.3, double period_s = 1e-3) {
  return joint_config_with(JointConfig{}, compensation,
                           paper_gains(compensation, control::kPaperTorqueConstantNmPerA, period_s),
                           sensors, max_motor_torque_nm, period_s);
}

}  // namespace tjc::app
