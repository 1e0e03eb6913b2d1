#include "metrics.hpp"

#include <cmath>
#include <limits>

namespace tjc::sil {

namespace {

// Second-order section, bilinear transform with pre-warping; two make a 4th-order Butterworth
// (the 1/Q values of its pole pairs are 2 sin(pi/8) and 2 sin(3 pi/8)).
struct Biquad {
  double b0, b1, b2, a1, a2, z1 = 0, z2 = 0;
  static Biquad butterworth_high_pass(double cutoff_hz, double dt, double inv_q) {
    const double k = std::tan(3.14159265358979323846 * cutoff_hz * dt);
    const double norm = 1.0 / (1.0 + inv_q * k + k * k);
    return {norm, -2.0 * norm, norm, 2.0 * (k * k - 1.0) * norm, (1.0 - inv_q * k + k * k) * norm};
  }
  double step(double x) {  // transposed direct form II
    const double y = b0 * x + z1;
    z1 = b1 * x - a1 * y + z2;
    z2 = b2 * x - a2 * y;
    return y;
  }
};

}  // namespace

Metrics compute_metrics(const RunResult& run, const ScenarioInfo& scenario) {
  Metrics m;
  const auto& s = run.samples;
  if (s.empty()) return m;
  const double dt = s.size() > 1 ? s[1].t_s - s[0].t_s : 1e-3;
  // Oscillation: the torque error above 2 Hz (4th-order Butterworth high-pass), i.e. with the
  // tracking lag at the reference frequency (0.5 Hz in the paper's run) and its first harmonics
  // removed: what is left is ringing and chatter.
  Biquad hp1 = Biquad::butterworth_high_pass(2.0, dt, 0.54119610);
  Biquad hp2 = Biquad::butterworth_high_pass(2.0, dt, 1.30656296);
  double sq = 0, sq_meas = 0, sq_osc = 0, sq_pos = 0;
  size_t saturated = 0, counted = 0;
  const double start_s = metrics_start_s(scenario, s.back().t_s + dt);
  for (const Sample& x : s) {
    const double oscillation = hp2.step(hp1.step(x.tau_ref_nm - x.tau_true_nm));
    if (x.t_s < start_s) continue;
    ++counted;
    sq_osc += oscillation * oscillation;
    m.oscillation_peak_nm = std::fmax(m.oscillation_peak_nm, std::fabs(oscillation));
    const double e = x.tau_ref_nm - x.tau_true_nm;
    const double em = x.tau_ref_nm - x.tau_nm;
    sq += e * e;
    sq_meas += em * em;
    m.max_torque_error_nm = std::fmax(m.max_torque_error_nm, std::fabs(e));
    const double ep = x.q_ref_rad - x.q_rad;
    sq_pos += ep * ep;
    m.max_position_error_rad = std::fmax(m.max_position_error_rad, std::fabs(ep));
    if (x.status & app::kStatusOutputSaturated) ++saturated;
    if (x.fault) ++m.fault_ticks;
  }
  const double n = static_cast<double>(counted > 0 ? counted : 1);
  m.rms_torque_error_nm = std::sqrt(sq / n);
  m.rms_torque_error_measured_nm = std::sqrt(sq_meas / n);
  m.oscillation_rms_nm = std::sqrt(sq_osc / n);
  m.saturation_fraction = static_cast<double>(saturated) / n;
  if (scenario.mode == app::ControlMode::position) {
    m.rms_position_error_rad = std::sqrt(sq_pos / n);
  } else {
    m.rms_position_error_rad = m.max_position_error_rad = std::numeric_limits<double>::quiet_NaN();
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.overshoot_pct = m.rise_time_s = m.settling_time_s = nan;
  if (scenario.step_signal != StepSignal::none) {
    auto value = [&](const Sample& x) {
      return scenario.step_signal == StepSignal::joint_torque ? x.tau_true_nm : x.q_rad;
    };
    const double size = scenario.step_size;
    double initial = 0;
    double peak = -std::numeric_limits<double>::infinity();
    double t10 = nan, t90 = nan, last_out = scenario.step_time_s;
    for (const Sample& x : s) {
      if (x.t_s < scenario.step_time_s) {
        initial = value(x);
        continue;
      }
      const double frac = (value(x) - initial) / size;
      peak = std::fmax(peak, frac);
      if (std::isnan(t10) && frac >= 0.1) t10 = x.t_s;
      if (std::isnan(t90) && frac >= 0.9) t90 = x.t_s;
      if (std::fabs(frac - 1.0) > 0.02) last_out = x.t_s + dt;
    }
    m.overshoot_pct = std::fmax(0.0, (peak - 1.0) * 100.0);
    m.rise_time_s = t90 - t10;
    m.settling_time_s = last_out >= s.back().t_s ? nan : last_out - scenario.step_time_s;
  }
  return m;
}

double metrics_start_s(const ScenarioInfo& scenario, double duration_s) {
  return std::fmin(scenario.metrics_start_s, 0.5 * duration_s);
}

std::vector<std::pair<std::string, double>> metric_fields(const Metrics& m) {
  return {{"rms_torque_error_nm", m.rms_torque_error_nm},
          {"max_torque_error_nm", m.max_torque_error_nm},
          {"rms_torque_error_measured_nm", m.rms_torque_error_measured_nm},
          {"oscillation_peak_nm", m.oscillation_peak_nm},
          {"oscillation_rms_nm", m.oscillation_rms_nm},
          {"rms_position_error_rad", m.rms_position_error_rad},
          {"max_position_error_rad", m.max_position_error_rad},
          {"overshoot_pct", m.overshoot_pct},
          {"rise_time_s", m.rise_time_s},
          {"settling_time_s", m.settling_time_s},
          {"saturation_fraction", m.saturation_fraction},
          {"fault_ticks", static_cast<double>(m.fault_ticks)}};
}

}  // namespace tjc::sil
