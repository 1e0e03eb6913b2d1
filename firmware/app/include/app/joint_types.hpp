// What the joint application and its callers exchange: the drive state and mode, the commands
// the joint takes (Joint::submit), the answers to parameter commands, and the snapshot, timing and
// fault-check signals it reports.
#pragma once

#include <cstdint>

#include "app/fault_table.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

// The drive state machine (CiA 402 vocabulary, simplified for a torque joint):
//   disabled --ready--> ready --enable--> enabled --quick_stop--> quick_stop
//   any --disable--> disabled (except fault);  any --fault--> fault --clear_faults--> disabled
// `enable` from disabled passes through ready. quick_stop damps the link, then holds it; enable
// resumes from there. A fault applies its reaction and stays latched until clear_faults.
enum class DriveState : uint8_t { disabled = 0, ready = 1, enabled = 2, quick_stop = 3, fault = 4 };
enum class ControlMode : uint8_t { torque = 0, position = 1 };

// The latched fault bits (FaultBit) and what raises them: app/fault_table.hpp.

// Why the MCU last reset, as the board's reset-status register says (Joint::report_reset_cause).
enum class ResetCause : uint8_t { power_on, watchdog, other };

// Status bits of one tick (not latched).
enum StatusBit : uint8_t {
  kStatusOutputSaturated = 1u << 0,
  kStatusTorqueRefLimited = 1u << 1,
  kStatusDobSaturated = 1u << 2,
};

struct Command {
  enum class Kind : uint8_t {
    ready,              // disabled -> ready (CiA 402 "shutdown")
    enable,             // -> enabled (from disabled, ready or quick_stop)
    disable,            // -> disabled (from anything but fault)
    quick_stop,         // enabled -> quick_stop
    clear_faults,       // fault -> disabled
    select_mode,        // torque or position; allowed in any state but fault
    torque_setpoint,    // joint torque reference
    position_setpoint,  // angle + velocity feed-forward
    heartbeat,          // host alive
    read_parameter,     // a joint parameter by id: answered through take_param_result()
    write_parameter,    // checked (id, access, type, range, consistency, drive off) then applied
    raise_fault,        // internal (never from the wire): param_bits = kExternalFaults bits
  };
  Kind kind = Kind::disable;
  ControlMode mode = ControlMode::torque;  // select_mode
  uint8_t sequence = 0;  // setpoints: a repeat of the last accepted value is stale
  float torque_nm = 0;   // torque_setpoint
  float angle_rad = 0;   // position_setpoint
  float velocity_rad_s = 0;
  float torque_ff_nm = 0;  // position_setpoint: added to the PD output (e.g. a dynamics model)
  uint16_t param_id = 0;   // read_parameter, write_parameter
  protocol::ParamType param_type = protocol::ParamType::boolean;  // write_parameter
  uint32_t param_bits = 0;                                        // write_parameter
  // The CAN frame that carried the command (the endpoint's error_report names it when the joint
  // refuses the command), or kNotFromBus.
  static constexpr uint16_t kNotFromBus = 0xFFFF;
  uint16_t frame_id = kNotFromBus;
  uint8_t frame_length = 0;
};

// The answer to a read_parameter or write_parameter command.
struct ParamResult {
  uint16_t id = 0;
  protocol::ParamType type = protocol::ParamType::boolean;
  uint32_t bits = 0;  // the parameter's value now
  protocol::ParamStatus status = protocol::ParamStatus::unknown_param;
};

// One tick's snapshot, in float SI units whatever the control scalar.
struct Telemetry {
  uint32_t tick = 0;
  float link_angle_rad = 0;
  float link_velocity_rad_s = 0;
  float motor_angle_rad = 0;  // motor side, multi-turn
  float joint_torque_nm = 0;  // torque sensor
  float torque_ref_nm = 0;
  float motor_torque_nm = 0;  // command sent to the drive
  float applied_motor_torque_nm = 0;
  float compensation_nm = 0;  // tau_e or tau_F^
  float dob_estimate_nm = 0;  // tau_e, also while another compensation is active
  float angle_ref_rad = 0;
  DriveState state = DriveState::disabled;
  ControlMode mode = ControlMode::torque;
  uint16_t faults = 0;
  uint8_t status = 0;
  uint8_t last_sequence = 0;       // of the last accepted setpoint
  uint32_t command_age_ticks = 0;  // since the last fresh setpoint
  // Commands from the bus the joint refused (not allowed in its state or mode, beyond a limit) or
  // found stale, and the last of them: the endpoint answers it with an error_report.
  uint32_t refused_commands = 0;
  uint16_t last_refused_id = 0;
  uint8_t last_refused_length = 0;
  protocol::ErrorReason last_refused_reason = protocol::ErrorReason::refused;
};

// Control interrupt timing, from the HAL clock at each tick (read-only parameters).
struct TickTiming {
  uint32_t jitter_last_us = 0;  // |interval - period| of the last tick
  uint32_t jitter_max_us = 0;   // largest since reset
  uint32_t overruns = 0;        // intervals longer than 1.5 periods
};

// The fault checks' signals of the last tick, in float SI: what each threshold is compared with.
struct FaultMonitor {
  float residual_nm = 0;          // torque sensor - spring model
  float spring_torque_nm = 0;     // ks (theta_m/n - q) from the encoders
  float noise_nm = 0;             // the sensor's noise level
  float following_error_rad = 0;  // |q_r - q| while enabled in position mode, else 0
  float dob_excess_nm = 0;        // |tau_e - tau/n| while the drive is on, else 0
  int32_t motor_step_counts = 0;  // |change of the motor increment|
  int32_t link_step_counts = 0;   // |link increment|
};

// How close a run came to each threshold: `peaks` keeps the largest |value| of each of m's
// signals. Fed after every tick by whoever wants it (the no-false-positive tests check the margins
// with it); kept out of the tick, which only stores its signals.
inline void keep_peaks(FaultMonitor& peaks, const FaultMonitor& m) noexcept {
  const auto peak = [](float& so_far, float v) {
    const float a = v < 0.0f ? -v : v;
    if (a > so_far) so_far = a;
  };
  peak(peaks.residual_nm, m.residual_nm);
  peak(peaks.spring_torque_nm, m.spring_torque_nm);
  peak(peaks.noise_nm, m.noise_nm);
  peak(peaks.following_error_rad, m.following_error_rad);
  peak(peaks.dob_excess_nm, m.dob_excess_nm);
  if (m.motor_step_counts > peaks.motor_step_counts) peaks.motor_step_counts = m.motor_step_counts;
  if (m.link_step_counts > peaks.link_step_counts) peaks.link_step_counts = m.link_step_counts;
}

struct CommandCounters {
  uint32_t accepted = 0;
  uint32_t rejected = 0;  // out of range, non-finite, not allowed in this state
  uint32_t stale = 0;     // setpoints repeating the last sequence number
  uint32_t dropped = 0;   // queue full
  uint32_t taken() const noexcept { return accepted + rejected + stale; }  // off the queue
};

}  // namespace tjc::app
