#include "checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "joint_client.hpp"

namespace tjc::bench {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kStateNames[] = {"disabled", "ready", "enabled", "quick_stop", "fault"};

struct Window {
  double from, to;
  const Step* step = nullptr;
  const StepSpan* span = nullptr;
  bool contains(double t) const { return t >= from && t <= to; }
};

bool has_fault(uint16_t bits, const std::string& name) {
  const std::string names = "," + client::fault_names(bits) + ",";
  return names.find("," + name + ",") != std::string::npos;
}

template <class... Args>
std::string format(const char* fmt, Args... args) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// Amplitude of y against sin/cos of `phase` plus an offset, by least squares (3x3 normal
// equations, solved by Cramer's rule).
double fitted_amplitude(const std::vector<double>& phase, const std::vector<double>& y) {
  double m[3][3] = {}, r[3] = {};
  for (size_t i = 0; i < y.size(); ++i) {
    const double b[3] = {std::sin(phase[i]), std::cos(phase[i]), 1.0};
    for (int j = 0; j < 3; ++j) {
      r[j] += b[j] * y[i];
      for (int k = 0; k < 3; ++k) m[j][k] += b[j] * b[k];
    }
  }
  const auto det3 = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  const double d = det3(m);
  if (std::fabs(d) < 1e-12) return kNaN;
  double coef[2];
  for (int c = 0; c < 2; ++c) {
    double a[3][3];
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) a[j][k] = k == c ? r[j] : m[j][k];
    }
    coef[c] = det3(a) / d;
  }
  return std::hypot(coef[0], coef[1]);
}

double chirp_phase(const Step& s, double t) {
  const double T = s.duration_s;
  if (s.log_sweep && s.f1_hz != s.f0_hz) {
    const double k = std::log(s.f1_hz / s.f0_hz);
    return 2 * kPi * s.f0_hz * T * (std::exp(k * t / T) - 1.0) / k;
  }
  return 2 * kPi * (s.f0_hz * t + (s.f1_hz - s.f0_hz) * t * t / (2 * T));
}
double chirp_frequency(const Step& s, double t) {
  const double T = s.duration_s;
  if (s.log_sweep && s.f1_hz != s.f0_hz) return s.f0_hz * std::pow(s.f1_hz / s.f0_hz, t / T);
  return s.f0_hz + (s.f1_hz - s.f0_hz) * t / T;
}

class Evaluator {
 public:
  Evaluator(const Scenario& sc, const RunRecord& r) : sc_(sc), r_(r) {}

