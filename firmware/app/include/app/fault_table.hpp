// The fault table: every fault the joint detects, in one place. The codes and names come from the
// protocol spec (enum fault in joint_protocol.toml: bit k of the 16-bit fault words is fault code
// k), so the codec, the DBC, docs/PROTOCOL.md and the host tools carry the same names; this file
// adds what the firmware does about each: the detection rule, the parameters that set its
// thresholds, the default reaction and whether the reaction is configurable (and by which
// parameter). docs/SAFETY.md's fault table is rendered from kFaultTable and a test keeps the two
// equal (tests/safety/fault_table_test.cpp).
//
// Where each rule runs: "tick" rules in Joint::tick() (a few comparisons each, thresholds
// precomputed in configure()), "endpoint" in CanEndpoint::service_rx() (passed to the tick through
// the command queue), "boot" from Joint::report_reset_cause() before the first tick.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "app/joint_config.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

inline constexpr std::size_t kFaultCount = 16;  // the fault words are 16 bits: all in use

constexpr uint16_t fault_bit(protocol::Fault f) noexcept {
  return static_cast<uint16_t>(1u << static_cast<unsigned>(f));
}

// Latched fault bits; the joint is in the fault state while any is set.
enum FaultBit : uint16_t {
  kFaultOverTorque = fault_bit(protocol::Fault::over_torque),
  kFaultOverSpeed = fault_bit(protocol::Fault::over_speed),
  kFaultPositionLimit = fault_bit(protocol::Fault::position_limit),
  kFaultInvalidInput = fault_bit(protocol::Fault::invalid_input),
  kFaultTorqueSensorRange = fault_bit(protocol::Fault::torque_sensor_range),
  kFaultCommandTimeout = fault_bit(protocol::Fault::command_timeout),
  kFaultHeartbeatLoss = fault_bit(protocol::Fault::heartbeat_loss),
  kFaultTorqueSensorStuck = fault_bit(protocol::Fault::torque_sensor_stuck),
  kFaultTorqueSensorNoise = fault_bit(protocol::Fault::torque_sensor_noise),
  kFaultDeflectionMismatch = fault_bit(protocol::Fault::deflection_mismatch),
  kFaultEncoderMismatch = fault_bit(protocol::Fault::encoder_mismatch),
  kFaultFollowingError = fault_bit(protocol::Fault::following_error),
  kFaultDobBound = fault_bit(protocol::Fault::dob_bound),
  kFaultCanBusOff = fault_bit(protocol::Fault::can_bus_off),
  kFaultControlOverrun = fault_bit(protocol::Fault::control_overrun),
  kFaultWatchdogReset = fault_bit(protocol::Fault::watchdog_reset),
};

// Where the reaction of a fault comes from: fixed (always zero torque), or a SafetyConfig field
// (and the parameter of the same name).
enum class ReactionSource : uint8_t {
  fixed_zero_torque,
  command_timeout_reaction,
  heartbeat_reaction,
  limit_fault_reaction,
  following_error_reaction,
  dob_fault_reaction,
  bus_off_reaction,
};

struct FaultInfo {
  protocol::Fault code;
  std::string_view name;        // the spec's name (checked below)
  std::string_view where;       // tick, endpoint or boot
  std::string_view rule;        // what is detected
  std::string_view thresholds;  // the parameters that set the rule
  ReactionSource reaction;
};

// Faults whose reaction is fixed: a loop on a sensor or a timing that cannot be trusted is no
// reaction at all, so these cut the torque whatever else is latched.
inline constexpr uint16_t kZeroTorqueFaults = kFaultInvalidInput | kFaultTorqueSensorRange |
                                              kFaultTorqueSensorStuck | kFaultTorqueSensorNoise |
                                              kFaultDeflectionMismatch | kFaultEncoderMismatch |
                                              kFaultControlOverrun | kFaultWatchdogReset;
// Faults detected outside the tick and passed in through the command queue (deflection_mismatch:
// its slow rule, Joint::background()).
inline constexpr uint16_t kExternalFaults =
    kFaultCanBusOff | kFaultWatchdogReset | kFaultDeflectionMismatch;

