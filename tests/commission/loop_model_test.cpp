#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "commission/loop_model.hpp"

namespace tjc::commission {
namespace {

double peak_frequency(const LoopPlant& p, const LoopController& k) {
  std::vector<double> f;
  for (double x = 2; x < 100; x += 0.25) f.push_back(x);
  const auto r = loop_response(p, k, f);
  double best = 0, at = 0;
  for (const auto& pt : r) {
    if (std::abs(pt.closed_loop) > best) {
      best = std::abs(pt.closed_loop);
      at = pt.f_hz;
    }
  }
  return at;
}

// What the SIL measured (issue 18): Table 2 gains ring at 11 Hz with a +16 dB peak and overshoot
// 54-66 %; tuned.toml's gains overshoot 17 %. The model, built from the same plant and the
// firmware's own filter design, predicts them (its bandwidth is the linear one: friction lowers
// the SIL's at small amplitudes, which is why tune checks every design in the SIL).
TEST(LoopModel, PredictsTheMeasuredPaperAndTunedLoops) {
  const LoopPlant plant;
  LoopController paper;
  const LoopAnalysis a = analyse(plant, paper);
  std::printf("paper: stable %d pm %.1f gm %.1f S %.1f T %.1f bw %.1f os %.0f peak at %.1f\n",
              a.stable, a.phase_margin_deg, a.gain_margin_db, a.sensitivity_peak_db,
              a.closed_loop_peak_db, a.bandwidth_hz, a.overshoot_pct, peak_frequency(plant, paper));
  EXPECT_TRUE(a.stable);
  EXPECT_NEAR(a.closed_loop_peak_db, 16, 4);
  EXPECT_NEAR(peak_frequency(plant, paper), 11, 2);
  EXPECT_GT(a.overshoot_pct, 40);
  LoopController tuned = paper;
  tuned.kp = 0.05;
  tuned.ki = 0.3;
  const LoopAnalysis t = analyse(plant, tuned);
  std::printf("tuned: stable %d pm %.1f gm %.1f S %.1f T %.1f bw %.1f os %.0f\n", t.stable,
              t.phase_margin_deg, t.gain_margin_db, t.sensitivity_peak_db, t.closed_loop_peak_db,
              t.bandwidth_hz, t.overshoot_pct);
  EXPECT_NEAR(t.overshoot_pct, 17, 4);
  EXPECT_GT(t.bandwidth_hz, 38);
  // An over-estimated inertia (x2) destabilises Table 2 gains (issue 18).
  LoopController heavy = paper;
  heavy.nominal_inertia_kg_m2 *= 2;
  EXPECT_FALSE(analyse(plant, heavy).stable);
}

TEST(LoopModel, TorqueLimitBoundFallsWithAmplitude) {
  const LoopPlant plant;
  const double f2 = torque_limited_bandwidth_hz(plant, 2.0, 0.3);
  const double f5 = torque_limited_bandwidth_hz(plant, 5.0, 0.3);
  EXPECT_GT(f2, f5);
  // At the bound, the motor torque for a -3 dB sine is the drive's limit.
  EXPECT_NEAR(2.0 * std::sqrt(0.5) / std::abs(plant_response(plant, f2)), 0.3, 0.01);
}

}  // namespace
}  // namespace tjc::commission
