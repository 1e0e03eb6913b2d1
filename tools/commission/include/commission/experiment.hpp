// An experiment on the in-process SIL joint: the firmware (app::Joint) configured as the
// commissioning step asks, against a simulated joint whose plant and sensors may differ from what
// the firmware believes. It records what the raw-tick stream carries (the HAL's inputs and the
// drive's reply, per tick), plus the simulator's ground truth for reports and tests.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "app/joint_config.hpp"
#include "app/joint_types.hpp"
#include "sil_config.hpp"

namespace tjc::commission {

// One tick as the raw_tick message carries it (firmware/protocol/spec/joint_protocol.toml).
struct RawTick {
  double t_s = 0;
  int32_t motor_counts = 0;  // as read (wraps)
  uint32_t link_code = 0;
  int32_t torque_code = 0;
  float applied_nm = 0;  // the drive's reply to the tick's command
  float command_nm = 0;  // the tick's output
  uint16_t faults = 0;
  uint8_t state = 0;  // app::DriveState
  // Ground truth (SIL only; NaN from a recorded log).
  double tau_true_nm = 0;
  double tau_ref_nm = 0;
};

struct Experiment {
  app::ControlMode mode = app::ControlMode::torque;
  bool link_locked = true;
  bool drive_on = true;  // false: the joint stays disabled (rest statistics)
  double duration_s = 1.0;
  // The setpoint at time t (torque mode: joint torque in Nm; position mode: link angle in rad,
  // velocity_ref the derivative).
  std::function<double(double)> reference;
  std::function<double(double)> velocity_reference;
  // Abort limits (the joint is disabled at once and the run ends): |q - q0| beyond the window,
  // |q'| beyond the velocity limit. 0: off.
  double angle_window_rad = 0;
  double velocity_limit_rad_s = 0;
  uint64_t seed_offset = 0;  // varies the sensor noise between experiments on one joint
  // The simulated joint's sensor faults (hil_bench's drift and gain cases): added to the torque
  // the sensor sees from this time on.
  double injected_offset_nm = 0;
  double injected_offset_time_s = -1;
};

struct ExperimentResult {
  std::vector<RawTick> ticks;
  bool aborted = false;
  uint16_t faults = 0;  // faults the joint raised (the run stopped at the first)
  std::string problem;  // why it aborted (empty otherwise)
  bool left_disabled = false;
};

// Runs `experiment` with the firmware configured as `firmware` against the plant and sensors of
// `truth`. Precondition: truth passed sil::validate; a configuration app::validate rejects is a
// problem, nothing runs. Deterministic for given inputs.
ExperimentResult run_experiment(const sil::SilConfig& truth, const app::JointConfig& firmware,
                                const Experiment& experiment);

}  // namespace tjc::commission