// In code order (index = code = bit number).
inline constexpr std::array<FaultInfo, kFaultCount> kFaultTable{{
    {protocol::Fault::over_torque, "over_torque", "tick",
     "\\|torque sensor\\| > max_joint_torque_nm, one tick", "max_joint_torque_nm",
     ReactionSource::limit_fault_reaction},
    {protocol::Fault::over_speed, "over_speed", "tick",
     "\\|filtered link velocity\\| > max_link_velocity_rad_s, or one link increment beyond 1.1 x "
     "that (the raw check is not delayed by the 5 ms velocity filter)",
     "max_link_velocity_rad_s", ReactionSource::limit_fault_reaction},
    {protocol::Fault::position_limit, "position_limit", "tick",
     "q outside [min_angle_rad - margin, max_angle_rad + margin], one tick",
     "min_angle_rad, max_angle_rad, angle_margin_rad", ReactionSource::limit_fault_reaction},
    {protocol::Fault::invalid_input, "invalid_input", "tick",
     "a non-finite drive reply (the one float input of the control loop not checked on entry), one "
     "tick",
     "-", ReactionSource::fixed_zero_torque},
    {protocol::Fault::torque_sensor_range, "torque_sensor_range", "tick",
     "torque code at or beyond the converter's full scale, one tick", "-",
     ReactionSource::fixed_zero_torque},
    {protocol::Fault::command_timeout, "command_timeout", "tick",
     "enabled and no fresh setpoint for longer than command_timeout_s", "command_timeout_s",
     ReactionSource::command_timeout_reaction},
    {protocol::Fault::heartbeat_loss, "heartbeat_loss", "tick",
     "enabled or quick stop and no host_heartbeat for longer than heartbeat_timeout_s",
     "heartbeat_timeout_s", ReactionSource::heartbeat_reaction},
    {protocol::Fault::torque_sensor_stuck, "torque_sensor_stuck", "tick",
     "torque code unchanged for torque_stuck_time_s while the joint torque the encoders imply "
     "(spring model, as for deflection_mismatch) moved by more than torque_stuck_change_nm since "
     "the code last changed",
     "torque_stuck_change_nm, torque_stuck_time_s", ReactionSource::fixed_zero_torque},
    {protocol::Fault::torque_sensor_noise, "torque_sensor_noise", "tick",
     "mean \\|tick-to-tick change of (sensor - spring model)\\| (exponential, 1/4 per tick) > "
     "torque_noise_limit_nm",
     "torque_noise_limit_nm", ReactionSource::fixed_zero_torque},
    {protocol::Fault::deflection_mismatch, "deflection_mismatch", "tick",
     "\\|sensor - (ks (theta_m/n - q) + kd d/dt(theta_m/n - q))\\| > deflection_mismatch_nm for "
     "deflection_mismatch_time_s (drift, encoder slip, backlash growth); or, in the main loop, "
     "over a 0.5 s window of both low-passed (30 ms): \\|mean of that residual\\| > "
     "deflection_drift_nm (an offset drift), or its slope against the spring torque > "
     "torque_gain_drift while that varies by more than 1.4 Nm standard deviation (a gain error)",
     "deflection_mismatch_nm, deflection_mismatch_time_s, deflection_drift_nm, torque_gain_drift, "
     "joint_stiffness_nm_per_rad, joint_damping_nm_s_per_rad, gear_ratio",
     ReactionSource::fixed_zero_torque},
    {protocol::Fault::encoder_mismatch, "encoder_mismatch", "tick",
     "an encoder step no motion can make (slip): the motor increment changing by more than 2 x "
     "(drive limit + max_joint_torque_nm / n) / Jm^ x T^2, or a link increment beyond 2 x "
     "max_link_velocity_rad_s x T; or \\|ks (theta_m/n - q)\\| > encoder_deflection_limit_nm: "
     "the encoders disagree beyond the spring's range",
     "encoder_deflection_limit_nm, max_link_velocity_rad_s, pi_output_max_nm, "
     "dob_nominal_inertia_kg_m2, max_joint_torque_nm, gear_ratio",
     ReactionSource::fixed_zero_torque},
    {protocol::Fault::following_error, "following_error", "tick",
     "enabled in position mode and \\|q_ref - q\\| > following_error_rad for "
     "following_error_time_s",
     "following_error_rad, following_error_time_s", ReactionSource::following_error_reaction},
    {protocol::Fault::dob_bound, "dob_bound", "tick",
     "drive on and \\|tau_e - tau_sensor / n\\| (motor side; the joint torque's reaction clipped "
     "to the observer's bound) > dob_fault_limit_nm for dob_fault_time_s: a motor-side load "
     "nobody commanded (jam, brake, runaway drive)",
     "dob_fault_limit_nm, dob_fault_time_s", ReactionSource::dob_fault_reaction},
    {protocol::Fault::can_bus_off, "can_bus_off", "endpoint",
     "the CAN port reports bus-off (CanBusState::bus_off), on the transition", "-",
     ReactionSource::bus_off_reaction},
    {protocol::Fault::control_overrun, "control_overrun", "tick",
     "interval between two control interrupts (the HAL clock) > 1.5 periods", "-",
     ReactionSource::fixed_zero_torque},
    {protocol::Fault::watchdog_reset, "watchdog_reset", "boot",
     "the reset cause the board reports (Joint::report_reset_cause) is the watchdog; latched at "
     "the first tick",
     "-", ReactionSource::fixed_zero_torque},
}};

