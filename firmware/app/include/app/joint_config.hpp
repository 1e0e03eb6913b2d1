// Everything the joint application is configured with, in SI units, validated as a whole.
#pragma once

#include <cstdint>

#include "control/config_error.hpp"
#include "control/joint_controller.hpp"

namespace tjc::app {

// What calibration (jointctl calibrate) measures on the joint: the torque sensor's zero and
// sign, the link's zero. The encoders' directions are the controller's (ControllerConfig): it
// turns their increments into velocities. All of it is folded into the tick's coefficients and
// counts at configuration time (joint_tuning.hpp): no work per tick.
struct TorqueSensorCalibration {
  double nm_per_code = 50.0 / 32768.0;  // converter code to joint Nm
  int32_t offset_code = 0;              // code at zero torque
  bool inverted = false;                // the code falls as the joint torque rises
};

struct LinkCalibration {
  // The link encoder's angle (its direction applied) at the link's zero: q = angle - offset.
  // Rounded to whole link counts.
  double zero_offset_rad = 0.0;
};

// Limits that fault the joint (the controller's own limits shape the command; these protect).
struct JointLimits {
  double max_joint_torque_nm = 45.0;     // measured |tau| above this: over-torque fault
  double max_link_velocity_rad_s = 8.0;  // |q'| above this: over-speed fault
  double min_angle_rad = -3.0;           // setpoints outside are rejected;
  double max_angle_rad = 3.0;            // the link outside faults the joint
  double angle_margin_rad = 0.2;
};

// Graded reactions (CiA 402 vocabulary): what the joint does when it must stop being commanded.
// The values are the protocol's enum reaction (a static_assert in fault_table.hpp checks).
enum class Reaction : uint8_t {
  zero_torque = 0,    // drive off: the link is free (sensor faults always get this one)
  damp = 1,           // torque loop on tau_r = -damping * q': the link slows down, gravity wins
  hold_position = 2,  // position loop holding the angle where the reaction started
  quick_stop = 3,     // the quick-stop ramp: damp until slower than the hold velocity, then hold
};

struct SafetyConfig {
  double command_timeout_s = 0.05;  // enabled and no fresh setpoint for this long: fault; 0 = off
  Reaction command_timeout_reaction = Reaction::damp;
  double heartbeat_timeout_s = 0.0;  // no host heartbeat for this long: fault; 0 = off
  Reaction heartbeat_reaction = Reaction::damp;
  Reaction limit_fault_reaction = Reaction::zero_torque;  // over-torque, over-speed, position
  double damping_nm_s_per_rad = 1.0;             // damp and quick stop; 5 rings with Table 2 gains
  double quick_stop_hold_velocity_rad_s = 0.05;  // quick stop: damp until slower, then hold
  Reaction following_error_reaction = Reaction::damp;
  Reaction dob_fault_reaction = Reaction::damp;
  Reaction bus_off_reaction = Reaction::quick_stop;
};

// The elastic joint as the consistency checks model it: joint torque = ks (theta_m / n - q) +
// kd (theta_m' / n - q'). Defaults: sim_hal's plant (PlantParams, the paper's Table 1 at n = 100).
// The one copy of ks, kd and n in the firmware: the fault checks and the DOB bound's reaction
// tau / n read these (the motor-side model Jm^, bm^ and friction is the controller's, control.dob
// and control.friction).
struct JointModel {
  double stiffness_nm_per_rad = 52.846;  // ks
  double damping_nm_s_per_rad = 1.312;   // kd
  double gear_ratio = 100.0;             // n
};

// Thresholds of the detection rules (fault_table.hpp says what each rule is; docs/SAFETY.md why
// these values). A threshold of 0 turns its rule off. Times are rounded to whole ticks (>= 1).
struct FaultDetectionConfig {
  double deflection_mismatch_nm = 2.0;  // |tau_sensor - tau_model|
  double deflection_mismatch_time_s = 0.003;
  double torque_stuck_change_nm = 0.3;        // spring torque change while the code is frozen
  double torque_stuck_time_s = 0.003;         // code unchanged for this long
  double torque_noise_limit_nm = 0.4;         // mean |tick-to-tick residual|
  double encoder_deflection_limit_nm = 70.0;  // |ks deflection| the encoders may imply
  double following_error_rad = 0.75;          // position mode |q_ref - q|
  double following_error_time_s = 0.003;
  double dob_fault_limit_nm = 0.15;  // |tau_e - tau / n| (motor side)
  double dob_fault_time_s = 0.002;
};

struct JointConfig {
  control::ControllerConfig control{};
  TorqueSensorCalibration torque_sensor{};
  LinkCalibration link{};
  JointLimits limits{};
  SafetyConfig safety{};
  JointModel model{};
  FaultDetectionConfig detection{};
};

control::ConfigError validate(const JointConfig& config) noexcept;

// The tick period in whole microseconds (at least 1): the one derivation the tick's timing
// checks, the endpoint's millisecond parameters and the persistence all use.
constexpr uint32_t period_us_of(double period_s) noexcept {
  const double us = period_s * 1e6;
  // us >= 1 and far below 2^52: adding 0.5 rounds to nearest exactly (and stays constexpr,
  // which std::lround is not in C++20).
  // NOLINTNEXTLINE(bugprone-incorrect-roundings)
  return us >= 1.0 ? static_cast<uint32_t>(us + 0.5) : 1u;
}

}  // namespace tjc::app
