// What a bench run leaves behind: JUnit XML for CI, a Markdown report with a plot per scenario,
// the per-scenario telemetry as CSV, and (written by main as it runs) the candump log.
#pragma once

#include <string>
#include <vector>

#include "checks.hpp"
#include "runner.hpp"

namespace tjc::bench {

// What a run's reports say about it besides the results.
struct RunInfo {
  std::string target;      // "sil (in-process, node 1)", "can (can0, node 3)"
  std::string commit;      // the source tree hil_bench was built from (git describe)
  bool simulated = false;  // times are the SIL's simulated seconds
  std::string base_dir;    // paths are written relative to this folder ("": as given)
};

std::string junit_xml(const std::vector<ScenarioResult>& results, const RunInfo& info);
std::string junit_xml(const std::vector<ScenarioResult>& results, const std::string& target);
// Per-scenario telemetry: t, torque, commanded torque, angle, commanded angle, state, step.
// Empty on success, else the error naming the file.
std::string write_samples_csv(const std::string& path, const RunRecord& record);
// What the plot marks: t_s,kind,label rows - each step's start (kind step: "label (action)"),
// each injection (inject: "torque_sensor_stuck 1"), each fault as it latches (fault: the new
// bits' names).
std::string write_events_csv(const std::string& path, const Scenario& scenario,
                             const RunRecord& record);
std::string markdown_report(const std::vector<ScenarioResult>& results, const RunInfo& info,
                            const std::vector<std::string>& plots);
// `path` relative to the folder `base` (as given when base is empty or no relative path exists).
std::string relative_to(const std::string& path, const std::string& base);
// File-name form of a scenario name.
std::string slug(const std::string& name);

}  // namespace tjc::bench
