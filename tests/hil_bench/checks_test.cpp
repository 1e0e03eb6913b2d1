// The checks' arithmetic on synthetic records whose answers are known.
#include "checks.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using namespace tjc::bench;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

TEST(StepResponse, OvershootRiseAndSettlingOfASecondOrderStep) {
  // x(t) = 1 - e^(-z w t) (cos(wd t) + z/sqrt(1-z^2) sin(wd t)): overshoot e^(-pi z/sqrt(1-z^2)).
  const double z = 0.3, w = 20.0, wd = w * std::sqrt(1 - z * z);
  std::vector<double> t, x;
  for (int i = 0; i < 2000; ++i) {
    const double ti = i * 1e-3;
    t.push_back(ti);
    x.push_back(1 - std::exp(-z * w * ti) *
                        (std::cos(wd * ti) + z / std::sqrt(1 - z * z) * std::sin(wd * ti)));
  }
  const StepResponse r = step_response(t, x, 0.0, 1.0, 2.0);
  EXPECT_NEAR(r.overshoot_percent, 100 * std::exp(-kPi * z / std::sqrt(1 - z * z)), 0.1);
  EXPECT_TRUE(r.rose);
  EXPECT_NEAR(r.rise_time_s, 0.064, 0.004);  // 10-90 % of this system, by simulation
  EXPECT_TRUE(r.settled);
  EXPECT_NEAR(r.settling_time_s, 4.0 / (z * w), 0.15);  // the 2 % rule of thumb
  // A downward step is the same response mirrored.
  std::vector<double> down;
  for (const double v : x) down.push_back(5.0 - 2.0 * v);
  const StepResponse d = step_response(t, down, 5.0, 3.0, 2.0);
  EXPECT_NEAR(d.overshoot_percent, r.overshoot_percent, 1e-9);
  EXPECT_NEAR(d.settling_time_s, r.settling_time_s, 1e-9);
  // Never reaching the target: no rise, not settled.
  std::vector<double> half(x.size(), 0.5);
  const StepResponse n = step_response(t, half, 0.0, 1.0, 2.0);
  EXPECT_FALSE(n.rose);
  EXPECT_FALSE(n.settled);
}

// A record of a first-order torque response (corner fc) to the scenario's chirp.
RunRecord first_order_chirp(const Scenario& sc, double fc) {
  const Step& s = sc.steps[0];
  RunRecord r;
  r.spans = {{0.0, s.duration_s, true, false, ""}};
  double y = 0;
  const double dt = 1e-3, a = std::exp(-2 * kPi * fc * dt);
  for (int i = 0; i < static_cast<int>(s.duration_s / dt); ++i) {
    const double t = i * dt;
    const double k = std::log(s.f1_hz / s.f0_hz);
    const double phase =
        2 * kPi * s.f0_hz * s.duration_s * (std::exp(k * t / s.duration_s) - 1) / k;
    const double u = s.amplitude * std::sin(phase);
    y = a * y + (1 - a) * u;
    r.fast.push_back({t, static_cast<float>(y), 0, 0, 0, 0, 2, 0, u, kNaN, 0});
  }
  r.end_s = s.duration_s;
  return r;
}

Scenario chirp_scenario(double min_hz) {
  Scenario sc;
  sc.name = "chirp";
  Step s;
  s.label = "chirp";
  s.action = Action::torque_chirp;
  s.amplitude = 2.0;
  s.f0_hz = 1.0;
  s.f1_hz = 60.0;
  s.log_sweep = true;
  s.duration_s = 8.0;
  sc.steps.push_back(s);
  Check c;
  c.kind = CheckKind::bandwidth;
  c.step = "chirp";
  c.limit = min_hz;
  sc.checks.push_back(c);
  return sc;
}

TEST(Checks, BandwidthOfAKnownFirstOrderSystem) {
  for (const double fc : {5.0, 12.0, 25.0}) {
    const Scenario sc = chirp_scenario(0.0);
    const ScenarioResult res = evaluate(sc, first_order_chirp(sc, fc));
    ASSERT_FALSE(res.checks.empty());
    // The discrete first-order lag's -3 dB is a little below fc at 1 kHz; windows smear it.
    EXPECT_NEAR(res.checks[0].measured, fc, 0.12 * fc) << fc;
  }
  const Scenario strict = chirp_scenario(20.0);
  const ScenarioResult res = evaluate(strict, first_order_chirp(strict, 10.0));
  EXPECT_FALSE(res.passed) << "10 Hz is below the 20 Hz asked for";
}

