#include "metrics.hpp"

#include <cmath>
#include <limits>

namespace tjc::sil {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Second-order section, bilinear transform with pre-warping; two make a 4th-order Butterworth
// (the 1/Q values of its pole pairs are 2 sin(pi/8) and 2 sin(3 pi/8)).
template <class Biquad>
Biquad butterworth_high_pass(double cutoff_hz, double dt, double inv_q) {
  const double k = std::tan(3.14159265358979323846 * cutoff_hz * dt);
  const double norm = 1.0 / (1.0 + inv_q * k + k * k);
  return {norm, -2.0 * norm, norm, 2.0 * (k * k - 1.0) * norm, (1.0 - inv_q * k + k * k) * norm};
}

}  // namespace

double MetricsAccumulator::Biquad::step(double x) {  // transposed direct form II
  const double y = b0 * x + z1;
  z1 = b1 * x - a1 * y + z2;
  z2 = b2 * x - a2 * y;
  return y;
}

// Oscillation: the torque error above 2 Hz (4th-order Butterworth high-pass), i.e. with the
// tracking lag at the reference frequency (0.5 Hz in the paper's run) and its first harmonics
// removed: what is left is ringing and chatter.
MetricsAccumulator::MetricsAccumulator(const ScenarioInfo& scenario, double dt_s, double duration_s)
    : scenario_(scenario),
      dt_s_(dt_s),
      start_s_(metrics_start_s(scenario, duration_s)),
      hp1_(butterworth_high_pass<Biquad>(2.0, dt_s, 0.54119610)),
      hp2_(butterworth_high_pass<Biquad>(2.0, dt_s, 1.30656296)),
      peak_(-std::numeric_limits<double>::infinity()),
      t10_(kNan),
      t90_(kNan),
      last_out_(scenario.step_time_s) {}

void MetricsAccumulator::add(const Sample& x) {
  ++seen_;
  last_t_s_ = x.t_s;
  const double oscillation = hp2_.step(hp1_.step(x.tau_ref_nm - x.tau_true_nm));
  if (scenario_.step_signal != StepSignal::none) {
    const double value =
        scenario_.step_signal == StepSignal::joint_torque ? x.tau_true_nm : x.q_rad;
    if (x.t_s < scenario_.step_time_s) {
      initial_ = value;
    } else {
      const double frac = (value - initial_) / scenario_.step_size;
      peak_ = std::fmax(peak_, frac);
      if (std::isnan(t10_) && frac >= 0.1) t10_ = x.t_s;
      if (std::isnan(t90_) && frac >= 0.9) t90_ = x.t_s;
      if (std::fabs(frac - 1.0) > 0.02) last_out_ = x.t_s + dt_s_;
    }
  }
  if (x.t_s < start_s_) return;
  ++counted_;
  sq_osc_ += oscillation * oscillation;
  m_.oscillation_peak_nm = std::fmax(m_.oscillation_peak_nm, std::fabs(oscillation));
  const double e = x.tau_ref_nm - x.tau_true_nm;
  const double em = x.tau_ref_nm - x.tau_nm;
  sq_ += e * e;
  sq_meas_ += em * em;
  m_.max_torque_error_nm = std::fmax(m_.max_torque_error_nm, std::fabs(e));
  const double ep = x.q_ref_rad - x.q_rad;
  sq_pos_ += ep * ep;
  m_.max_position_error_rad = std::fmax(m_.max_position_error_rad, std::fabs(ep));
  if (x.status & app::kStatusOutputSaturated) ++saturated_;
  if (x.fault) ++m_.fault_ticks;
}

Metrics MetricsAccumulator::finish() const {
  Metrics m = m_;
  if (seen_ == 0) return Metrics{};
  const double n = static_cast<double>(counted_ > 0 ? counted_ : 1);
  m.rms_torque_error_nm = std::sqrt(sq_ / n);
  m.rms_torque_error_measured_nm = std::sqrt(sq_meas_ / n);
  m.oscillation_rms_nm = std::sqrt(sq_osc_ / n);
  m.saturation_fraction = static_cast<double>(saturated_) / n;
  if (scenario_.mode == app::ControlMode::position) {
    m.rms_position_error_rad = std::sqrt(sq_pos_ / n);
  } else {
    m.rms_position_error_rad = m.max_position_error_rad = kNan;
  }
  m.overshoot_pct = m.rise_time_s = m.settling_time_s = kNan;
  if (scenario_.step_signal != StepSignal::none) {
    m.overshoot_pct = std::fmax(0.0, (peak_ - 1.0) * 100.0);
    m.rise_time_s = t90_ - t10_;
    m.settling_time_s = last_out_ >= last_t_s_ ? kNan : last_out_ - scenario_.step_time_s;
  }
  return m;
}

Metrics compute_metrics(const RunResult& run, const ScenarioInfo& scenario) {
  const auto& s = run.samples;
  if (s.empty()) return Metrics{};
  const double dt = s.size() > 1 ? s[1].t_s - s[0].t_s : 1e-3;
  MetricsAccumulator acc(scenario, dt, s.back().t_s + dt);
  for (const Sample& x : s) acc.add(x);
  return acc.finish();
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