  CheckResult run(const Check& c) {
    CheckResult res;
    res.name = c.description();
    res.limit = c.limit;
    res.measured = kNaN;
    Window w{};
    if (!window(c, w)) {
      res.skipped = true;
      res.passed = true;
      res.message = "step '" + c.step + "' did not run on this target";
      return res;
    }
    switch (c.kind) {
      case CheckKind::rms_torque_error:
      case CheckKind::max_torque_error: {
        const bool rms = c.kind == CheckKind::rms_torque_error;
        res.measured = torque_error(w, rms);
        return bound(res, res.measured, c.limit, "Nm");
      }
      case CheckKind::rms_position_error:
      case CheckKind::max_position_error: {
        double sum = 0, peak = 0;
        size_t n = 0;
        for (const Sample& s : r_.fast) {
          if (!w.contains(s.t_s) || std::isnan(s.angle_cmd_rad)) continue;
          const double e = s.angle_cmd_rad - static_cast<double>(s.angle_rad);
          sum += e * e;
          peak = std::max(peak, std::fabs(e));
          ++n;
        }
        res.measured = n == 0 ? kNaN
                       : c.kind == CheckKind::rms_position_error
                           ? std::sqrt(sum / static_cast<double>(n))
                           : peak;
        return bound(res, res.measured, c.limit, "rad");
      }
      case CheckKind::max_joint_torque: {
        double peak = kNaN;
        for (const Sample& s : r_.fast) {
          if (!w.contains(s.t_s)) continue;
          const double v = std::fabs(static_cast<double>(s.torque_nm));
          peak = std::isnan(peak) ? v : std::max(peak, v);
        }
        res.measured = peak;
        return bound(res, peak, c.limit, "Nm");
      }
      case CheckKind::overshoot:
      case CheckKind::rise_time:
      case CheckKind::settling_time: {
        const StepResponse sr = response(w, c.band_percent);
        if (c.kind == CheckKind::overshoot) {
          res.measured = sr.overshoot_percent;
          return bound(res, res.measured, c.limit, "%");
        }
        if (c.kind == CheckKind::rise_time) {
          res.measured = sr.rose ? sr.rise_time_s : kNaN;
          return bound(res, res.measured, c.limit, "s");
        }
        res.measured = sr.settled ? sr.settling_time_s : kNaN;
        return bound(res, res.measured, c.limit, "s");
      }
      case CheckKind::bandwidth: {
        res.measured = bandwidth(w);
        res.passed = !std::isnan(res.measured) && res.measured >= c.limit;
        res.message = std::isnan(res.measured)
                          ? "could not be measured (not a chirp step, or too few samples)"
                          : format("%.3g Hz, at least %.3g Hz", res.measured, c.limit);
        return res;
      }
      case CheckKind::resonance_peak: {
        const auto [ratio, at_hz] = resonance_peak(w);
        res.measured = ratio;
        res.passed = !std::isnan(ratio) && ratio <= c.limit;
        res.message = std::isnan(ratio)
                          ? "could not be measured (not a chirp step, or too few samples)"
                          : format(
                                "peak %.3gx the low-frequency gain (%+.1f dB) at %.3g Hz, at "
                                "most %.3gx",
                                ratio, 20.0 * std::log10(ratio), at_hz, c.limit);
        return res;
      }
      case CheckKind::reaction_time: {
        for (const Sample& s : r_.fast) {
          if (w.contains(s.t_s) && state_name(s.state) == c.name) {
            res.measured = s.t_s - w.from;
            break;
          }
        }
        if (std::isnan(res.measured)) {
          res.message = "the joint never reached " + c.name;
          return res;
        }
        return bound(res, res.measured, c.limit, "s");
      }
      case CheckKind::fault: {
        const double until = c.limit > 0 ? w.from + c.limit : w.to;
        for (const auto& [t, bits] : r_.fault_reports) {
          if (t >= w.from && t <= until && has_fault(bits, c.name)) {
            res.measured = t - w.from;
            res.passed = true;
            res.message = format("latched after %.4g s", res.measured);
            return res;
          }
        }
        res.message = c.name + " did not latch" +
                      (c.limit > 0 ? format(" within %.3g s", c.limit) : std::string());
        return res;
      }
      case CheckKind::no_fault: {
        for (const Sample& s : r_.fast) {
          if (w.contains(s.t_s) && s.state == 4) {
            res.measured = s.t_s;
            res.message = format("fault at %.4g s", s.t_s);
            return res;
          }
        }
        res.passed = true;
        res.message = "no fault";
        return res;
      }
      case CheckKind::final_state: {
        const Sample* last = nullptr;
        for (const Sample& s : r_.fast) {
          if (w.contains(s.t_s)) last = &s;
        }
        if (last == nullptr) {
          res.message = "no telemetry in the window";
          return res;
        }
        res.passed = state_name(last->state) == c.name;
        res.message = std::string("ended ") + state_name(last->state);
        return res;
      }
    }
    return res;
  }

 private:
  static std::string state_name(uint8_t s) { return s < 5 ? kStateNames[s] : "?"; }

  bool window(const Check& c, Window& w) const {
    if (c.step.empty()) {
      w.from = c.from_s;
      w.to = c.to_s < 0 ? r_.end_s : c.to_s;
      return true;
    }
    for (size_t i = 0; i < sc_.steps.size(); ++i) {
      if (sc_.steps[i].label != c.step) continue;
      const StepSpan& span = r_.spans[i];
      if (!span.ran || span.skipped) return false;
      w.step = &sc_.steps[i];
      w.span = &span;
      w.from = span.start_s + c.from_s;
      w.to = c.to_s < 0 ? span.end_s : span.start_s + c.to_s;
      return true;
    }
    return false;
  }

