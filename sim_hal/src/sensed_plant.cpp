#include "sim_hal/sensed_plant.hpp"

namespace tjc::sim {

void SensedPlant::ticked() {
  if (motor_delay_ != 0 || link_delay_ != 0 || torque_delay_ != 0) history_.push(now());
}

double SensedPlant::motor_angle_rad() const {
  return motor_delay_ == 0 ? plant_.state().motor_angle_rad
                           : history_.at(motor_delay_).motor_angle_rad;
}

double SensedPlant::link_angle_rad() const {
  return link_delay_ == 0 ? plant_.state().link_angle_rad : history_.at(link_delay_).link_angle_rad;
}

double SensedPlant::joint_torque_nm() const {
  return torque_delay_ == 0 ? plant_.joint_torque_nm() : history_.at(torque_delay_).torque_nm;
}

SensedPlant::Sample SensedPlant::now() const {
  return {plant_.state().motor_angle_rad, plant_.state().link_angle_rad, plant_.joint_torque_nm()};
}

}  // namespace tjc::sim
