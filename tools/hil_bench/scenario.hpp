// A bench scenario: what to do to a joint (steps), what to measure (checks) and when to stop
// (safety limits). Written once in TOML, run against the in-process SIL, joint_sil over
// SocketCAN, or a real board (docs/HIL_BENCH.md has the file format).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sil_config.hpp"

namespace tjc::bench {

enum class Action {
  enable,
  disable,
  quick_stop,
  clear_faults,
  mode,           // mode = "torque" | "position"
  set_param,      // name, value
  torque_step,    // torque_nm
  torque_sine,    // amplitude_nm, frequency_hz, offset_nm
  torque_chirp,   // amplitude_nm, f0_hz, f1_hz, offset_nm
  position_step,  // angle_rad
  position_sine,  // amplitude_rad, frequency_hz, offset_rad
  hold,           // keep sending the last setpoint
  wait,           // send nothing (no setpoints, no heartbeats)
  inject,         // fault = ..., value (SIL targets; lost_commands on every target)
};
const char* to_string(Action a);

// What a target can be made to suffer. All but lost_commands need the SIL.
enum class Injection {
  none,                  // clears every injection
  torque_sensor_stuck,   // the converter repeats its last reading
  torque_sensor_offset,  // value = Nm added to what the sensor sees (drift)
  motor_encoder_slip,    // value = counts lost at once on the motor encoder
  link_encoder_slip,     // value = counts lost at once on the link encoder
  overload,              // value = external torque on the link, Nm (a collision, a push)
  lost_commands,         // value = probability a setpoint is dropped (the bench drops it)
};
const char* to_string(Injection i);
bool needs_sil(Injection i);

struct Step {
  int line = 0;
  std::string label;  // for checks; default "step N" (1-based)
  Action action = Action::hold;
  double duration_s = 0.0;  // setpoint steps, hold, wait; state changes: 0
  double torque_nm = 0.0, amplitude = 0.0, offset = 0.0, frequency_hz = 0.0;
  double f0_hz = 0.0, f1_hz = 0.0, angle_rad = 0.0;
  bool log_sweep = false;
  std::string mode, param;
  double value = 0.0;
  Injection injection = Injection::none;
  std::string expect = "ok";  // state changes: "ok", "refused" or "fault"
};

enum class CheckKind {
  rms_torque_error,    // max_nm
  max_torque_error,    // max_nm
  rms_position_error,  // max_rad
  max_position_error,  // max_rad
  overshoot,           // max_percent (of the step of the labelled step)
  rise_time,           // max_s (10 % -> 90 %)
  settling_time,       // max_s, band_percent (default 2)
  bandwidth,           // min_hz: -3 dB of joint torque / reference over a chirp step
  reaction_time,       // max_s: from the step's start to state (fault | quick_stop | ...)
  fault,               // name (a fault bit), within_s: must latch within the window
  no_fault,            // no fault state in the window
  final_state,         // state at the end of the window
  max_joint_torque,    // max_nm: |measured torque| stays below throughout the window
  resonance_peak,      // max_ratio: peak of joint torque / reference over a chirp step, relative
                       // to its low-frequency gain
};
const char* to_string(CheckKind k);

struct Check {
  int line = 0;
  CheckKind kind = CheckKind::no_fault;
  std::string step;           // label of the step whose time span is the window; "" = all
  double from_s = 0.0;        // window start, relative to the step's start (or the run's)
  double to_s = -1.0;         // window end relative to the step's start; < 0: the step's end
  double limit = 0.0;         // max_* / min_hz / max_percent / max_s / max_ratio
  double band_percent = 2.0;  // settling_time
  std::string name;           // fault: its name; final_state / reaction_time: the state
  std::string description() const;
};

struct SafetyLimits {
  double max_joint_torque_nm = 30.0;
  double max_link_velocity_rad_s = 6.0;
  double min_angle_rad = -2.5;
  double max_angle_rad = 2.5;
};

struct SilSetup {  // ignored by CAN targets
  control::Compensation controller = control::Compensation::dob;
  bool link_locked = false;
  std::optional<uint64_t> seed;
  std::string config;  // joint_sil TOML, relative to the scenario file
};

struct Scenario {
  std::string file;
  std::string name;
  std::string description;
  double setpoint_rate_hz = 1000.0;
  double settle_s = 0.05;                    // after the last step, before the joint is disabled
  std::vector<std::string> expected_faults;  // faults the scenario causes on purpose
  SafetyLimits limits;
  SilSetup sil;
  std::vector<Step> steps;
  std::vector<Check> checks;

  bool needs_sil() const;  // an injection only the SIL can do
};

// Parses and validates a scenario file; every problem comes back with file and line.
std::vector<sil::ConfigIssue> load_scenario(const std::string& path, Scenario* out);
std::vector<sil::ConfigIssue> parse_scenario(const std::string& toml_text,
                                             const std::string& file_name, Scenario* out);

}  // namespace tjc::bench