  static CheckResult& bound(CheckResult& res, double measured, double limit, const char* unit) {
    if (std::isnan(measured)) {
      res.message = "could not be measured (no samples in the window)";
      return res;
    }
    res.passed = measured <= limit;
    char buf[128];
    std::snprintf(buf, sizeof buf, "%.4g %s %s %.4g %s", measured, unit, res.passed ? "<=" : ">",
                  limit, unit);
    res.message = buf;
    return res;
  }

  // Torque mode: the bench's setpoint against the measured torque (1 kHz); position mode: the
  // torque loop's own reference from telemetry_slow (100 Hz).
  double torque_error(const Window& w, bool rms) const {
    double sum = 0, peak = 0;
    size_t n = 0;
    for (const Sample& s : r_.fast) {
      if (!w.contains(s.t_s) || std::isnan(s.torque_cmd_nm)) continue;
      const double e = s.torque_cmd_nm - static_cast<double>(s.torque_nm);
      sum += e * e;
      peak = std::max(peak, std::fabs(e));
      ++n;
    }
    if (n == 0) {
      for (const SlowSample& s : r_.slow) {
        if (!w.contains(s.t_s)) continue;
        const double e = static_cast<double>(s.torque_ref_nm) - static_cast<double>(s.torque_nm);
        sum += e * e;
        peak = std::max(peak, std::fabs(e));
        ++n;
      }
    }
    if (n == 0) return kNaN;
    return rms ? std::sqrt(sum / static_cast<double>(n)) : peak;
  }

  StepResponse response(const Window& w, double band) const {
    std::vector<double> t, v;
    const bool position = w.step->action == Action::position_step;
    double initial = kNaN;
    for (const Sample& s : r_.fast) {
      const auto value = static_cast<double>(position ? s.angle_rad : s.torque_nm);
      if (s.t_s < w.from) initial = value;  // the last value before the step
      if (!w.contains(s.t_s)) continue;
      t.push_back(s.t_s - w.from);
      v.push_back(value);
    }
    if (v.empty()) return {};
    if (std::isnan(initial)) initial = v.front();
    const double target = position ? w.step->angle_rad : w.step->torque_nm;
    return step_response(t, v, initial, target, band);
  }

  // Joint torque / reference over a chirp: least-squares amplitudes over windows of two whole
  // cycles of the sweep (so sin and cos are orthogonal in each), with each window's frequency.
  // False when the step is no chirp or too few windows were recorded.
  bool gain_curve(const Window& w, std::vector<double>& freq, std::vector<double>& gain) const {
    const Step& s = *w.step;
    if (s.action != Action::torque_chirp || s.amplitude <= 0) return false;
    constexpr double kCyclesPerWindow = 2.0;
    std::vector<double> phase, y;
    long current = -1;
    double t_sum = 0;
    const auto close_window = [&] {
      if (phase.size() >= 12) {
        freq.push_back(chirp_frequency(s, t_sum / static_cast<double>(phase.size())));
        gain.push_back(fitted_amplitude(phase, y) / s.amplitude);
      }
      phase.clear();
      y.clear();
      t_sum = 0;
    };
    for (const Sample& smp : r_.fast) {
      if (!w.contains(smp.t_s)) continue;
      const double t = smp.t_s - w.span->start_s;
      const double ph = chirp_phase(s, t);
      const auto k = static_cast<long>(ph / (2 * kPi * kCyclesPerWindow));
      if (k != current) {
        close_window();
        current = k;
      }
      phase.push_back(ph);
      y.push_back(static_cast<double>(smp.torque_nm));
      t_sum += t;
    }
    close_window();
    return gain.size() >= 6;
  }

  // The largest gain of the chirp relative to the first window's (the low-frequency gain), and
  // the frequency where it is; NaN when it cannot be measured.
  std::pair<double, double> resonance_peak(const Window& w) const {
    std::vector<double> freq, gain;
    if (!gain_curve(w, freq, gain) || !(gain[0] > 0)) return {kNaN, kNaN};
    size_t peak = 0;
    for (size_t i = 1; i < gain.size(); ++i) {
      if (gain[i] > gain[peak]) peak = i;
    }
    return {gain[peak] / gain[0], freq[peak]};
  }

