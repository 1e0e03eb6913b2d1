#include "commission/tune.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tjc::commission {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Bounds {
  bool ok;
  double slack;  // the smallest normalised distance to a bound (negative: violated)
  std::string failing;
};

// `closed_loop`: the nominal closed-loop peak and step overshoot too (false: the margins and the
// sensitivity alone, which the reference feed-forward does not change).
Bounds check(const Design& d, const TuneOptions& o, bool closed_loop = true) {
  Bounds b{true, 1e9, ""};
  const auto bound = [&](double value, double limit, bool upper, const char* what) {
    const double s =
        upper ? (limit - value) / std::fabs(limit) : (value - limit) / std::fabs(limit);
    b.slack = std::min(b.slack, s);
    if (s < 0) {
      b.ok = false;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s%s %.3g (bound %.3g)", b.failing.empty() ? "" : "; ", what,
                    value, limit);
      b.failing += buf;
    }
  };
  if (!d.nominal.stable || !d.worst.stable) {
    b.ok = false;
    b.slack = -1e6;  // any stable design is closer
    b.failing = d.nominal.stable ? "unstable at a corner of the robust range"
                                 : "unstable on the identified model";
    return b;
  }
  bound(d.worst.phase_margin_deg, o.min_phase_margin_deg, false, "phase margin (deg)");
  bound(d.worst.gain_margin_db, o.min_gain_margin_db, false, "gain margin (dB)");
  bound(d.worst.sensitivity_peak_db, o.max_sensitivity_db, true, "sensitivity peak (dB)");
  if (!closed_loop) return b;
  bound(d.nominal.closed_loop_peak_db, o.max_closed_loop_peak_db, true, "closed-loop peak (dB)");
  bound(d.nominal.overshoot_pct, o.max_overshoot_pct, true, "step overshoot (%)");
  return b;
}

// The reference feed-forward's step at the plant's Jm and ks moved by the verification's +-30 %
// (the firmware's model stays the identified one): the worst linear overshoot.
double robust_two_dof_overshoot(const LoopPlant& nominal, const LoopController& c) {
  double worst = 0;
  for (int i = 0; i < 4; ++i) {
    LoopPlant p = nominal;
    if (i < 2)
      p.motor_inertia_kg_m2 *= i == 0 ? 0.7 : 1.3;
    else
      p.stiffness_nm_per_rad *= i == 2 ? 0.7 : 1.3;
    worst = std::max(worst, analyse(p, c).overshoot_pct);
  }
  return worst;
}

}  // namespace

LoopPlant loop_plant_of(const IdentifiedModel& m, const SensorScales& scales) {
  LoopPlant p;
  p.motor_inertia_kg_m2 = m.motor_inertia_kg_m2.value;
  p.motor_damping_nm_s_per_rad = m.motor_damping_nm_s_per_rad.value;
  p.stiffness_nm_per_rad = m.joint_stiffness_nm_per_rad.value;
  p.damping_nm_s_per_rad = m.joint_damping_nm_s_per_rad.value;
  p.gear_ratio = m.gear_ratio.value;
  p.period_s = m.period_s;
  // The identified delay includes the hold's half tick.
  p.drive_delay_ticks =
      std::max(0, static_cast<int>(std::lround(m.delay_s.value / m.period_s - 0.5)));
  p.motor_rad_per_count = 2 * kPi / scales.motor_counts_per_rev;
  return p;
}

std::vector<LoopController> friction_feedforward_variants(const LoopController& d) {
  std::vector<LoopController> v;
  if (!d.dob) return v;
  // The Coulomb term about the identified one (the multisine fits it at speed; a Stribeck
  // breakaway on top is not identified). The band: a few rad/s, well below the 30-70 rad/s a
  // 0.2 Nm sine at 30 Hz asks of the motor, so s(v) is a sign there.
  for (double scale : {0.8, 1.0, 1.25}) {
    for (double band : {2.0, 5.0}) {
      LoopController c = d;
      c.friction_ff = true;
      c.friction_ff_scale = scale;
      c.friction_ff_band_rad_s = band;
      v.push_back(c);
    }
  }
  return v;
}

std::vector<LoopController> reference_feedforward_variants(const LoopController& d,
                                                           const IdentifiedModel& m) {
  std::vector<LoopController> v;
  // tf: the prefilter's -3 dB point is 0.1 / tf, 68-34 Hz.
  for (double tf : {0.0015, 0.002, 0.0025, 0.003}) {
    LoopController c = d;
    c.reference_ff = true;
    c.prefilter_s = tf;
    c.reference_spring = {m.gear_ratio.value, m.joint_stiffness_nm_per_rad.value,
                          m.joint_damping_nm_s_per_rad.value};
    v.push_back(c);
  }
  return v;
}

