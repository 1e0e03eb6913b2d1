#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "commission/experiment.hpp"
#include "commission/identify.hpp"

namespace tjc::commission {
namespace {

app::JointConfig id_config(const sil::SilConfig& c) {
  app::JointConfig j = sil::joint_config_for(c, control::Compensation::none);
  j.control.pi.kp = 0.04;
  j.control.pi.ki = 0.5;
  j.detection.deflection_mismatch_nm = 0;
  j.detection.dob_fault_limit_nm = 0;
  // The calibration is what is being measured: its drift rule is off too.
  j.detection.deflection_drift_nm = 0;
  j.detection.torque_gain_drift = 0;
  return j;
}

struct Records {
  Signals rest, locked, free;
  Multisine locked_excitation;
};

Records record(const sil::SilConfig& truth) {
  const app::JointConfig fw = id_config(truth);
  const SensorScales sc;
  Records r;
  Experiment rest;
  rest.drive_on = false;
  rest.duration_s = 1.0;
  r.rest = to_signals(run_experiment(truth, fw, rest).ticks, sc);
  Experiment lk;
  lk.duration_s = 4.0;
  r.locked_excitation = make_multisine(3, 100, 30, 1.0, 4.0);
  lk.reference = [&](double t) { return r.locked_excitation(t); };
  r.locked = to_signals(run_experiment(truth, fw, lk).ticks, sc);
  Experiment fr;
  fr.link_locked = false;
  fr.duration_s = 4.0;
  fr.angle_window_rad = 0.5;
  const Multisine mf = make_multisine(2, 20, 12, 1.0, 0.8);
  fr.reference = [&](double t) { return mf(t); };
  r.free = to_signals(run_experiment(truth, fw, fr).ticks, sc);
  return r;
}

// A joint unlike the paper's, with a sensor offset and gain error: every identified quantity
// lands within the commissioning tolerances of the truth, and inside a few of its own sigmas.
TEST(Identify, RecoversANonPaperJoint) {
  sil::SilConfig truth = sil::default_config();
  truth.plant.gear_ratio = 80;
  truth.plant.joint_stiffness_nm_per_rad *= 0.7;
  truth.plant.motor_inertia_kg_m2 *= 1.3;
  truth.torque_sensor.offset_nm = 0.4;
  truth.torque_sensor.gain_error = 0.03;
  const Records r = record(truth);
  const RestFit rest = fit_rest(r.rest);
  const LockedFit locked = fit_locked(r.locked, rest.offset_nm.value, r.locked_excitation);
  const FreeFit free = fit_free(r.free, rest.offset_nm.value);
  const Identification id = combine(rest, locked, &free, SensorScales{});
  ASSERT_TRUE(id.ok()) << id.problems.front();
  const IdentifiedModel& m = id.model;
  EXPECT_NEAR(m.torque_offset_nm.value, 0.4, 0.02);
  EXPECT_NEAR(m.torque_gain.value, 1.03, 0.01);
  EXPECT_NEAR(m.gear_ratio.value, 80, 0.8);
  EXPECT_NEAR(m.joint_stiffness_nm_per_rad.value / truth.plant.joint_stiffness_nm_per_rad, 1, 0.02);
  EXPECT_NEAR(m.motor_inertia_kg_m2.value / truth.plant.motor_inertia_kg_m2, 1, 0.02);
  EXPECT_NEAR(m.coulomb_nm.value / truth.plant.friction.coulomb_nm, 1, 0.2);
  EXPECT_NEAR(m.delay_s.value, 1.5e-3, 0.1e-3);  // drive delay 1 tick + the hold's half tick
  EXPECT_GT(m.motor_inertia_kg_m2.sigma, 0);
  EXPECT_LT(std::fabs(m.motor_inertia_kg_m2.value - truth.plant.motor_inertia_kg_m2),
            10 * m.motor_inertia_kg_m2.sigma + 0.01 * truth.plant.motor_inertia_kg_m2);
}

// Records that cannot be fitted say why.
TEST(Identify, RefusesWhatCannotBeFitted) {
  const sil::SilConfig truth = sil::default_config();
  const app::JointConfig fw = id_config(truth);
  const SensorScales sc;
  const Multisine ms = make_multisine(3, 100, 30, 1.0, 4.0);
  // Not moving: the drive never enabled.
  Experiment off;
  off.drive_on = false;
  off.duration_s = 4.0;
  const LockedFit still = fit_locked(to_signals(run_experiment(truth, fw, off).ticks, sc), 0, ms);
  EXPECT_NE(still.problem.find("drive was off"), std::string::npos) << still.problem;
  // Enabled with a zero reference: it does not move.
  Experiment zero;
  zero.duration_s = 4.0;
  zero.reference = [](double) { return 0.0; };
  const LockedFit z = fit_locked(to_signals(run_experiment(truth, fw, zero).ticks, sc), 0, ms);
  EXPECT_NE(z.problem.find("not moving"), std::string::npos) << z.problem;
  // The locked excitation on a free link.
  Experiment loose;
  loose.link_locked = false;
  loose.duration_s = 4.0;
  const Multisine small = make_multisine(3, 100, 30, 1.0, 0.5);
  loose.reference = [&](double t) { return small(t); };
  const LockedFit l = fit_locked(to_signals(run_experiment(truth, fw, loose).ticks, sc), 0, small);
  EXPECT_NE(l.problem.find("not locked"), std::string::npos) << l.problem;
  // Saturation: an excitation the drive cannot follow.
  Experiment big;
  big.duration_s = 4.0;
  const Multisine huge = make_multisine(3, 100, 30, 1.0, 40.0);
  big.reference = [&](double t) { return huge(t); };
  const LockedFit s = fit_locked(to_signals(run_experiment(truth, fw, big).ticks, sc), 0, huge);
  EXPECT_NE(s.problem.find("saturated"), std::string::npos) << s.problem;
  // Too much noise: the firmware's own noise check faults the joint first, and the experiment
  // stops there, disabled.
  sil::SilConfig noisy = truth;
  noisy.torque_sensor.noise_std_nm = 1.0;
  Experiment rest;
  rest.drive_on = false;
  rest.duration_s = 1.0;
  const ExperimentResult nr = run_experiment(noisy, fw, rest);
  EXPECT_TRUE(nr.aborted);
  EXPECT_TRUE(nr.left_disabled);
  EXPECT_NE(nr.problem.find("faulted"), std::string::npos) << nr.problem;
  EXPECT_NE(fit_rest(to_signals(nr.ticks, sc)).problem.find("too short"), std::string::npos);
  // A noisy record the firmware lets through is refused by the fit.
  Signals synthetic;
  sim::Rng rng(7);
  for (int k = 0; k < 1000; ++k) {
    synthetic.theta.push_back(0);
    synthetic.q.push_back(0);
    synthetic.tau.push_back(0.6 * rng.gaussian());
    synthetic.u.push_back(0);
  }
  synthetic.disabled = 1000;
  EXPECT_NE(fit_rest(synthetic).problem.find("too noisy"), std::string::npos);
}

TEST(Identify, MultisineIsBoundedAndOnTheLines) {
  const Multisine m = make_multisine(3, 100, 30, 1.0, 2.5);
  double peak = 0;
  for (double t = 0; t < 2.0; t += 1e-4) peak = std::max(peak, std::fabs(m(t)));
  EXPECT_NEAR(peak, 2.5, 1e-9);
  for (double f : m.freq_hz) EXPECT_NEAR(f, std::round(f), 1e-12);  // whole periods in 1 s
  EXPECT_NEAR(m(0.3), m(1.3), 1e-9);
}

}  // namespace
}  // namespace tjc::commission
