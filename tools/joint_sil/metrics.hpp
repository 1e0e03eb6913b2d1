// Summary metrics of one run (printed, and written to the summary JSON).
#pragma once

#include <string>
#include <vector>

#include "sil_runner.hpp"

namespace tjc::sil {

// Computed from the scenario's metrics_start_s on (step metrics use the whole run).
struct Metrics {
  double rms_torque_error_nm = 0;  // tau_ref - tau_true
  double max_torque_error_nm = 0;
  double rms_torque_error_measured_nm = 0;  // tau_ref - tau as the sensor saw it
  // The torque error above 2 Hz (ringing and chatter, the tracking lag removed): its largest
  // excursion (the oscillation's amplitude) and its RMS (which sensor noise dominates).
  double oscillation_peak_nm = 0;
  double oscillation_rms_nm = 0;
  double rms_position_error_rad = 0;  // q_ref - q (position scenarios)
  double max_position_error_rad = 0;
  double saturation_fraction = 0;  // ticks with the motor command at its limit
  // Step scenarios only (NaN otherwise): the stepped signal relative to the step size.
  double overshoot_pct = 0;
  double rise_time_s = 0;      // 10 % -> 90 %
  double settling_time_s = 0;  // last exit from the 2 % band, after the step
  int fault_ticks = 0;
};

Metrics compute_metrics(const RunResult& run, const ScenarioInfo& scenario);

// Where the metrics window starts: the scenario's start-up window, or the middle of a run too
// short for it.
double metrics_start_s(const ScenarioInfo& scenario, double duration_s);

// Metric names and values in a fixed order (table and JSON share it).
std::vector<std::pair<std::string, double>> metric_fields(const Metrics& m);

}  // namespace tjc::sil
