// The plant as the joint's sensors see it: each sensor samples it delay_ticks control ticks
// before the tick that reads it (its params' delay_ticks, the board's sample delay). Shared by
// the host SIL's SilJoint and the target-SIL's sensor bundle, so both sample alike. Out of line:
// inlined into the target-SIL's interrupt it pushed a branch there out of range.
#pragma once

#include "sim_hal/flexible_joint_plant.hpp"
#include "sim_hal/sensor_models.hpp"

namespace tjc::sim {

class SensedPlant {
 public:
  // Precondition: the params passed their validate(). Before the first N ticks a sensor with
  // delay N sees the plant as it is at construction.
  SensedPlant(const FlexibleJointPlant& plant, const MotorEncoderParams& motor,
              const LinkEncoderParams& link, const TorqueSensorParams& torque)
      : plant_(plant),
        motor_delay_(motor.delay_ticks),
        link_delay_(link.delay_ticks),
        torque_delay_(torque.delay_ticks),
        history_(now()) {}

  // After each plant step. Without a delay there is no history to keep (the joint torque costs
  // a few hundred soft-float instructions per period on an MCU).
  void ticked();
  // Delay 0 reads the plant as it is (a set_state() between ticks shows at once).
  double motor_angle_rad() const;
  double link_angle_rad() const;
  double joint_torque_nm() const;

 private:
  struct Sample {
    double motor_angle_rad = 0.0;
    double link_angle_rad = 0.0;
    double torque_nm = 0.0;
  };
  Sample now() const;

  const FlexibleJointPlant& plant_;
  int motor_delay_;
  int link_delay_;
  int torque_delay_;
  DelayLine<Sample> history_;  // the plant after each tick, the newest last
};

}  // namespace tjc::sim
