// What a bench run leaves behind: JUnit XML for CI, a Markdown report with a plot per scenario,
// the per-scenario telemetry as CSV, and (written by main as it runs) the candump log.
#pragma once

#include <string>
#include <vector>

#include "checks.hpp"
#include "runner.hpp"

namespace tjc::bench {

std::string junit_xml(const std::vector<ScenarioResult>& results, const std::string& target);
// Per-scenario telemetry: t, torque, commanded torque, angle, commanded angle, state, step.
// Empty on success, else the error naming the file.
std::string write_samples_csv(const std::string& path, const RunRecord& record);
std::string markdown_report(const std::vector<ScenarioResult>& results, const std::string& target,
                            const std::vector<std::string>& plots);
// File-name form of a scenario name.
std::string slug(const std::string& name);

}  // namespace tjc::bench
