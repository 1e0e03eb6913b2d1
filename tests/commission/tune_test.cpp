#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "commission/commission.hpp"
#include "commission/experiment.hpp"
#include "commission/report.hpp"
#include "commission/tune.hpp"

namespace tjc::commission {
namespace {

IdentifiedModel paper_model() {
  IdentifiedModel m;
  m.motor_inertia_kg_m2 = {33.3e-7, 1e-8};
  m.motor_damping_nm_s_per_rad = {3.14e-5, 1e-6};
  m.joint_stiffness_nm_per_rad = {52.846, 0.1};
  m.joint_damping_nm_s_per_rad = {1.312, 0.01};
  m.gear_ratio = {100, 0.1};
  m.coulomb_nm = {4e-3, 1e-4};
  m.delay_s = {1.5e-3, 1e-5};
  m.torque_offset_nm = {0.1, 0.002};
  m.torque_gain = {1.02, 0.002};
  m.torque_noise_nm = 0.05;
  return m;
}

// The chosen design, analysed again independently at every corner of the robust range, meets
// every bound tune was given.
TEST(Tune, DesignMeetsTheBoundsOverTheRobustRange) {
  const IdentifiedModel m = paper_model();
  TuneOptions o;
  o.coarse = true;
  const TuneResult r = tune(m, SensorScales{}, o);
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_FALSE(r.feasible.empty());
  const LoopPlant nominal = loop_plant_of(m, SensorScales{});
  EXPECT_EQ(nominal.drive_delay_ticks, 1);
  for (double jm : {0.5, 1.0, 1.5}) {
    for (double ks : {0.7, 1.0, 1.3}) {
      LoopPlant p = nominal;
      p.motor_inertia_kg_m2 *= jm;
      p.stiffness_nm_per_rad *= ks;
      const LoopAnalysis a = analyse(p, r.design.controller);
      EXPECT_TRUE(a.stable) << jm << " " << ks;
      EXPECT_GE(a.phase_margin_deg, o.min_phase_margin_deg) << jm << " " << ks;
      EXPECT_GE(a.gain_margin_db, o.min_gain_margin_db) << jm << " " << ks;
      EXPECT_LE(a.sensitivity_peak_db, o.max_sensitivity_db) << jm << " " << ks;
    }
  }
  // Better than Table 2's loop (+16 dB, 66 % overshoot) by construction.
  EXPECT_LE(r.design.nominal.closed_loop_peak_db, o.max_closed_loop_peak_db);
  EXPECT_LE(r.design.nominal.overshoot_pct, o.max_overshoot_pct);
  // The firmware side carries the design and the calibration.
  const app::JointConfig base{};
  const app::JointConfig j = tuned_joint_config(base, m, SensorScales{}, r.design);
  EXPECT_FALSE(app::validate(j));
  EXPECT_DOUBLE_EQ(j.control.pi.kp, r.design.controller.kp);
  EXPECT_NEAR(j.torque_sensor.nm_per_code * 1.02, 50.0 / 32768.0, 1e-12);
  EXPECT_EQ(j.torque_sensor.offset_code, std::lround(0.1 / (50.0 / 32768.0)));
}

// Bounds no design can meet: nothing is chosen and the failure names the bound.
TEST(Tune, SaysWhichBoundFails) {
  TuneOptions o;
  o.coarse = true;
  o.max_sensitivity_db = 0.1;  // Bode's sensitivity integral: no loop with gain stays below 0 dB
  const TuneResult r = tune(paper_model(), SensorScales{}, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("sensitivity peak"), std::string::npos) << r.failure;
  EXPECT_TRUE(r.feasible.empty());
}

// A design with the friction feed-forward carries it to the firmware: the identified Coulomb
// friction scaled, no viscous term (the DOB's bm^ has it), the band; the gain-drift threshold
// grows by 3 sigma of the identified ks.
TEST(Tune, TheFrictionFeedForwardAndTheDriftThresholdReachTheFirmware) {
  const IdentifiedModel m = paper_model();
  Design d;  // a DOB design (the paper's)
  const std::vector<LoopController> variants = friction_feedforward_variants(d.controller);
  ASSERT_EQ(variants.size(), 6u);
  d.controller = variants.back();
  ASSERT_TRUE(d.controller.friction_ff);
  const app::JointConfig base{};
  const app::JointConfig j = tuned_joint_config(base, m, SensorScales{}, d);
  EXPECT_FALSE(app::validate(j));
  EXPECT_TRUE(j.control.friction_ff.enabled);
  EXPECT_EQ(j.control.compensation, control::Compensation::dob);
  EXPECT_DOUBLE_EQ(j.control.friction.coulomb_nm, d.controller.friction_ff_scale * 4e-3);
  EXPECT_EQ(j.control.friction.viscous_nm_s_per_rad, 0.0);
  EXPECT_EQ(j.control.friction_ff.velocity_band_rad_s, d.controller.friction_ff_band_rad_s);
  EXPECT_NEAR(j.detection.torque_gain_drift, 0.03 + 3 * 0.1 / 52.846, 1e-12);
  // Without the DOB there is nothing to add it to; a rule that is off stays off.
  LoopController friction = d.controller;
  friction.dob = false;
  EXPECT_TRUE(friction_feedforward_variants(friction).empty());
  app::JointConfig no_drift = base;
  no_drift.detection.torque_gain_drift = 0;
  EXPECT_EQ(tuned_joint_config(no_drift, m, SensorScales{}, d).detection.torque_gain_drift, 0.0);
}

// The reason it exists (issue 18): on the paper's joint with twice its friction, a 0.2 Nm, 30 Hz
// torque sine with the link locked, in the SIL (sensor noise included). Tuned on the true model;
// measured gain 0.13 with the DOB alone (the motor sticks), 0.93 without friction, 0.83 with the
// feed-forward at the identified Coulomb friction.
TEST(Tune, TheFrictionFeedForwardLiftsTheSmallAmplitudeGainOnAJointWithTwiceTheFriction) {
  sil::SilConfig truth = sil::default_config();
  sim::PlantParams& p = truth.plant;
  p.friction.coulomb_nm *= 2;
  p.friction.viscous_nm_s_per_rad *= 2;
  p.friction.stribeck_nm *= 2;
  IdentifiedModel m = paper_model();
  m.motor_damping_nm_s_per_rad.value =
      p.motor_damping_nm_s_per_rad + p.friction.viscous_nm_s_per_rad;
  m.coulomb_nm.value = p.friction.coulomb_nm;
  m.torque_offset_nm.value = 0;
  m.torque_gain.value = 1;
  const SensorScales scales = scales_of(truth);
  const TuneResult r = tune(m, scales, TuneOptions{});
  ASSERT_TRUE(r.ok) << r.failure;
  const auto best_dob = std::find_if(r.feasible.begin(), r.feasible.end(),
                                     [](const Design& d) { return d.controller.dob; });
  ASSERT_NE(best_dob, r.feasible.end());
  const app::JointConfig paper = sil::joint_config_for(truth, control::Compensation::dob);
  Design d = *best_dob;
  const double off = sine_gain(truth, tuned_joint_config(paper, m, scales, d), 0.2, 30);
  d.controller.friction_ff = true;
  d.controller.friction_ff_scale = 1.0;
  d.controller.friction_ff_band_rad_s = 5.0;
  const double on = sine_gain(truth, tuned_joint_config(paper, m, scales, d), 0.2, 30);
  EXPECT_LT(off, 0.25);
  EXPECT_GT(on, 0.7);
  EXPECT_LT(on, 1.41);  // not bought with a resonance (3 dB)
}

// The reference feed-forward (2-DOF) in the loop model: the loop broken at the command is the
// feedback's alone (margins and sensitivity unchanged, to the last bit of the transfer), the
// closed loop is not.
TEST(LoopModel, TheReferenceFeedForwardLeavesTheLoopGainAndMovesTheClosedLoop) {
  const IdentifiedModel m = paper_model();
  const LoopPlant plant = loop_plant_of(m, SensorScales{});
  LoopController feedback;
  feedback.kp = 0.02;
  feedback.ki = 0.3;
  const std::vector<LoopController> two_dof = reference_feedforward_variants(feedback, m);
  ASSERT_EQ(two_dof.size(), 4u);
  const std::vector<double> f = {1, 5, 12, 30, 60, 120, 300};
  const auto a = loop_response(plant, feedback, f);
  const auto b = loop_response(plant, two_dof[1], f);
  for (std::size_t i = 0; i < f.size(); ++i) {
    EXPECT_NEAR(std::abs(a[i].loop_gain - b[i].loop_gain), 0.0, 1e-9 * std::abs(a[i].loop_gain));
  }
  const LoopAnalysis la = analyse(plant, feedback), lb = analyse(plant, two_dof[1]);
  EXPECT_DOUBLE_EQ(la.phase_margin_deg, lb.phase_margin_deg);
  EXPECT_DOUBLE_EQ(la.sensitivity_peak_db, lb.sensitivity_peak_db);
  EXPECT_DOUBLE_EQ(la.noise_gain, lb.noise_gain);  // the sensor's noise sees the feedback only
  // This slow feedback alone is a ~10 Hz loop; with the feed-forward the prefilter's ~50 Hz.
  EXPECT_LT(la.bandwidth_hz, 20);
  EXPECT_GT(lb.bandwidth_hz, 40);
  EXPECT_LT(lb.overshoot_pct, 25);  // measured 18 %
}

// The SIL's joint without friction and sensor noise, the firmware tuned to its exact model with a
// 2-DOF design: the loop model's closed loop is what the SIL measures (the sines' gains and the
// step), and its noise gain is the true torque's noise per sensor noise that the SIL shows.
TEST(LoopModel, ReproducesTheSilWithTheReferenceFeedForward) {
  sil::SilConfig truth = sil::default_config();
  sim::PlantParams& p = truth.plant;
  p.friction.coulomb_nm = 0;
  p.friction.viscous_nm_s_per_rad = 0;
  p.friction.stribeck_nm = 0;
  truth.torque_sensor.noise_std_nm = 0;
  IdentifiedModel m = paper_model();
  m.motor_inertia_kg_m2.value = p.motor_inertia_kg_m2;
  m.motor_damping_nm_s_per_rad.value = p.motor_damping_nm_s_per_rad;
  m.joint_stiffness_nm_per_rad.value = p.joint_stiffness_nm_per_rad;
  m.joint_damping_nm_s_per_rad.value = p.joint_damping_nm_s_per_rad;
  m.gear_ratio.value = p.gear_ratio;
  m.coulomb_nm.value = 0;
  m.torque_offset_nm.value = 0;
  m.torque_gain.value = 1;
  const SensorScales scales = scales_of(truth);
  const LoopPlant plant = loop_plant_of(m, scales);
  ASSERT_EQ(plant.drive_delay_ticks, truth.drive.delay_ticks);
  Design d;
  d.controller.kp = 0.02;
  d.controller.ki = 0.3;
  d.controller.nominal_inertia_kg_m2 = p.motor_inertia_kg_m2;
  d.controller.nominal_damping_nm_s_per_rad = p.motor_damping_nm_s_per_rad;
  d.controller = reference_feedforward_variants(d.controller, m)[1];
  const app::JointConfig paper = sil::joint_config_for(truth, control::Compensation::dob);
  const app::JointConfig fw = tuned_joint_config(paper, m, scales, d);
  ASSERT_TRUE(fw.control.reference_ff.enabled);
  const std::vector<double> f = {10, 30, 50};
  const auto model = loop_response(plant, d.controller, f);
  for (std::size_t i = 0; i < f.size(); ++i) {
    const double sil_gain = sine_gain(truth, fw, 0.5, f[i]);
    EXPECT_NEAR(sil_gain, std::abs(model[i].closed_loop), 0.03) << f[i] << " Hz";
  }
  const LoopAnalysis a = analyse(plant, d.controller);
  EXPECT_NEAR(step_overshoot_pct(truth, fw, 2.0), a.overshoot_pct, 2.0);
  // Noise: a zero reference, the sensor's noise on, the true torque's RMS after the start.
  truth.torque_sensor.noise_std_nm = 0.05;
  Experiment x;
  x.duration_s = 2.0;
  x.reference = [](double) { return 0.0; };
  const ExperimentResult r = run_experiment(truth, fw, x);
  ASSERT_FALSE(r.aborted) << r.problem;
  double sq = 0;
  int n = 0;
  for (const RawTick& t : r.ticks) {
    if (t.t_s < 0.2) continue;
    sq += t.tau_true_nm * t.tau_true_nm;
    ++n;
  }
  const double measured = std::sqrt(sq / n) / 0.05;
  EXPECT_NEAR(measured, a.noise_gain, 0.15 * a.noise_gain) << measured;
}

// A 2-DOF design carries the prefilter and its switch to the firmware, for either compensation.
TEST(Tune, TheReferenceFeedForwardReachesTheFirmware) {
  const IdentifiedModel m = paper_model();
  Design d;
  d.controller = reference_feedforward_variants(d.controller, m).back();
  const app::JointConfig base{};
  app::JointConfig j = tuned_joint_config(base, m, SensorScales{}, d);
  EXPECT_FALSE(app::validate(j));
  EXPECT_TRUE(j.control.reference_ff.enabled);
  EXPECT_DOUBLE_EQ(j.control.reference_ff.prefilter_time_constant_s, d.controller.prefilter_s);
  EXPECT_DOUBLE_EQ(d.controller.reference_spring.stiffness_nm_per_rad, 52.846);
  d.controller.dob = false;
  j = tuned_joint_config(base, m, SensorScales{}, d);
  EXPECT_TRUE(j.control.reference_ff.enabled);
  EXPECT_EQ(j.control.compensation, control::Compensation::friction);
  // The 1-DOF design leaves it off.
  EXPECT_FALSE(tuned_joint_config(base, m, SensorScales{}, Design{}).control.reference_ff.enabled);
}

TEST(ModelToml, RoundTripsAndRejectsBadValues) {
  const IdentifiedModel m = paper_model();
  IdentifiedModel back;
  ASSERT_EQ(model_from_toml(model_to_toml(m), "m.toml", &back), "");
  EXPECT_DOUBLE_EQ(back.joint_stiffness_nm_per_rad.value, 52.846);
  EXPECT_DOUBLE_EQ(back.delay_s.sigma, 1e-5);
  std::string bad = model_to_toml(m);
  const auto at = bad.find("[model.gear_ratio]\nvalue = 100");
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 30, "[model.gear_ratio]\nvalue = nan");
  const std::string e = model_from_toml(bad, "m.toml", &back);
  EXPECT_NE(e.find("gear_ratio.value"), std::string::npos) << e;
  EXPECT_NE(model_from_toml("[x]\n", "m.toml", &back).find("no [model]"), std::string::npos);
}

}  // namespace
}  // namespace tjc::commission
