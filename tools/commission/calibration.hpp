// The arithmetic of `jointctl calibrate` (tools/jointctl/cmd_calibrate.cpp), apart from the bus so
// that it can be tested: the joint at rest (torque-sensor offset and link zero, with the noise and
// drift checks) and the direction pulse (motor encoder, link encoder and torque sensor against
// the drive's torque). Every verdict says in words what is wrong.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace tjc::commission {

struct RestLimits {
  double max_noise_nm = 0.2;          // standard deviation of the torque reading
  double max_drift_nm = 0.05;         // first half's mean against the second half's
  double max_link_motion_rad = 2e-3;  // peak-to-peak link angle
  double max_link_velocity_rad_s = 0.02;
  std::size_t min_samples = 100;
};

// What the joint read while at rest with the drive off (telemetry: the firmware's calibration of
// the moment applied).
struct RestRecord {
  std::span<const double> torque_nm;
  std::span<const double> link_angle_rad;
  std::span<const double> link_velocity_rad_s;
};

struct RestResult {
  double torque_mean_nm = 0, torque_std_nm = 0, torque_drift_nm = 0;
  double link_mean_rad = 0, link_span_rad = 0, link_velocity_peak_rad_s = 0;
  std::size_t samples = 0;
  std::string error;  // empty: usable; else why not (which check and by how much)
};

RestResult judge_rest(const RestRecord& record, const RestLimits& limits = {});

// The calibration the joint had while the rest was recorded.
struct SensorCalibration {
  int32_t offset_code = 0;
  double nm_per_code = 0;  // > 0
  bool torque_inverted = false;
  double link_zero_offset_rad = 0;
};

// The offset code that makes the rest's mean torque read 0, and the link zero that makes the rest
// angle read 0 (the link hangs or rests at its zero while calibrated). `error` when the result is
// outside the parameters' ranges.
struct ZeroResult {
  int32_t offset_code = 0;
  double link_zero_offset_rad = 0;
  std::string error;
};
ZeroResult zeros_from_rest(const RestResult& rest, const SensorCalibration& now,
                           bool set_link_zero);

// The direction pulse: the change of each reading from the rest to the end of a positive motor
// torque pulse, in the firmware's units and directions.
struct PulseDeltas {
  double motor_angle_rad = 0;
  double link_angle_rad = 0;
  double joint_torque_nm = 0;
};

struct PulseLimits {
  double min_motor_rad = 0.1;  // motor side
  double min_link_rad = 1e-3;
  double min_torque_nm = 0.1;
  // The link is in its fixture (commission's calibrate, before the locked identification): the
  // link encoder cannot move, its direction is not judged.
  bool link_locked = false;
};

struct DirectionResult {
  // For each sensor: whether its direction parameter is right (nullopt: it did not move enough
  // to tell).
  std::optional<bool> motor_ok, link_ok, torque_ok;
  std::string error;  // empty: all three agree with the drive; else what disagrees and the fix
};

// A positive drive torque turns the motor forwards, winds the spring up (positive joint torque)
// and, the link free, drags the link forwards. The *_inverted arguments: the direction
// parameters the firmware had (the messages name the value to write instead).
DirectionResult judge_directions(const PulseDeltas& d, bool motor_inverted, bool link_inverted,
                                 bool torque_inverted, const PulseLimits& limits = {});

}  // namespace tjc::commission
