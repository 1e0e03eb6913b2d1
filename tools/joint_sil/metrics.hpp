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

// The metrics computed online, one sample at a time (constant memory however long the run):
// add() every sample of the run in order, then finish().
class MetricsAccumulator {
 public:
  // dt_s: the sample period; duration_s: the run's length (it places the metrics window).
  MetricsAccumulator(const ScenarioInfo& scenario, double dt_s, double duration_s);
  void add(const Sample& x);
  Metrics finish() const;

 private:
  struct Biquad {
    double b0, b1, b2, a1, a2, z1 = 0, z2 = 0;
    double step(double x);
  };
  const ScenarioInfo& scenario_;
  double dt_s_;
  double start_s_;
  Biquad hp1_, hp2_;
  Metrics m_;
  double sq_ = 0, sq_meas_ = 0, sq_osc_ = 0, sq_pos_ = 0;
  size_t saturated_ = 0, counted_ = 0, seen_ = 0;
  double last_t_s_ = 0;
  // Step metrics.
  double initial_ = 0, peak_, t10_, t90_, last_out_;
};

// The same metrics from a run that kept its samples (tests).
Metrics compute_metrics(const RunResult& run, const ScenarioInfo& scenario);

// Where the metrics window starts: the scenario's start-up window, or the middle of a run too
// short for it.
double metrics_start_s(const ScenarioInfo& scenario, double duration_s);

// Metric names and values in a fixed order (table and JSON share it).
std::vector<std::pair<std::string, double>> metric_fields(const Metrics& m);

}  // namespace tjc::sil
