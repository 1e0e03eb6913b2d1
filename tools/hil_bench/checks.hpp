// A scenario's checks evaluated on what the run recorded, plus the checks every scenario gets:
// no unexpected fault, every step did what it expected, no safety limit hit.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "runner.hpp"
#include "scenario.hpp"

namespace tjc::bench {

struct CheckResult {
  std::string name;  // what was checked
  bool passed = false;
  bool skipped = false;  // its step did not run on this target
  double measured = 0;   // the metric (NaN when it could not be measured)
  double limit = 0;
  std::string message;  // "0.021 Nm <= 0.035 Nm", or why it failed
};

struct ScenarioResult {
  std::string scenario;
  std::string file;
  bool passed = false;
  bool skipped = false;  // the target cannot run it (e.g. an injection without the SIL)
  std::string error;     // setup error: the target did not answer
  std::vector<CheckResult> checks;
  double duration_s = 0;  // the target's time: simulated seconds on the SIL
  // What the joint reported (RunRecord's): protocol version, spec hash, firmware version and its
  // readable parameters.
  std::string protocol_version;
  uint32_t spec_hash = 0;
  std::string firmware_version;
  std::vector<std::pair<std::string, std::string>> parameters;
};

ScenarioResult evaluate(const Scenario& scenario, const RunRecord& record);

// Helpers, exposed for tests.
struct StepResponse {
  double overshoot_percent = 0, rise_time_s = 0, settling_time_s = 0;
  bool rose = false, settled = false;
};
// The response of `values` (at `times`, from the step's start) to a step from `initial` to
// `target`; settling within band_percent of the change.
StepResponse step_response(const std::vector<double>& times, const std::vector<double>& values,
                           double initial, double target, double band_percent);

}  // namespace tjc::bench
