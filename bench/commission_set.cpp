// The commissioning benchmark (issue 18, "Done when"): a seeded set of SIL joints that are not
// the paper's, each commissioned from the paper defaults (identify -> tune -> verify in the
// in-process SIL), printed as the Markdown table docs/CONTROL.md shows.
//
// usage: commission_set [JOINTS] [SEED]   (defaults 20 and 1)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "commission/commission.hpp"
#include "sim_hal/sensor_models.hpp"

using namespace tjc;

int main(int argc, char** argv) {
  const int joints = argc > 1 ? std::atoi(argv[1]) : 20;
  const uint64_t seed = argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 1;
  if (joints < 1 || joints > 1000) {
    std::fprintf(stderr, "commission_set: JOINTS must be 1..1000\n");
    return 2;
  }
  // The firmware starts at the paper's defaults (Table 2 gains, its PD included); commissioning
  // tunes the torque loop.
  const sil::SilConfig base = sil::default_config();
  const app::JointConfig paper = sil::joint_config_for(base, control::Compensation::dob);
  sim::Rng rng(seed);
  const auto uni = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  const double ratios[5] = {50, 80, 100, 120, 160};
  std::printf(
      "| # | n | Jm | ks | kd | fric | off Nm | gain | err Jm %% | err ks %% | err n %% | err "
      "Fc %% | err off Nm | os 0.2/2/5 Nm %% (one record) | peak dB | bw 0.5/0.2/2 Nm Hz (2 Nm "
      "bound) | "
      "paper RMS Nm | faults | robust os %% | compensation | pass |\n");
  std::printf(
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int passed = 0, identified = 0, tuned = 0;
  std::vector<double> rms, bw05, bw02;
  for (int j = 0; j < joints; ++j) {
    sil::SilConfig truth = base;
    truth.seed = seed * 1000 + static_cast<uint64_t>(j);
    sim::PlantParams& p = truth.plant;
    const double jm = uni(0.5, 1.5), ks = uni(0.5, 1.5), kd = uni(0.5, 1.5), bm = uni(0.5, 1.5);
    const double fr = uni(0.5, 3.0);
    p.motor_inertia_kg_m2 *= jm;
    p.joint_stiffness_nm_per_rad *= ks;
    p.joint_damping_nm_s_per_rad *= kd;
    p.motor_damping_nm_s_per_rad *= bm;
    p.gear_ratio = ratios[static_cast<int>(rng.uniform() * 5) % 5];
    p.friction.coulomb_nm *= fr;
    p.friction.viscous_nm_s_per_rad *= fr;
    p.friction.stribeck_nm *= fr;
    truth.torque_sensor.offset_nm = uni(-1.0, 1.0);
    truth.torque_sensor.gain_error = uni(-0.05, 0.05);
    std::fprintf(stderr, "joint %d/%d ...\n", j + 1, joints);
    const commission::CommissionResult c =
        commission::commission_on_sil(truth, paper, commission::TuneOptions{}, {});
    std::printf("| %d | %.0f | %.2f | %.2f | %.2f | %.2f | %+.2f | %+.3f |", j + 1, p.gear_ratio,
                jm, ks, kd, fr, truth.torque_sensor.offset_nm, truth.torque_sensor.gain_error);
    if (!c.identify.id.ok() || !c.tune.ok) {
      const std::string why = c.problems.empty() ? "?" : c.problems.front();
      std::printf(" %s | | | | | | | | | | | | | FAIL |\n", why.c_str());
      continue;
    }
    const auto& m = c.identify.id.model;
    const double e_jm = 100 * (m.motor_inertia_kg_m2.value / p.motor_inertia_kg_m2 - 1);
    const double e_ks =
        100 * (m.joint_stiffness_nm_per_rad.value / p.joint_stiffness_nm_per_rad - 1);
    const double e_n = 100 * (m.gear_ratio.value / p.gear_ratio - 1);
    const double e_fc = 100 * (m.coulomb_nm.value / p.friction.coulomb_nm - 1);
    const double e_off = m.torque_offset_nm.value - truth.torque_sensor.offset_nm;
    const auto& v = c.verification;
    const commission::LoopPlant lp = commission::loop_plant_of(m, commission::scales_of(truth));
    const double bound = commission::torque_limited_bandwidth_hz(lp, 2.0, 0.3);
    const bool id_ok = std::fabs(e_jm) <= 5 && std::fabs(e_ks) <= 5 && std::fabs(e_n) <= 5 &&
                       std::fabs(e_fc) <= 20 && std::fabs(e_off) <= 0.02;
    const bool ctl_ok =
        v.overshoot_pct[0] <= 20 && v.overshoot_pct[1] <= 20 && v.overshoot_pct[2] <= 20 &&
        v.peak_db <= 3 && v.bandwidth_hz[0] >= 40 && v.bandwidth_hz[1] >= 35 &&
        v.bandwidth_hz[2] >= std::min(40.0, 0.9 * bound) && v.paper_rms_nm <= 0.03 &&
        v.scenario_faults == 0 && v.robust_stable && v.robust_overshoot_pct <= 30;
    passed += id_ok && ctl_ok;
    identified += id_ok;
    ++tuned;
    rms.push_back(v.paper_rms_nm);
    bw05.push_back(v.bandwidth_hz[0]);
    bw02.push_back(v.bandwidth_hz[1]);
    // The compensation tune chose: the DOB, with the friction feed-forward (its Coulomb term's
    // scale on the identified one and its sign's band), or the friction compensator.
    // With the reference feed-forward: "2-DOF tf ms".
    const commission::LoopController& k = c.tune.design.controller;
    char comp[96];
    if (!k.dob)
      std::snprintf(comp, sizeof comp, "friction");
    else if (k.friction_ff)
      std::snprintf(comp, sizeof comp, "DOB + ff x%.2f, %.0f rad/s", k.friction_ff_scale,
                    k.friction_ff_band_rad_s);
    else
      std::snprintf(comp, sizeof comp, "DOB");
    if (k.reference_ff) {
      const std::string one(comp);
      std::snprintf(comp, sizeof comp, "%s, 2-DOF %.1f ms", one.c_str(), 1e3 * k.prefilter_s);
    }
    std::printf(
        " %+.1f | %+.1f | %+.1f | %+.0f | %+.3f | %.0f/%.0f/%.0f (%.0f/%.0f/%.0f) | %.1f | "
        "%.0f/%.0f/%.0f (%.0f) | "
        "%.4f | %d%s%s | %.0f%s | %s | %s |\n",
        e_jm, e_ks, e_n, e_fc, e_off, v.overshoot_pct[0], v.overshoot_pct[1], v.overshoot_pct[2],
        v.single_overshoot_pct[0], v.single_overshoot_pct[1], v.single_overshoot_pct[2], v.peak_db,
        v.bandwidth_hz[0], v.bandwidth_hz[1], v.bandwidth_hz[2], bound, v.paper_rms_nm,
        v.scenario_faults, v.faulted.empty() ? "" : " ", v.faulted.c_str(), v.robust_overshoot_pct,
        v.robust_stable ? "" : " unstable", comp, id_ok && ctl_ok ? "yes" : "no");
    std::fflush(stdout);
  }
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? std::nan("") : v[v.size() / 2];
  };
  std::printf(
      "\n%d of %d joints meet every bound; %d identified within the tolerances (Jm, ks, n 5 %%, "
      "Fc 20 %%, offset 0.02 Nm); %d tuned; median paper-sine RMS %.4f Nm; median bandwidth "
      "%.0f Hz at 0.5 Nm, %.0f Hz at 0.2 Nm.\n",
      passed, joints, identified, tuned, median(rms), median(bw05), median(bw02));
  return 0;
}