constexpr Reaction reaction_of(const SafetyConfig& s, ReactionSource r) noexcept {
  switch (r) {
    case ReactionSource::command_timeout_reaction:
      return s.command_timeout_reaction;
    case ReactionSource::heartbeat_reaction:
      return s.heartbeat_reaction;
    case ReactionSource::limit_fault_reaction:
      return s.limit_fault_reaction;
    case ReactionSource::following_error_reaction:
      return s.following_error_reaction;
    case ReactionSource::dob_fault_reaction:
      return s.dob_fault_reaction;
    case ReactionSource::bus_off_reaction:
      return s.bus_off_reaction;
    case ReactionSource::fixed_zero_torque:
      break;
  }
  return Reaction::zero_torque;
}

// The parameter that configures a reaction ("" for a fixed one).
constexpr std::string_view reaction_parameter(ReactionSource r) noexcept {
  switch (r) {
    case ReactionSource::command_timeout_reaction:
      return "command_timeout_reaction";
    case ReactionSource::heartbeat_reaction:
      return "heartbeat_reaction";
    case ReactionSource::limit_fault_reaction:
      return "limit_fault_reaction";
    case ReactionSource::following_error_reaction:
      return "following_error_reaction";
    case ReactionSource::dob_fault_reaction:
      return "dob_fault_reaction";
    case ReactionSource::bus_off_reaction:
      return "bus_off_reaction";
    case ReactionSource::fixed_zero_torque:
      break;
  }
  return "";
}

constexpr std::string_view to_string(Reaction r) noexcept {
  switch (r) {
    case Reaction::zero_torque:
      return "zero_torque";
    case Reaction::damp:
      return "damp";
    case Reaction::hold_position:
      return "hold_position";
    case Reaction::quick_stop:
      return "quick_stop";
  }
  return "unknown";
}

namespace fault_detail {
constexpr std::string_view spec_name(std::string_view enum_name, unsigned value) {
  for (const protocol::EnumValueInfo& v : protocol::kEnumValues) {
    if (v.enum_name == enum_name && v.value == value) return v.name;
  }
  return "";
}
constexpr bool table_matches_spec() {
  std::size_t spec_faults = 0;
  for (const protocol::EnumValueInfo& v : protocol::kEnumValues) {
    if (v.enum_name == "fault") ++spec_faults;
  }
  if (spec_faults != kFaultCount) return false;
  for (std::size_t i = 0; i < kFaultCount; ++i) {
    const FaultInfo& f = kFaultTable[i];
    if (static_cast<std::size_t>(f.code) != i) return false;
    if (spec_name("fault", static_cast<unsigned>(f.code)) != f.name) return false;
    const bool fixed = f.reaction == ReactionSource::fixed_zero_torque;
    if (fixed != ((fault_bit(f.code) & kZeroTorqueFaults) != 0)) return false;
    if (!fixed) {
      bool found = false;
      for (const protocol::ParamInfo& p : protocol::kParameters) {
        if (p.name == reaction_parameter(f.reaction) && p.writable) found = true;
      }
      if (!found) return false;
    }
  }
  for (unsigned r = 0; r <= static_cast<unsigned>(Reaction::quick_stop); ++r) {
    if (spec_name("reaction", r) != to_string(static_cast<Reaction>(r))) return false;
  }
  return true;
}
}  // namespace fault_detail

static_assert(fault_detail::table_matches_spec(),
              "kFaultTable must list the spec's enum fault in code order with its names, the "
              "fixed reactions must be kZeroTorqueFaults, each reaction parameter must exist, and "
              "app::Reaction must match the spec's enum reaction");

}  // namespace tjc::app