  // -3 dB of the gain curve; the low-frequency gain is the first window's (the sweep must start
  // well below the bandwidth).
  double bandwidth(const Window& w) const {
    std::vector<double> freq, gain;
    if (!gain_curve(w, freq, gain)) return kNaN;
    const double g0 = gain[0];
    const double threshold = g0 / std::sqrt(2.0);
    for (size_t i = 1; i < gain.size(); ++i) {
      if (gain[i] < threshold) {
        return freq[i - 1] +
               (freq[i] - freq[i - 1]) * (gain[i - 1] - threshold) / (gain[i - 1] - gain[i]);
      }
    }
    return freq.back();  // no -3 dB point inside the sweep: at least its last frequency
  }

  const Scenario& sc_;
  const RunRecord& r_;
};

}  // namespace

StepResponse step_response(const std::vector<double>& times, const std::vector<double>& values,
                           double initial, double target, double band_percent) {
  StepResponse r;
  const double change = target - initial;
  if (values.empty() || change == 0.0) return r;
  const double dir = change > 0 ? 1.0 : -1.0;
  double peak = -std::numeric_limits<double>::infinity();
  double t10 = kNaN, t90 = kNaN;
  const double band = std::fabs(change) * band_percent / 100.0;
  double last_outside = kNaN;
  for (size_t i = 0; i < values.size(); ++i) {
    const double progress = (values[i] - initial) / change;  // 0 at the start, 1 at the target
    peak = std::max(peak, dir * (values[i] - target));
    if (std::isnan(t10) && progress >= 0.1) t10 = times[i];
    if (std::isnan(t90) && progress >= 0.9) t90 = times[i];
    if (std::fabs(values[i] - target) > band) last_outside = times[i];
  }
  r.overshoot_percent = std::max(0.0, peak) / std::fabs(change) * 100.0;
  r.rose = !std::isnan(t10) && !std::isnan(t90);
  r.rise_time_s = r.rose ? t90 - t10 : kNaN;
  // Settled if the last sample is in the band; the settling time is when it last left it.
  r.settled = std::fabs(values.back() - target) <= band;
  r.settling_time_s = !r.settled ? kNaN : (std::isnan(last_outside) ? 0.0 : last_outside);
  return r;
}

ScenarioResult evaluate(const Scenario& sc, const RunRecord& r) {
  ScenarioResult out;
  out.scenario = sc.name;
  out.file = sc.file;
  out.duration_s = r.end_s;
  out.protocol_version = r.protocol_version;
  out.spec_hash = r.spec_hash;
  out.firmware_version = r.firmware_version;
  out.parameters = r.parameters;
  if (!r.setup_error.empty()) {
    out.error = r.setup_error;
    return out;
  }
  Evaluator ev(sc, r);
  for (const Check& c : sc.checks) out.checks.push_back(ev.run(c));

  // What every scenario checks.
  CheckResult safety;
  safety.name = "safety limits";
  safety.passed = !r.aborted;
  safety.message = r.aborted ? r.abort_reason : "within the limits";
  out.checks.push_back(safety);
  uint16_t expected = 0;
  for (const std::string& name : sc.expected_faults) {
    for (int bit = 0; bit < 16; ++bit) {
      if (has_fault(static_cast<uint16_t>(1u << bit), name)) {
        expected = static_cast<uint16_t>(expected | (1u << bit));
      }
    }
  }
  CheckResult unexpected;
  unexpected.name = "no unexpected fault";
  const auto extra = static_cast<uint16_t>(r.faults_seen & ~expected);
  unexpected.passed = extra == 0;
  unexpected.message = extra == 0 ? "none" : client::fault_names(extra);
  out.checks.push_back(unexpected);
  for (size_t i = 0; i < sc.steps.size(); ++i) {
    if (r.spans[i].error.empty()) continue;
    CheckResult step;
    step.name = "step '" + sc.steps[i].label + "'";
    step.passed = false;
    step.message = r.spans[i].error;
    out.checks.push_back(step);
  }
  out.passed = std::all_of(out.checks.begin(), out.checks.end(),
                           [](const CheckResult& c) { return c.passed; });
  // An injection this target cannot do: the scenario says nothing about it.
  out.skipped =
      std::any_of(r.spans.begin(), r.spans.end(), [](const StepSpan& s) { return s.skipped; });
  return out;
}

}  // namespace tjc::bench
