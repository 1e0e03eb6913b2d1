// The SIL end to end: determinism, every scenario, and the paper's result reproduced.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "metrics.hpp"
#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"

namespace {

using namespace tjc::sil;
using tjc::control::Compensation;

Metrics run(const SilConfig& c, const std::string& scenario, Compensation comp,
            RunOptions options = {}) {
  const ScenarioInfo s = *find_scenario(scenario);
  return compute_metrics(run_scenario(c, s, comp, options), s);
}

SilConfig tuned_config() {
  SilConfig c;
  const auto issues = load_config_file(std::string(TJC_CONFIG_DIR) + "/tuned.toml", &c);
  EXPECT_TRUE(issues.empty());
  return c;
}

bool same_samples(const RunResult& a, const RunResult& b) {
  if (a.samples.size() != b.samples.size()) return false;
  for (size_t i = 0; i < a.samples.size(); ++i) {
    const Sample &x = a.samples[i], &y = b.samples[i];
    if (std::memcmp(&x.q_rad, &y.q_rad, sizeof(double) * 10) != 0) return false;
  }
  return true;
}

TEST(SilDeterminism, SameSeedIsBitIdenticalOtherSeedDiffers) {
  const ScenarioInfo s = *find_scenario("paper");
  RunOptions o;
  o.duration_s = 1.0;
  SilConfig c = default_config();
  const RunResult a = run_scenario(c, s, Compensation::dob, o);
  const RunResult b = run_scenario(c, s, Compensation::dob, o);
  EXPECT_TRUE(same_samples(a, b));
  c.seed = 2;
  const RunResult d = run_scenario(c, s, Compensation::dob, o);
  EXPECT_FALSE(same_samples(a, d)) << "the seed must reach the sensor noise";
}

// Every scenario, every controller: runs to the end without a fault and gives finite metrics.
class EveryScenario : public ::testing::TestWithParam<std::tuple<std::string, Compensation>> {};

TEST_P(EveryScenario, RunsCleanly) {
  const auto& [name, comp] = GetParam();
  const ScenarioInfo s = *find_scenario(name);
  RunOptions o;
  o.duration_s = std::min(s.default_duration_s, 3.0);
  const RunResult r = run_scenario(default_config(), s, comp, o);
  ASSERT_EQ(r.samples.size(), static_cast<size_t>(std::llround(o.duration_s * 1000)));
  const Metrics m = compute_metrics(r, s);
  EXPECT_EQ(m.fault_ticks, 0);
  EXPECT_TRUE(std::isfinite(m.rms_torque_error_nm));
  // Torque loop bounded: the RMS error stays well below the references' size (2-5 Nm)...
  EXPECT_LT(m.rms_torque_error_nm, name == "torque-chirp" || name == "position-step" ? 5.0 : 1.0);
  // ... and the link follows position commands to within the PD's static error.
  if (s.mode == tjc::app::ControlMode::position) {
    EXPECT_LT(m.max_position_error_rad, 0.6);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Sil, EveryScenario,
    ::testing::Combine(::testing::Values("paper", "position-step", "torque-step", "torque-sine",
                                         "torque-chirp", "disturbance-step"),
                       ::testing::Values(Compensation::dob, Compensation::friction,
                                         Compensation::none)),
    [](const auto& test) {
      std::string n = std::get<0>(test.param) + "_" + compensation_name(std::get<1>(test.param));
      for (char& ch : n) {
        if (ch == '-') ch = '_';
      }
      return n;
    });

// The paper's result (Fig. 5, 6): with Table 2 gains at n = 100, realistic sensors and friction,
// the DOB controller has the lower torque error and oscillates less. Measured over seeds 1-8
// (docs/CONTROL.md): friction/DOB RMS error ratio 1.92-2.19, oscillation amplitude ratio
// 1.19-1.55. The asserted margins (1.5 and 1.1) sit below the smallest measured ratio.
TEST(PaperResult, DobHasLowerTorqueErrorAndSmallerOscillation) {
  const SilConfig c = default_config();
  const Metrics dob = run(c, "paper", Compensation::dob);
  const Metrics fric = run(c, "paper", Compensation::friction);
  EXPECT_LT(dob.rms_torque_error_nm * 1.5, fric.rms_torque_error_nm);
  EXPECT_LT(dob.oscillation_peak_nm * 1.1, fric.oscillation_peak_nm);
  EXPECT_LT(dob.max_torque_error_nm, fric.max_torque_error_nm);
  // PAPER.md: sensor noise sets the floor, about 0.02 Nm with 0.05 Nm noise.
  EXPECT_GT(dob.rms_torque_error_nm, 0.01);
  EXPECT_LT(dob.rms_torque_error_nm, 0.05);
}

// Without sensor noise the controllers' own oscillation shows: the DOB's is much smaller
// (measured RMS above 2 Hz 0.013 vs 0.020 Nm).
TEST(PaperResult, WithoutSensorNoiseDobOscillationRmsIsLower) {
  SilConfig c = default_config();
  c.torque_sensor.noise_std_nm = 0;
  const Metrics dob = run(c, "paper", Compensation::dob);
  const Metrics fric = run(c, "paper", Compensation::friction);
  EXPECT_LT(dob.oscillation_rms_nm * 1.3, fric.oscillation_rms_nm);
}

TEST(PaperResult, FixedPointFirmwareMatchesFloat) {
  RunOptions fixed;
  fixed.scalar = ControlScalar::fixed_q16;
  const Metrics f = run(default_config(), "paper", Compensation::dob);
  const Metrics q = run(default_config(), "paper", Compensation::dob, fixed);
  // Same plant and noise; the arithmetic differs by ~1e-5 Nm motor torque per tick, which the
  // loop does not amplify: the RMS error agrees to a few percent (measured 0.1 %).
  EXPECT_NEAR(q.rms_torque_error_nm, f.rms_torque_error_nm, 0.05 * f.rms_torque_error_nm);
}

// The paper's gains ring on a torque step (lightly damped type-2 loop); the tuned set does not
// ring on a position step and damps the torque step.
TEST(TunedGains, PositionStepDoesNotRing) {
  const SilConfig c = tuned_config();
  for (Compensation comp : {Compensation::dob, Compensation::friction}) {
    const Metrics m = run(c, "position-step", comp);
    EXPECT_LT(m.overshoot_pct, 2.0) << compensation_name(comp);
    EXPECT_LT(m.settling_time_s, 0.5) << compensation_name(comp);
    EXPECT_EQ(m.fault_ticks, 0);
  }
}

TEST(TunedGains, TorqueStepOvershootFallsFromThePapersGains) {
  RunOptions locked;
  locked.link_locked = true;
  const Metrics paper = run(default_config(), "torque-step", Compensation::dob, locked);
  const Metrics tuned = run(tuned_config(), "torque-step", Compensation::dob, locked);
  EXPECT_GT(paper.overshoot_pct, 50.0) << "Table 2 gains are expected to ring (PAPER.md)";
  EXPECT_LT(tuned.overshoot_pct, 0.5 * paper.overshoot_pct);
}

TEST(Scenarios, GravityFeedForwardRemovesTheStaticPositionError) {
  // With the paper's PD (8 Nm/rad) gravity holds the link well short of a 0.5 rad step:
  // 8 (0.5 - q) = m g lc sin q gives q = 0.2 rad. With m g lc sin(q_r) fed forward the PD only
  // has to move the link; after 8 s (the lightly damped swing has decayed) it is at the target.
  const ScenarioInfo s = *find_scenario("position-step");
  RunOptions o;
  o.duration_s = 8.0;
  SilConfig c = default_config();
  const Sample without = run_scenario(c, s, Compensation::dob, o).samples.back();
  c.gravity_feedforward = true;
  const Sample with = run_scenario(c, s, Compensation::dob, o).samples.back();
  EXPECT_GT(without.q_ref_rad - without.q_rad, 0.25);
  EXPECT_LT(std::fabs(with.q_ref_rad - with.q_rad), 0.05);
}

TEST(Scenarios, DobRejectsAMotorSideDisturbanceStep) {
  // Holding position, a 0.02 Nm step on the motor side: the DOB cancels it before it moves the
  // link; PI alone (no compensation) lets the position error grow until the integral catches up.
  const Metrics dob = run(default_config(), "disturbance-step", Compensation::dob);
  const Metrics none = run(default_config(), "disturbance-step", Compensation::none);
  EXPECT_LT(dob.max_position_error_rad * 3, none.max_position_error_rad);
}

// The host stops sending setpoints mid-sine: within the command timeout (50 ms) plus one tick the
// joint latches the timeout fault and damps the link (the default reaction), and the measured
// torque stays within the limits throughout.
TEST(Scenarios, CommandTimeoutInTheSilLatchesAndDamps) {
  const ScenarioInfo s = *find_scenario("torque-sine");
  RunOptions o;
  o.command_dropout_s = 1.0;
  const RunResult r = run_scenario(default_config(), s, Compensation::dob, o);
  double fault_time = -1;
  double max_speed_after = 0, max_torque_after = 0;
  for (const Sample& x : r.samples) {
    if (fault_time < 0 && (x.fault & tjc::app::kFaultCommandTimeout)) fault_time = x.t_s;
    if (fault_time >= 0 && x.t_s > fault_time + 1.0) {
      max_speed_after = std::fmax(max_speed_after, std::fabs(x.dq_rad_s));
      max_torque_after = std::fmax(max_torque_after, std::fabs(x.tau_true_nm));
    }
    EXPECT_LT(std::fabs(x.tau_true_nm), default_config().joint.limits.max_joint_torque_nm);
  }
  ASSERT_GE(fault_time, 0.0) << "the timeout never fired";
  EXPECT_GT(fault_time, 1.0 + 0.050 - 1e-9);
  EXPECT_LE(fault_time, 1.0 + 0.050 + 0.002);
  EXPECT_EQ(r.samples.back().mode, static_cast<uint8_t>(tjc::app::DriveState::fault));
  // Damped: a second after the fault the link has nearly stopped, and the damping loop does not
  // ring (with 5 Nm s/rad instead of the default 1 it does, at +-19 Nm: measured).
  EXPECT_LT(max_speed_after, 0.3);
  EXPECT_LT(max_torque_after, 0.5);
}

TEST(Scenarios, LockedLinkStaysPut) {
  const ScenarioInfo s = *find_scenario("torque-step");
  RunOptions o;
  o.link_locked = true;
  const RunResult r = run_scenario(default_config(), s, Compensation::dob, o);
  for (const Sample& x : r.samples) ASSERT_NEAR(x.q_rad, 0.0, 1e-5);
  // And the torque follows the step: after 1 s it is within 0.2 Nm of 5 Nm.
  EXPECT_NEAR(r.samples.back().tau_true_nm, 5.0, 0.2);
}

}  // namespace

namespace {

// joint_sil streams its samples (issue 19: memory must not grow with --duration): the online
// metrics must equal the ones computed from a stored run, and the run must store nothing.
TEST(StreamedRun, OnlineMetricsEqualStoredOnesAndNothingIsKept) {
  const SilConfig c = default_config();
  for (const char* name : {"torque-step", "position-step", "paper"}) {
    const ScenarioInfo s = *find_scenario(name);
    RunOptions stored;
    stored.duration_s = 1.5;
    const RunResult kept = run_scenario(c, s, Compensation::dob, stored);
    const Metrics expected = compute_metrics(kept, s);

    RunOptions streamed = stored;
    streamed.keep_samples = false;
    MetricsAccumulator acc(s, c.period_s, streamed.duration_s);
    size_t n = 0;
    double last_t = -1;
    streamed.on_sample = [&](const Sample& x) {
      EXPECT_GT(x.t_s, last_t) << "samples in time order";
      last_t = x.t_s;
      acc.add(x);
      ++n;
    };
    const RunResult run = run_scenario(c, s, Compensation::dob, streamed);
    EXPECT_TRUE(run.samples.empty()) << name;
    EXPECT_EQ(n, kept.samples.size()) << name;
    const auto a = metric_fields(expected), b = metric_fields(acc.finish());
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      if (std::isnan(a[i].second)) {
        EXPECT_TRUE(std::isnan(b[i].second)) << name << " " << a[i].first;
      } else {
        EXPECT_EQ(a[i].second, b[i].second) << name << " " << a[i].first;
      }
    }
  }
  // A step scenario's step metrics are measured, not NaN (the online step logic ran).
  const ScenarioInfo step = *find_scenario("torque-step");
  RunOptions o;
  o.duration_s = 1.5;
  const Metrics m = compute_metrics(run_scenario(c, step, Compensation::dob, o), step);
  EXPECT_TRUE(std::isfinite(m.rise_time_s));
  EXPECT_GT(m.rise_time_s, 0.0);
}

}  // namespace