TuneResult tune(const IdentifiedModel& model, const SensorScales& scales, const TuneOptions& o) {
  TuneResult r;
  const LoopPlant nominal = loop_plant_of(model, scales);
  std::vector<LoopPlant> corners;
  for (double jm : {1 - o.inertia_range, 1.0, 1 + o.inertia_range}) {
    for (double ks : {1 - o.stiffness_range, 1.0, 1 + o.stiffness_range}) {
      if (jm == 1.0 && ks == 1.0) continue;
      LoopPlant p = nominal;
      p.motor_inertia_kg_m2 *= jm;
      p.stiffness_nm_per_rad *= ks;
      corners.push_back(p);
    }
  }
  // Above the joint's damping corner the locked loop is an integrator of gain
  // kp kd / (n Jm): kp in units of the gain that puts that crossover at 40 Hz.
  const double kp40 = 2 * kPi * 40 * nominal.gear_ratio * nominal.motor_inertia_kg_m2 /
                      nominal.damping_nm_s_per_rad;
  std::vector<std::pair<double, Design>> scored;
  std::vector<std::pair<double, Design>> two_dof;
  bool have = false;
  double best_score = -1e300;
  Bounds closest{false, -1e300, "no design evaluated"};
  // The DOB designs, then (dob false: one pass) the friction compensator's.
  struct Variant {
    bool dob;
    control::BinomialQShape q;
    double fc, jn;
  };
  std::vector<Variant> variants;
  for (const control::BinomialQShape q :
       {control::BinomialQShape{3, 1}, control::BinomialQShape{4, 1}}) {
    for (double fc : {0.001, 0.0015, 0.002, 0.0025, 0.003, 0.004, 0.006}) {
      for (double jn : {0.7, 1.0}) {
        if (o.coarse && (jn != 1.0 || q.order != 3 || (fc != 0.002 && fc != 0.004))) continue;
        variants.push_back({true, q, fc, jn});
      }
    }
  }
  variants.push_back({false, {}, 0.003, 1.0});
  for (const Variant& var : variants) {
    const control::BinomialQShape q = var.q;
    const double fc = var.fc, jn = var.jn;
    // Down to ~0.1 kp40: a slow, quiet feedback is what the 2-DOF designs want (the tracking
    // bandwidth is the feed-forward's); only they go below 0.3 kp40.
    for (int i = o.reference_feedforward ? -3 : 0; i < 10; ++i) {
      const double kp = kp40 * 0.3 * std::pow(10.0 / 0.3, i / 9.0);
      for (double zero_rad_s : {3.0, 10.0, 30.0, 60.0}) {
        Design d;
        d.controller.kp = kp;
        d.controller.ki = kp * zero_rad_s;
        d.controller.dob = var.dob;
        d.controller.nominal_inertia_kg_m2 = jn * nominal.motor_inertia_kg_m2;
        d.controller.nominal_damping_nm_s_per_rad = nominal.motor_damping_nm_s_per_rad;
        d.controller.filter_time_constant_s = fc;
        d.controller.q_shape = q;
        d.nominal = analyse(nominal, d.controller);
        ++r.evaluated;
        d.worst = d.nominal;
        // The margins first: they hold for the 2-DOF variants below as they are.
        Bounds b = check(d, o, false);
        if (b.ok) {
          for (const LoopPlant& c : corners) {
            const LoopAnalysis a = analyse(c, d.controller);
            ++r.evaluated;
            d.worst.stable = d.worst.stable && a.stable;
            d.worst.phase_margin_deg = std::min(d.worst.phase_margin_deg, a.phase_margin_deg);
            d.worst.gain_margin_db = std::min(d.worst.gain_margin_db, a.gain_margin_db);
            d.worst.sensitivity_peak_db =
                std::max(d.worst.sensitivity_peak_db, a.sensitivity_peak_db);
            d.worst.overshoot_pct = std::max(d.worst.overshoot_pct, a.overshoot_pct);
            if (!d.worst.stable) break;
          }
          b = check(d, o, false);
          if (b.ok && o.reference_feedforward) {
            for (const LoopController& c : reference_feedforward_variants(d.controller, model)) {
              Design v = d;
              v.controller = c;
              v.nominal = analyse(nominal, c);
              ++r.evaluated;
              v.worst.overshoot_pct = robust_two_dof_overshoot(nominal, c);
              r.evaluated += 4;
              const Bounds bv = check(v, o);
              if (!bv.ok || v.worst.overshoot_pct > o.max_robust_two_dof_overshoot_pct) continue;
              // The tracking bandwidth comes from the feed-forward: among those reaching the
              // target (default 50 Hz), the quietest feedback.
              const double target = o.bandwidth_hz > 0 ? o.bandwidth_hz : 50.0;
              const double score = v.nominal.bandwidth_hz >= target
                                       ? 1e3 - 1e3 * v.nominal.noise_gain
                                       : v.nominal.bandwidth_hz - 1e3 * v.nominal.noise_gain;
              two_dof.emplace_back(score, v);
            }
          }
          if (b.ok) b = check(d, o);
        }
        if (!b.ok) {
          if (b.slack > closest.slack) closest = b;
          continue;
        }
        const double bw = d.nominal.bandwidth_hz;
        // Default: the highest bandwidth; with a target: the most robust design reaching it
        // (or, if none does, the highest bandwidth).
        double score = bw;
        if (o.bandwidth_hz > 0) score = bw >= o.bandwidth_hz ? 1e6 + b.slack : bw;
        scored.emplace_back(score, d);
        if (!have || score > best_score) {
          have = true;
          best_score = score;
          r.design = d;
        }
      }
    }
  }
  const auto by_score = [](const auto& a, const auto& b) { return a.first > b.first; };
  std::stable_sort(two_dof.begin(), two_dof.end(), by_score);
  for (const auto& [score, d] : two_dof) r.two_dof.push_back(d);
  if (!have && !two_dof.empty()) {
    // Only 2-DOF designs meet the closed-loop bounds: the best of them.
    have = true;
    r.design = two_dof.front().second;
  }
  if (!have) {
    r.failure = "no design meets every bound; the closest fails on " + closest.failing;
    return r;
  }
  r.ok = true;
  std::stable_sort(scored.begin(), scored.end(), by_score);
  for (const auto& [score, d] : scored) r.feasible.push_back(d);
  if (o.bandwidth_hz > 0 && r.design.nominal.bandwidth_hz < o.bandwidth_hz) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "the target %.3g Hz is not reachable within the bounds: %.3g Hz",
                  o.bandwidth_hz, r.design.nominal.bandwidth_hz);
    r.note = buf;
  }
  return r;
}

