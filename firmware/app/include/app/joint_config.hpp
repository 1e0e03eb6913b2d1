// Everything the joint application is configured with, in SI units, validated as a whole.
#pragma once

#include <cstdint>

#include "control/config_error.hpp"
#include "control/joint_controller.hpp"

namespace tjc::app {

struct TorqueSensorCalibration {
  double nm_per_code = 50.0 / 32768.0;  // converter code to joint Nm
  int32_t offset_code = 0;              // code at zero torque
};

// Limits that fault the joint (the controller's own limits shape the command; these protect).
struct JointLimits {
  double max_joint_torque_nm = 45.0;     // measured |tau| above this: over-torque fault
  double max_link_velocity_rad_s = 8.0;  // |q'| above this: over-speed fault
  double min_angle_rad = -3.0;           // setpoints outside are rejected;
  double max_angle_rad = 3.0;            // the link outside faults the joint
  double angle_margin_rad = 0.2;
};

struct JointConfig {
  control::ControllerConfig control{};
  TorqueSensorCalibration torque_sensor{};
  JointLimits limits{};
};

control::ConfigError validate(const JointConfig& config) noexcept;

}  // namespace tjc::app