TEST(Checks, TorqueErrorFaultsAndTheImplicitChecks) {
  Scenario sc;
  sc.name = "x";
  Step s;
  s.label = "run";
  s.action = Action::torque_step;
  s.torque_nm = 1.0;
  s.duration_s = 1.0;
  sc.steps.push_back(s);
  Check rms;
  rms.kind = CheckKind::rms_torque_error;
  rms.step = "run";
  rms.limit = 0.11;
  sc.checks.push_back(rms);
  RunRecord r;
  r.spans = {{0.0, 1.0, true, false, ""}};
  for (int i = 0; i < 1000; ++i) {  // error alternates +-0.1: RMS 0.1
    r.fast.push_back(
        {i * 1e-3, static_cast<float>(i % 2 ? 0.9 : 1.1), 0, 0, 0, 0, 2, 0, 1.0, kNaN, 0});
  }
  r.end_s = 1.0;
  ScenarioResult res = evaluate(sc, r);
  EXPECT_TRUE(res.passed);
  EXPECT_NEAR(res.checks[0].measured, 0.1, 1e-6);
  // A fault the scenario did not expect fails it, whatever the other checks say.
  r.faults_seen = 1u << 5;  // command_timeout
  res = evaluate(sc, r);
  EXPECT_FALSE(res.passed);
  sc.expected_faults = {"command_timeout"};
  EXPECT_TRUE(evaluate(sc, r).passed);
  r.aborted = true;
  r.abort_reason = "safety limit: ...";
  EXPECT_FALSE(evaluate(sc, r).passed);
}

}  // namespace

namespace {

// A record of a second-order torque response (natural frequency fn, damping z: a resonance peak
// of 1 / (2 z sqrt(1 - z^2)) over the static gain) to the scenario's chirp, by semi-implicit
// Euler at 100 kHz sampled at 1 kHz.
RunRecord second_order_chirp(const Scenario& sc, double fn, double z) {
  const Step& s = sc.steps[0];
  RunRecord r;
  r.spans = {{0.0, s.duration_s, true, false, ""}};
  const double w = 2 * kPi * fn, h = 1e-5;
  double y = 0, v = 0;
  const double k = std::log(s.f1_hz / s.f0_hz);
  for (int i = 0; i < static_cast<int>(s.duration_s * 1e5); ++i) {
    const double t = i * h;
    const double u = s.amplitude * std::sin(2 * kPi * s.f0_hz * s.duration_s *
                                            (std::exp(k * t / s.duration_s) - 1) / k);
    v += h * (w * w * (u - y) - 2 * z * w * v);
    y += h * v;
    if (i % 100 == 0) r.fast.push_back({t, static_cast<float>(y), 0, 0, 0, 0, 2, 0, u, kNaN, 0});
  }
  r.end_s = s.duration_s;
  return r;
}

}  // namespace

TEST(Checks, ResonancePeakOfAKnownSecondOrderSystem) {
  Scenario sc = chirp_scenario(0.0);
  sc.checks[0].kind = CheckKind::resonance_peak;
  for (const double z : {0.1, 0.2, 0.4}) {
    sc.checks[0].limit = 1.41;
    const ScenarioResult res = evaluate(sc, second_order_chirp(sc, 15.0, z));
    ASSERT_FALSE(res.checks.empty());
    const double expected = 1.0 / (2 * z * std::sqrt(1 - z * z));
    // Windows of two cycles average the gain over a band: the sharp peaks read a little low.
    EXPECT_NEAR(res.checks[0].measured, expected, 0.15 * expected) << z;
    EXPECT_EQ(res.checks[0].passed, expected <= 1.41) << z << ": " << res.checks[0].message;
    EXPECT_NE(res.checks[0].message.find("at 1"), std::string::npos) << res.checks[0].message;
  }
  // A first-order lag has no peak: the largest gain is the low-frequency one.
  const ScenarioResult lag = evaluate(sc, first_order_chirp(sc, 10.0));
  EXPECT_NEAR(lag.checks[0].measured, 1.0, 0.05);
  EXPECT_TRUE(lag.checks[0].passed);
}
