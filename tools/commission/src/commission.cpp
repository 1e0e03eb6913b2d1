#include "commission/commission.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>

#include "commission/raw_stream.hpp"
#include "scenarios.hpp"

namespace tjc::commission {

namespace {
constexpr double kPi = 3.14159265358979323846;

std::string fmt(const char* f, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}
}  // namespace

SensorScales scales_of(const sil::SilConfig& c) {
  SensorScales s;
  s.period_s = c.period_s;
  s.motor_counts_per_rev = c.motor_encoder.counts_per_rev;
  s.link_counts_per_rev = 1u << c.link_encoder.bits;
  s.torque_nm_per_code = c.torque_sensor.range_nm / std::ldexp(1.0, c.torque_sensor.bits - 1);
  s.max_motor_torque_nm = c.joint.control.pi.output_max_nm;
  return s;
}

app::JointConfig identification_config(const app::JointConfig& base) {
  app::JointConfig j = base;
  j.control.compensation = control::Compensation::none;
  j.control.pi.kp = 0.04;
  j.control.pi.ki = 0.5;
  j.detection.deflection_mismatch_nm = 0;
  j.detection.dob_fault_limit_nm = 0;
  // The calibration is what is being measured: its drift rule is off too.
  j.detection.deflection_drift_nm = 0;
  j.detection.torque_gain_drift = 0;
  return j;
}

IdentifyRun identify_on_sil(const sil::SilConfig& truth, const app::JointConfig& firmware,
                            const SensorScales& scales, bool free_link) {
  IdentifyRun run;
  const app::JointConfig fw = identification_config(firmware);
  Experiment rest;
  rest.drive_on = false;
  rest.duration_s = 1.0;
  const ExperimentResult rr = run_experiment(truth, fw, rest);
  RestFit rf = fit_rest(to_signals(rr.ticks, scales));
  if (rr.aborted) rf.problem = rr.problem;
  run.log.push_back(
      fmt("rest: 1 s, drive off: offset %.4f Nm, noise %.4f Nm", rf.offset_nm.value, rf.noise_nm));
  // Locked: 3-100 Hz, halving the amplitude while the drive saturates or the joint faults.
  LockedFit lf;
  for (double peak = 4.0; peak >= 0.49; peak /= 2) {
    const Multisine ms = locked_excitation(peak);
    Experiment x;
    x.duration_s = 4.0;
    x.reference = [&](double t) { return ms(t); };
    x.seed_offset = 1;
    const ExperimentResult r = run_experiment(truth, fw, x);
    lf = fit_locked(to_signals(r.ticks, scales), rf.offset_nm.value, ms);
    if (r.aborted) lf.problem = r.problem;
    run.log.push_back(fmt("locked multisine 3-100 Hz, peak %.2f Nm, 4 s: ", peak) +
                      (lf.problem.empty() ? "fitted" : lf.problem));
    if (lf.problem.find("saturated") == std::string::npos && !r.aborted) break;
  }
  FreeFit ff;
  if (free_link) {
    for (double peak = 0.8; peak >= 0.19; peak /= 2) {
      const Multisine ms = free_excitation(peak);
      Experiment x;
      x.link_locked = false;
      x.duration_s = 4.0;
      x.angle_window_rad = 0.5;
      x.velocity_limit_rad_s = 3.0;
      x.reference = [&](double t) { return ms(t); };
      x.seed_offset = 2;
      const ExperimentResult r = run_experiment(truth, fw, x);
      ff = fit_free(to_signals(r.ticks, scales), rf.offset_nm.value);
      if (r.aborted) ff.problem = r.problem;
      run.log.push_back(fmt("free multisine 2-20 Hz, peak %.2f Nm, 4 s: ", peak) +
                        (ff.problem.empty() ? "fitted" : ff.problem));
      if (!r.aborted) break;
    }
  }
  run.id = combine(rf, lf, free_link ? &ff : nullptr, scales);
  return run;
}

StepOvershoot step_overshoot(const sil::SilConfig& truth, const app::JointConfig& fw, double step,
                             int records) {
  StepOvershoot o;
  std::vector<double> sum;
  const auto overshoot = [step](const std::vector<double>& tau) {
    double peak = -1e300;
    for (double v : tau) peak = std::max(peak, v);
    return std::max(0.0, 100.0 * (peak - step) / step);
  };
  for (int i = 0; i < records; ++i) {
    Experiment x;
    x.duration_s = 0.6;
    x.reference = [step](double t) { return t >= 0.1 ? step : 0.0; };
    // The first record is the one a single-record measurement always used (seed offset 10).
    x.seed_offset = 10 + 100 * static_cast<uint64_t>(i);
    const ExperimentResult r = run_experiment(truth, fw, x);
    if (r.aborted) {
      o.ensemble_pct = o.single_pct = std::numeric_limits<double>::infinity();
      return o;
    }
    std::vector<double> tau;
    for (const RawTick& t : r.ticks) {
      if (t.t_s >= 0.1) tau.push_back(t.tau_true_nm);
    }
    if (i == 0) {
      o.single_pct = overshoot(tau);
      sum.assign(tau.size(), 0.0);
    }
    for (std::size_t k = 0; k < std::min(tau.size(), sum.size()); ++k) sum[k] += tau[k];
  }
  for (double& v : sum) v /= records;
  o.ensemble_pct = overshoot(sum);
  return o;
}

double step_overshoot_pct(const sil::SilConfig& truth, const app::JointConfig& fw, double step) {
  return step_overshoot(truth, fw, step, kStepRecords).ensemble_pct;
}

double sine_gain(const sil::SilConfig& truth, const app::JointConfig& fw, double a, double f) {
  Experiment x;
  const double settle = std::max(0.2, 3.0 / f);
  const double periods = std::ceil(std::max(0.2, 5.0 / f) * f);
  x.duration_s = settle + periods / f;
  x.reference = [a, f](double t) { return a * std::sin(2 * kPi * f * t); };
  x.seed_offset = 11;
  const ExperimentResult r = run_experiment(truth, fw, x);
  if (r.aborted) return std::numeric_limits<double>::infinity();
  std::complex<double> acc;
  size_t n = 0;
  for (const RawTick& t : r.ticks) {
    if (t.t_s < settle) continue;
    acc += t.tau_true_nm * std::polar(1.0, -2 * kPi * f * t.t_s);
    ++n;
  }
  return n > 0 ? std::abs(acc) * 2.0 / static_cast<double>(n) / a : 0.0;
}

namespace {

// The -3 dB frequency at an amplitude, and the peak gain on the way.
double bandwidth_at(const sil::SilConfig& truth, const app::JointConfig& fw, double a,
                    double* peak_db) {
  double prev_f = 0, prev_g = 1;
  for (double f = 5; f < 300; f *= 1.06) {
    const double g = sine_gain(truth, fw, a, f);
    if (!std::isfinite(g)) return 0;
    *peak_db = std::max(*peak_db, 20 * std::log10(g));
    if (g < std::sqrt(0.5)) {
      if (prev_f == 0) return f;
      // Interpolate the crossing in log frequency.
      const double s = (prev_g - std::sqrt(0.5)) / (prev_g - g);
      return prev_f * std::pow(f / prev_f, s);
    }
    prev_f = f;
    prev_g = g;
  }
  return 300;
}

}  // namespace

double paper_rms_nm(const sil::SilConfig& truth, const app::JointConfig& fw) {
  // The paper's experiment: position mode, free link, metrics from t = 1 s.
  Experiment x;
  x.mode = app::ControlMode::position;
  x.link_locked = false;
  x.duration_s = 10.0;
  x.reference = [](double t) { return 0.5 * std::sin(kPi * t); };
  x.velocity_reference = [](double t) { return 0.5 * kPi * std::cos(kPi * t); };
  x.seed_offset = 12;
  const ExperimentResult r = run_experiment(truth, fw, x);
  double sq = 0;
  size_t n = 0;
  for (const RawTick& t : r.ticks) {
    if (t.t_s < 1.0) continue;
    sq += (t.tau_ref_nm - t.tau_true_nm) * (t.tau_ref_nm - t.tau_true_nm);
    ++n;
  }
  return r.aborted ? std::numeric_limits<double>::infinity()
                   : std::sqrt(sq / static_cast<double>(std::max<size_t>(1, n)));
}

Verification verify(const sil::SilConfig& truth, const app::JointConfig& fw,
                    const VerifyOptions& o) {
  Verification v;
  const double steps[3] = {0.2, 2.0, 5.0};
  for (int i = 0; i < 3; ++i) {
    const StepOvershoot s = step_overshoot(truth, fw, steps[i], kStepRecords);
    v.overshoot_pct[i] = s.ensemble_pct;
    v.single_overshoot_pct[i] = s.single_pct;
  }
  if (o.bandwidth) {
    const double amps[3] = {0.5, 0.2, 2.0};
    v.peak_db = -100;
    for (int i = 0; i < 3; ++i) v.bandwidth_hz[i] = bandwidth_at(truth, fw, amps[i], &v.peak_db);
  }
  v.paper_rms_nm = paper_rms_nm(truth, fw);
  if (o.scenarios) {
    for (const sil::ScenarioInfo& s : sil::scenarios()) {
      sil::SilConfig t = truth;
      const sil::PlantOverrides po = sil::plant_overrides(s);
      if (po.set_disturbance_step) {
        t.plant.disturbance.step_nm = po.disturbance_step_nm;
        t.plant.disturbance.step_time_s = po.disturbance_step_time_s;
      }
      Experiment x;
      x.mode = s.mode;
      x.link_locked = false;
      x.duration_s = s.default_duration_s;
      const double d = s.default_duration_s;
      const bool pos = s.mode == app::ControlMode::position;
      x.reference = [s, d, pos](double tt) {
        const sil::Reference r = sil::reference_at(s, tt, d);
        return pos ? r.angle_rad : r.torque_nm;
      };
      x.velocity_reference = [s, d](double tt) {
        return sil::reference_at(s, tt, d).velocity_rad_s;
      };
      x.seed_offset = 13;
      const ExperimentResult r = run_experiment(t, fw, x);
      if (r.faults != 0) {
        ++v.scenario_faults;
        v.faulted += (v.faulted.empty() ? "" : ", ") + s.name;
      }
    }
  }
  if (o.robustness) {
    for (int i = 0; i < 4; ++i) {
      sil::SilConfig t = truth;
      if (i < 2)
        t.plant.motor_inertia_kg_m2 *= i == 0 ? 0.7 : 1.3;
      else
        t.plant.joint_stiffness_nm_per_rad *= i == 2 ? 0.7 : 1.3;
      // The loop's robustness, not the fault checks': the spring model no longer matches the
      // plant, which is what deflection_mismatch is there to find (and does, at 2 Nm).
      app::JointConfig loop_only = fw;
      loop_only.detection.deflection_mismatch_nm = 0;
      loop_only.detection.deflection_drift_nm = 0;
      loop_only.detection.torque_gain_drift = 0;
      const double os = step_overshoot_pct(t, loop_only, 2.0);
      if (!std::isfinite(os)) v.robust_stable = false;
      // Still ringing at the end: not settled, count as unstable.
      v.robust_overshoot_pct = std::max(v.robust_overshoot_pct, os);
    }
  }
  return v;
}

sil::SilConfig identified_joint(const sil::SilConfig& like, const IdentifiedModel& m) {
  sil::SilConfig c = like;
  c.true_plant.reset();  // the identified joint is the one simulated
  sim::PlantParams& p = c.plant;
  p.motor_inertia_kg_m2 = m.motor_inertia_kg_m2.value;
  p.motor_damping_nm_s_per_rad = std::max(1e-9, m.motor_damping_nm_s_per_rad.value);
  p.joint_stiffness_nm_per_rad = m.joint_stiffness_nm_per_rad.value;
  p.joint_damping_nm_s_per_rad = m.joint_damping_nm_s_per_rad.value;
  p.gear_ratio = m.gear_ratio.value;
  p.friction.coulomb_nm = std::max(0.0, m.coulomb_nm.value);
  p.friction.viscous_nm_s_per_rad = 0;  // in the motor damping
  p.friction.stribeck_nm = 0;           // not identified
  c.torque_sensor.offset_nm = m.torque_offset_nm.value;
  c.torque_sensor.gain_error = m.torque_gain.value - 1.0;
  c.torque_sensor.noise_std_nm = m.torque_noise_nm;
  c.drive.delay_ticks =
      std::max(0, static_cast<int>(std::lround(m.delay_s.value / m.period_s - 1.5)) + 1);
  return c;
}

void choose_on_sil(const sil::SilConfig& identified, const app::JointConfig& firmware,
                   const IdentifiedModel& model, const SensorScales& scales, TuneResult* t) {
  // The linear model knows no friction: check the best designs of each compensation in the SIL
  // on the identified joint (its Coulomb friction included): steps of 0.2, 2 and 5 Nm and the
  // small-amplitude gains at 40 and 35 Hz (and lower frequencies), the paper's sine. The best score
  // wins: the smallest of those gains, less the overshoot beyond 15 % (the ensemble average of 4
  // steps: one record's peak is mostly the sensor's noise; 0.04 per %), a gain beyond 1.3 (a peak
  // near the 3 dB bound: an over-compensating feed-forward) and the paper-sine RMS beyond
  // 0.025 Nm.
  struct Scored {
    double score, os;
  };
  const auto evaluate = [&](const Design& d) {
    const app::JointConfig fw = tuned_joint_config(firmware, model, scales, d);
    double os = 0;
    for (double step : {0.2, 2.0, 5.0}) {
      os = std::max(os, step_overshoot(identified, fw, step, 4).ensemble_pct);
    }
    // The bandwidth bounds' points, and lower frequencies on the way there (a feed-forward
    // whose sign comes late pushes against the motion there).
    double g_min = 1e300, g_max = 0;
    for (const auto& [a, f] : {std::pair{0.5, 40.0},
                               {0.2, 35.0},
                               {0.5, 10.0},
                               {0.5, 20.0},
                               {0.2, 7.0},
                               {0.2, 10.0},
                               {0.2, 15.0},
                               {0.2, 22.0},
                               {0.2, 28.0}}) {
      const double g = sine_gain(identified, fw, a, f);
      g_min = std::min(g_min, g);
      g_max = std::max(g_max, g);
    }
    const double rms = paper_rms_nm(identified, fw);
    return Scored{std::min(g_min, 1.0) - std::max(0.0, os - 15.0) / 25.0 -
                      std::max(0.0, g_max - 1.3) - 10.0 * std::max(0.0, rms - 0.025),
                  os};
  };
  double best_score = -1e300, best_os = 1e300;
  const auto consider = [&](const Design& d, const Scored& s) {
    if (s.score > best_score) {
      best_score = s.score;
      best_os = s.os;
      t->design = d;
    }
  };
  int tried_dob = 0, tried_friction = 0;
  std::vector<std::pair<double, Design>> dob_designs;
  // The 2-DOF designs, the quietest first: one per feedback gain and compensation (the quietest
  // of its filters and prefilters), at most 8 of each compensation.
  int tried_two_dof[2] = {0, 0};
  std::vector<std::pair<bool, double>> seen;
  std::vector<std::pair<double, Design>> two_dof_dob;
  for (const Design& d : t->two_dof) {
    const std::pair<bool, double> key{d.controller.dob, d.controller.kp};
    if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;
    int& tried = tried_two_dof[d.controller.dob ? 1 : 0];
    if (tried >= 8) continue;
    seen.push_back(key);
    ++tried;
    const Scored s = evaluate(d);
    consider(d, s);
    if (d.controller.dob) two_dof_dob.emplace_back(s.score, d);
  }
  // With the friction feed-forward: at small amplitude the friction is most of what the motor
  // must overcome, and neither the model nor the observer (Q's lag) has it.
  std::stable_sort(two_dof_dob.begin(), two_dof_dob.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t i = 0; i < std::min<std::size_t>(4, two_dof_dob.size()); ++i) {
    for (const LoopController& c :
         friction_feedforward_variants(two_dof_dob[i].second.controller)) {
      Design d = two_dof_dob[i].second;
      d.controller = c;
      consider(d, evaluate(d));
    }
  }
  for (const Design& d : t->feasible) {
    int& tried = d.controller.dob ? tried_dob : tried_friction;
    if (tried >= 12) continue;
    ++tried;
    const Scored s = evaluate(d);
    consider(d, s);
    if (d.controller.dob) dob_designs.emplace_back(s.score, d);
  }
  // The friction feed-forward on the best few DOB designs (it moves the small-amplitude gains,
  // not the loop the bounds were checked on).
  std::stable_sort(dob_designs.begin(), dob_designs.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (std::size_t i = 0; i < std::min<std::size_t>(4, dob_designs.size()); ++i) {
    for (const LoopController& c :
         friction_feedforward_variants(dob_designs[i].second.controller)) {
      Design d = dob_designs[i].second;
      d.controller = c;
      consider(d, evaluate(d));
    }
  }
  t->sil_overshoot_pct = best_os;
}

CommissionResult commission_on_sil(const sil::SilConfig& truth, const app::JointConfig& firmware,
                                   const TuneOptions& tune_options,
                                   const VerifyOptions& verify_options) {
  CommissionResult c;
  const SensorScales scales = scales_of(truth);
  c.identify = identify_on_sil(truth, firmware, scales, true);
  if (!c.identify.id.ok()) {
    c.problems = c.identify.id.problems;
    return c;
  }
  c.tune = tune(c.identify.id.model, scales, tune_options);
  if (!c.tune.ok) {
    c.problems.push_back("tune: " + c.tune.failure);
    return c;
  }
  choose_on_sil(identified_joint(truth, c.identify.id.model), firmware, c.identify.id.model, scales,
                &c.tune);
  c.tuned = tuned_joint_config(firmware, c.identify.id.model, scales, c.tune.design);
  if (const control::ConfigError e = app::validate(c.tuned)) {
    c.problems.push_back(std::string("tune: the design is not a valid configuration: ") + e.field);
    return c;
  }
  c.verification = verify(truth, c.tuned, verify_options);
  return c;
}

}  // namespace tjc::commission
