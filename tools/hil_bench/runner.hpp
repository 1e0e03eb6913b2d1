// Runs one scenario on a target: its steps in order, setpoints at the scenario's rate, the
// joint's telemetry recorded; safety limits abort the run. Whatever happens the joint is left
// disabled and the parameters the scenario changed are restored.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bench_target.hpp"
#include "scenario.hpp"

namespace tjc::bench {

// One telemetry_fast frame with what the bench was commanding when it arrived.
struct Sample {
  double t_s;  // since the scenario's start
  float torque_nm, angle_rad, velocity_rad_s, motor_torque_nm, dob_nm;
  uint8_t state, mode;
  double torque_cmd_nm;  // NaN when not commanding torque
  double angle_cmd_rad;  // NaN when not commanding position
  int step;              // index of the step running, -1 before/after
};

// One telemetry_slow frame (100 Hz) paired with the telemetry_fast of the same tick: the torque
// loop's own reference, also in position mode.
struct SlowSample {
  double t_s;
  float torque_ref_nm, torque_nm;
  uint16_t faults;
  int step;
};

struct StepSpan {
  double start_s = 0, end_s = 0;
  bool ran = false;
  bool skipped = false;  // an injection this target cannot do
  std::string error;     // a state change or parameter write that did not go as expected
};

struct RunRecord {
  std::string target;
  std::vector<Sample> fast;
  std::vector<SlowSample> slow;
  std::vector<StepSpan> spans;                             // one per step
  std::vector<std::pair<double, uint16_t>> fault_reports;  // time, all latched bits
  uint16_t faults_seen = 0;                                // every bit latched during the run
  bool aborted = false;
  std::string abort_reason;
  std::string setup_error;  // the target did not answer or could not be prepared
  double end_s = 0;
  uint64_t setpoints_sent = 0, setpoints_dropped = 0;
  // What was tested, as the joint reports it: its protocol version and spec hash (version
  // request), its firmware version and every readable parameter (name, value with unit) as they
  // were at the start (read after the run, once the scenario's writes were restored).
  std::string protocol_version;  // "1.0"
  uint32_t spec_hash = 0;
  std::string firmware_version;  // "0x00010000" ("" when unread)
  std::vector<std::pair<std::string, std::string>> parameters;
};

struct RunnerOptions {
  // Called with every frame sent or received (the run's candump log).
  std::function<void(const hal::CanFrame&, bool sent)> on_frame;
  std::function<void(const std::string&)> progress;
  uint64_t seed = 1;  // lost_commands draws
};

RunRecord run_scenario(const Scenario& scenario, Target& target, const RunnerOptions& options);

}  // namespace tjc::bench