app::JointConfig tuned_joint_config(const app::JointConfig& base, const IdentifiedModel& m,
                                    const SensorScales& scales, const Design& d) {
  app::JointConfig j = base;
  control::ControllerConfig& k = j.control;
  // Without the DOB: the friction compensator with the identified Coulomb friction (a little
  // less: over-compensation chatters), the viscous part left to the PI.
  k.compensation = d.controller.dob ? control::Compensation::dob : control::Compensation::friction;
  if (!d.controller.dob) {
    k.friction.coulomb_nm = 0.8 * std::max(0.0, m.coulomb_nm.value);
    k.friction.viscous_nm_s_per_rad = 0.0;
  }
  k.pi.kp = d.controller.kp;
  k.pi.ki = d.controller.ki;
  k.dob.nominal_inertia_kg_m2 = d.controller.nominal_inertia_kg_m2;
  k.dob.nominal_damping_nm_s_per_rad = d.controller.nominal_damping_nm_s_per_rad;
  k.dob.filter_time_constant_s = d.controller.filter_time_constant_s;
  k.dob.q_shape = d.controller.q_shape;
  // The friction feed-forward: the identified Coulomb friction, scaled. No viscous term: the
  // DOB's nominal bm^ is the identified b (bm + viscous), so the observer would take a viscous
  // feed-forward out again.
  k.reference_ff.enabled = d.controller.reference_ff;
  k.reference_ff.prefilter_time_constant_s = d.controller.prefilter_s;
  k.friction_ff.enabled = d.controller.dob && d.controller.friction_ff;
  if (k.friction_ff.enabled) {
    k.friction_ff.velocity_band_rad_s = d.controller.friction_ff_band_rad_s;
    k.friction.coulomb_nm = d.controller.friction_ff_scale * std::max(0.0, m.coulomb_nm.value);
    k.friction.viscous_nm_s_per_rad = 0.0;
  }
  // The sensor reads g tau + offset: the firmware's scale and zero undo both.
  j.torque_sensor.nm_per_code = scales.torque_nm_per_code / m.torque_gain.value;
  j.torque_sensor.offset_code =
      static_cast<int32_t>(std::lround(m.torque_offset_nm.value / scales.torque_nm_per_code));
  j.model.stiffness_nm_per_rad = m.joint_stiffness_nm_per_rad.value;
  j.model.damping_nm_s_per_rad = m.joint_damping_nm_s_per_rad.value;
  j.model.gear_ratio = m.gear_ratio.value;
  // Thresholds from the measured noise: the mean |tick-to-tick change| of white noise is
  // 1.13 sigma; allow three times that (and never below the defaults).
  j.detection.torque_noise_limit_nm =
      std::max(base.detection.torque_noise_limit_nm, 3.0 * 1.13 * m.torque_noise_nm);
  j.detection.deflection_mismatch_nm =
      std::max(base.detection.deflection_mismatch_nm, 10.0 * m.torque_noise_nm);
  // The gain-drift rule compares the sensor with ks x deflection: a ks known to within sigma
  // shows as a slope of up to 3 sigma / ks by itself, on top of what the rule allows an exact
  // model (off stays off).
  if (base.detection.torque_gain_drift > 0) {
    j.detection.torque_gain_drift =
        base.detection.torque_gain_drift + 3.0 * m.joint_stiffness_nm_per_rad.relative();
  }
  return j;
}

}  // namespace tjc::commission
