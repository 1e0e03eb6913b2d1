// Runs one scenario: the firmware's Joint application against the simulated joint, the timer
// interrupt played by a deterministic scheduler (or the wall clock in real-time mode).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::sil {

// One tick as logged (the CSV row): firmware telemetry plus the simulator's ground truth.
struct Sample {
  double t_s;
  double q_rad, q_ref_rad, dq_rad_s, theta_m_rad;
  double tau_nm;       // measured (torque sensor, as the firmware saw it)
  double tau_true_nm;  // the plant's joint torque
  double tau_ref_nm, tau_m_nm, tau_e_nm;
  uint8_t mode;
  uint16_t fault;
  uint8_t status;
};

struct RealtimeStats {
  bool enabled = false;
  bool sched_fifo = false;
  std::string sched_message;
  double jitter_p50_us = 0, jitter_p99_us = 0, jitter_max_us = 0;
  uint64_t overruns = 0;
};

// The firmware's control scalar: float (Cortex-M4F) or Q16 fixed point (FPU-less parts).
enum class ControlScalar { float32, fixed_q16 };

struct RunOptions {
  ControlScalar scalar = ControlScalar::float32;
  double duration_s = 0;  // 0: the scenario's default
  bool link_locked = false;
  bool realtime = false;
  // The host goes silent from this time on (no more setpoints): exercises the command timeout.
  // Negative: never.
  double command_dropout_s = -1.0;
  // Called about every 1 % of the run with the fraction done (progress display).
  std::function<void(double)> progress;
  // Every tick's sample as it is made. With keep_samples false the run stores none (constant
  // memory for any duration: joint_sil streams its CSV and computes the metrics online).
  std::function<void(const Sample&)> on_sample;
  bool keep_samples = true;
};

struct RunResult {
  std::string scenario;
  control::Compensation compensation;
  std::vector<Sample> samples;  // empty unless RunOptions::keep_samples
  RealtimeStats realtime;
};

// The simulated joint's parameters from the SIL configuration (no scenario overrides).
sim::SilJointParams sil_joint_params(const SilConfig& config, bool link_locked);

// Precondition: the config passed validate(). Deterministic for a given config (seed included).
RunResult run_scenario(const SilConfig& config, const ScenarioInfo& scenario,
                       control::Compensation compensation, const RunOptions& options);

}  // namespace tjc::sil
