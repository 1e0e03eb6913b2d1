// The software-in-the-loop HAL bundle: the flexible-joint plant with its sensors and drive,
// presented through the same device concepts (hal/joint_hal.hpp) as the MCU's drivers.
// The firmware cannot tell: it reads codes and counts and commands a torque.
#pragma once

#include <cstdint>

#include "hal/joint_hal.hpp"
#include "sim_hal/flexible_joint_plant.hpp"
#include "sim_hal/sensed_plant.hpp"
#include "sim_hal/sensor_models.hpp"

namespace tjc::sim {

struct SilJointParams {
  PlantParams plant{};
  MotorEncoderParams motor_encoder{};
  LinkEncoderParams link_encoder{};
  TorqueSensorParams torque_sensor{};
  DriveParams drive{};
  double period_s = 1e-3;
  int substeps = 10;
  uint64_t seed = 1;
};

// Owns the simulated joint. Sensors sample the plant when the firmware reads them; advance()
// moves the plant one period with the torque the drive holds. A sensor with delay_ticks N reads
// the plant as it was N ticks (advance() calls) ago, the state before the first tick for the
// first N; 0 reads the plant as it is now.
class SilJoint {
 public:
  // Precondition: every params struct passed its validate().
  explicit SilJoint(const SilJointParams& p)
      : plant_(p.plant, p.period_s, p.substeps),
        motor_encoder_model_(p.motor_encoder),
        link_encoder_model_(p.link_encoder),
        torque_sensor_model_(p.torque_sensor, p.seed),
        fault_rng_(p.seed ^ 0x5AFE'F417'0000'0009u),
        drive_model_(p.drive),
        max_drive_torque_nm_(p.drive.max_torque_nm),
        motor_sign_(p.motor_encoder.inverted ? -1.0 : 1.0),
        link_sign_(p.link_encoder.inverted ? -1.0 : 1.0),
        link_zero_offset_rad_(p.link_encoder.zero_offset_rad),
        sensed_(plant_, p.motor_encoder, p.link_encoder, p.torque_sensor),
        hal{MotorEncoderPort{this}, LinkEncoderPort{this}, TorqueSensorPort{this}, DrivePort{this},
            ClockPort{this}} {}

  SilJoint(const SilJoint&) = delete;
  SilJoint& operator=(const SilJoint&) = delete;

  // Sensor faults a test injects (hil_bench, the safety tests): what the firmware reads changes,
  // the plant does not. A load on the link is plant().set_external_link_torque().
  struct InjectedFaults {
    bool torque_sensor_stuck = false;           // the converter repeats its last reading
    double torque_sensor_offset_nm = 0.0;       // drift: added to the torque the sensor sees
    double torque_sensor_extra_noise_nm = 0.0;  // white noise (std dev) on top of the sensor's own
    int32_t motor_encoder_slip_counts = 0;      // counts lost or gained (slip on the motor shaft)
    int32_t link_encoder_slip_counts = 0;       // the same on the link encoder
  };
  InjectedFaults& faults() { return faults_; }

  struct MotorEncoderPort {
    SilJoint* joint;
    int32_t read_counts() {
      const int32_t counts =
          joint->motor_encoder_model_.counts(joint->motor_sign_ * joint->sensed_.motor_angle_rad());
      return static_cast<int32_t>(static_cast<uint32_t>(counts) +
                                  static_cast<uint32_t>(joint->faults_.motor_encoder_slip_counts));
    }
  };
  struct LinkEncoderPort {
    SilJoint* joint;
    uint32_t read_code() {
      const uint32_t code = joint->link_encoder_model_.code(
          joint->link_sign_ * joint->sensed_.link_angle_rad() + joint->link_zero_offset_rad_);
      const auto cpr = static_cast<int64_t>(joint->link_encoder_model_.code_count());
      const int64_t slipped =
          (static_cast<int64_t>(code) + joint->faults_.link_encoder_slip_counts) % cpr;
      return static_cast<uint32_t>(slipped < 0 ? slipped + cpr : slipped);
    }
    uint32_t counts_per_rev() const { return joint->link_encoder_model_.code_count(); }
  };
  struct TorqueSensorPort {
    SilJoint* joint;
    int32_t read_code() {
      if (joint->faults_.torque_sensor_stuck) return joint->last_torque_code_;
      const double extra = joint->faults_.torque_sensor_extra_noise_nm;
      joint->last_torque_code_ = joint->torque_sensor_model_.sample(
          joint->sensed_.joint_torque_nm() + joint->faults_.torque_sensor_offset_nm +
          (extra > 0.0 ? extra * joint->fault_rng_.gaussian() : 0.0));
      return joint->last_torque_code_;
    }
    int32_t full_scale_code() const { return joint->torque_sensor_model_.max_code(); }
  };
  struct DrivePort {
    SilJoint* joint;
    // Returns the saturated command: what the drive will hold once its delay has passed.
    float apply(float torque_nm) {
      joint->held_torque_nm_ = joint->drive_model_.update(static_cast<double>(torque_nm));
      const auto max = static_cast<float>(joint->max_drive_torque_nm_);
      return torque_nm > max ? max : (torque_nm < -max ? -max : torque_nm);
    }
    void disable() { joint->held_torque_nm_ = joint->drive_model_.update(0.0); }
  };
  struct ClockPort {
    SilJoint* joint;
    uint64_t now_us() { return static_cast<uint64_t>(joint->plant_.time_s() * 1e6 + 0.5); }
  };
  struct Hal {
    MotorEncoderPort motor_encoder;
    LinkEncoderPort link_encoder;
    TorqueSensorPort torque_sensor;
    DrivePort drive;
    ClockPort clock;
  };

  // One control period of physics with the torque the drive now holds.
  void advance() {
    plant_.step(held_torque_nm_);
    sensed_.ticked();
  }

  FlexibleJointPlant& plant() { return plant_; }
  const FlexibleJointPlant& plant() const { return plant_; }

 private:
  FlexibleJointPlant plant_;
  MotorEncoderModel motor_encoder_model_;
  LinkEncoderModel link_encoder_model_;
  TorqueSensorModel torque_sensor_model_;
  Rng fault_rng_;  // injected noise only: the sensor's own stream is unchanged by injection
  DriveModel drive_model_;
  double max_drive_torque_nm_;
  double motor_sign_, link_sign_, link_zero_offset_rad_;  // how the encoders are mounted
  double held_torque_nm_ = 0.0;  // what the motor produces over the coming period
  SensedPlant sensed_;           // after plant_: it reads it
  InjectedFaults faults_{};
  int32_t last_torque_code_ = 0;

 public:
  Hal hal;  // what the firmware's Joint<Hal, S> is instantiated with
};

static_assert(hal::JointHal<SilJoint::Hal>);

}  // namespace tjc::sim
