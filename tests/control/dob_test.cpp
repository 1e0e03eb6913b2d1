// Disturbance observer (dob.hpp) on a simulated rigid motor Jm th'' + bm th' = tau_m - d, with the
// angle quantised by a 16384-count encoder and fed to the observer as increments.
//
// What the observer should give, derived here once and used by every test below. With the
// nominal parameters equal to the plant's, the velocity branch Q (Jm s + bm) sees the mean
// velocity over each period held as a staircase, instead of the continuous velocity. The
// difference r(t) = staircase - w(t) has zero mean in every period, and for a net torque
// F = Jm w' constant over period k it is a sawtooth. Working it through, the estimate is
//     tau_e[m] = Q[d](mT) - sum_j E_j F[m - j] - (quantisation) - (bm Q[r], tiny),
//     E_j = T/2 (q((j+1)T) + q(jT)) - (s((j+1)T) - s(jT)),
// i.e. the trapezoid rule's error on period j of Q's impulse response q (s its step response).
// sum_j E_j = -T^2 q'(0) / 12 = -(T/fc)^2 / 4 for Q31: 2.8 % of a sustained net torque at the
// default fc = 3 T, which only matters while the motor accelerates.
// Encoder quantisation: the counts carry an error n_k in [0, 1) count; through the velocity
// branch (impulse response g_j per count) it gives sum_j (g_j - g_{j-1}) n_{m-j}, so at most
// 1/2 sum_j |g_j - g_{j-1}| once the constant part of n cancels (sum_j (g_j - g_{j-1}) = 0).
#include <cmath>
#include <complex>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "control/dob.hpp"
#include "control/fixed_point.hpp"
#include "test_support.hpp"

namespace tjc::control {
namespace {

using test::kPiRef;

constexpr double kPeriod = 1e-3;
constexpr double kCountsPerRev = 16384.0;
const double kRadPerCount = 2.0 * kPiRef / kCountsPerRev;

DobSignals signals() {
  DobSignals s;
  s.period_s = kPeriod;
  s.motor_rad_per_count = kRadPerCount;
  s.max_motor_torque_nm = 0.3;
  s.max_counts_per_period = 900.0 * kPeriod / kRadPerCount;  // 900 rad/s
  return s;
}

// The theory above, for Q31 with time constant fc.
struct Q31Theory {
  double fc;
  std::vector<double> trapezoid_error;  // E_j
  double quantisation_bound;            // Nm, worst case
  double sum_abs_trapezoid;             // sum |E_j|
  double sum_abs_g = 0.0;               // sum |g_j|, Nm per count

  explicit Q31Theory(double fc_s, double jm, double bm) : fc(fc_s) {
    const int n = static_cast<int>(60.0 * fc / kPeriod) + 20;  // e^-60: the rest is nothing
    double previous_g = 0.0, variation = 0.0;
    sum_abs_trapezoid = 0.0;
    for (int j = 0; j < n; ++j) {
      const double t0 = j * kPeriod, t1 = (j + 1) * kPeriod;
      const double e = kPeriod / 2 * (test::q31_impulse(t1, fc) + test::q31_impulse(t0, fc)) -
                       (test::q31_step(t1, fc) - test::q31_step(t0, fc));
      trapezoid_error.push_back(e);
      sum_abs_trapezoid += std::fabs(e);
      // Velocity branch, Nm per count of increment: ZOH of Q (Jm s + bm) on counts * rad/T.
      const double g = kRadPerCount / kPeriod *
                       (jm * (test::q31_impulse(t1, fc) - test::q31_impulse(t0, fc)) +
                        bm * (test::q31_step(t1, fc) - test::q31_step(t0, fc)));
      variation += std::fabs(g - previous_g);
      sum_abs_g += std::fabs(g);
      previous_g = g;
    }
    variation += std::fabs(previous_g);
    quantisation_bound = 0.5 * variation;
  }

  // Bound on |tau_e - Q[d]| at sample m from the net torques F[0..m] (one per period):
  // the trapezoid term, plus bm Q[r] <= bm max|F| / Jm * T / 2 * int|q| (int|q| = 1.5 for Q31,
  // the total variation of its step response), plus the quantisation.
  double bound(const std::vector<double>& net_torque, std::size_t m, double jm, double bm) const {
    double b = 0.0, fmax = 0.0;
    for (std::size_t j = 0; j < trapezoid_error.size() && j <= m; ++j) {
      b += std::fabs(trapezoid_error[j] * net_torque[m - j]);
      fmax = std::fmax(fmax, std::fabs(net_torque[m - j]));
    }
    // 2 %: the first-order model (w' constant within a period; bm changes it by T bm / Jm =
    // 0.34 % per period, a sinusoidal d by w T).
    return 1.02 * b + bm * fmax / jm * kPeriod / 2 * 1.5 + quantisation_bound;
  }
};

// One simulated run: the motor, the encoder and three observers (double, float, Q16) fed the
// same signals. The drive computes tau_m from the measured counts (and, if `compensate`, adds the
// double observer's estimate); it is rounded to the Q16 grid so all three observers see exactly
// the torque the plant gets.
struct SimRun {
  std::vector<double> time, d_filtered, net_torque, velocity;
  std::vector<double> est_double, est_float, est_q16;
};

struct Scenario {
  double plant_jm = 33.3e-7, plant_bm = 1.14e-5;
  DobConfig config{};
  std::function<double(double)> disturbance = [](double) { return 0.0; };
  std::function<double(double)> q_of_disturbance = [](double) { return 0.0; };  // Q[d](t)
  // tau_m from (time, measured mean velocity, dob estimate)
  std::function<double(double, double, double)> drive;
  bool compensate = false;
  double initial_angle = 0.0;
  double initial_velocity = 0.0;
  int periods = 1000;
};

SimRun simulate(const Scenario& sc) {
  test::RigidMotor motor;
  motor.jm = sc.plant_jm;
  motor.bm = sc.plant_bm;
  motor.angle = sc.initial_angle;
  motor.velocity = sc.initial_velocity;
  test::Encoder encoder(kCountsPerRev, sc.initial_angle);
  DisturbanceObserver<double> dob_d;
  DisturbanceObserver<float> dob_f;
  DisturbanceObserver<Q16> dob_q;
  EXPECT_FALSE(validate(sc.config, kPeriod));
  dob_d.configure(sc.config, signals());
  dob_f.configure(sc.config, signals());
  dob_q.configure(sc.config, signals());
  // At constant speed and zero torque the observer starts converged: reset(0).
  SimRun run;
  double measured_velocity = sc.initial_velocity, estimate = 0.0;
  for (int k = 1; k <= sc.periods; ++k) {
    const double t_start = (k - 1) * kPeriod;
    double tau = sc.drive(t_start, measured_velocity, 0.0);
    if (sc.compensate) tau += estimate;
    tau = Q16::from_double(tau).to_double();  // exactly representable in Q16 and float
    const double w0 = motor.velocity;
    motor.advance(kPeriod, tau, sc.disturbance);
    const int32_t counts = encoder.delta(motor.angle);
    measured_velocity = counts * kRadPerCount / kPeriod;
    estimate = dob_d.update(tau, counts);
    run.est_double.push_back(estimate);
    run.est_float.push_back(static_cast<double>(dob_f.update(static_cast<float>(tau), counts)));
    run.est_q16.push_back(dob_q.update(Q16::from_double(tau), counts).to_double());
    run.time.push_back(k * kPeriod);
    run.d_filtered.push_back(sc.q_of_disturbance(k * kPeriod));
    run.net_torque.push_back(sc.plant_jm * (motor.velocity - w0) / kPeriod);
    run.velocity.push_back(motor.velocity);
  }
  return run;
}

// Velocity PI on the measured mean velocity: crossover 100 rad/s on Jm, integral corner 20 rad/s.
std::function<double(double, double, double)> speed_drive(double target) {
  auto integral = std::make_shared<double>(0.0);
  return [target, integral](double, double measured, double) {
    const double kv = 33.3e-7 * 100.0, ki = kv * 20.0;
    const double e = target - measured;
    *integral += ki * e * kPeriod;
    return std::fmax(-0.3, std::fmin(0.3, kv * e + *integral));
  };
}

// Extra rounding of the float and Q16 observers over double. Q16: each branch output rounds to
// 0.5 LSB; the states are scaled to the full range (2^15 per Nm, 4 per count) so their own
// rounding, through the weights, stays below 0.1 LSB; 2 LSB in all. float: relative 2^-24 of the
// terms of the output sums, which cancel: the velocity branch's terms reach ~ (counts per
// period) * (weights ~ 1e-3 Nm per count), 130 counts here: ~1e-6 Nm with the states' rounding.
constexpr double kQ16Extra = 2.0 * Q16::kLsb;
constexpr double kFloatExtra = 2e-6;

void expect_within_theory(const SimRun& run, const Q31Theory& theory, double jm, double bm,
                          std::size_t from, const char* what) {
  double worst_ratio = 0.0;
  for (std::size_t m = from; m < run.time.size(); ++m) {
    const double bound = theory.bound(run.net_torque, m, jm, bm);
    const double expected = run.d_filtered[m];
    ASSERT_NEAR(run.est_double[m], expected, bound) << what << " double, t = " << run.time[m];
    ASSERT_NEAR(run.est_float[m], expected, bound + kFloatExtra)
        << what << " float, t = " << run.time[m];
    ASSERT_NEAR(run.est_q16[m], expected, bound + kQ16Extra) << what << " Q16, t = " << run.time[m];
    worst_ratio = std::fmax(worst_ratio, std::fabs(run.est_double[m] - expected) / bound);
  }
  // The bound is not vacuous: the error uses a fair part of it somewhere.
  EXPECT_GT(worst_ratio, 0.02) << what;
}

TEST(Dob, TheoryOfTheVelocityBranchErrorForQ31) {
  // Independent check of the derivation's numbers: sum_j E_j = -(T/fc)^2 / 4 (Euler-Maclaurin,
  // q(0) = 0, q'(0) = 3 / fc^2), and the quantisation bound is a fraction of a mNm.
  const Q31Theory theory(3e-3, 33.3e-7, 1.14e-5);
  double sum = 0.0;
  for (double e : theory.trapezoid_error) sum += e;
  EXPECT_NEAR(sum, -(1.0 / 3.0) * (1.0 / 3.0) / 4.0, 2e-3);  // next term: T^4 q'''(0) / 720
  EXPECT_GT(theory.quantisation_bound, 1e-4);
  EXPECT_LT(theory.quantisation_bound, 1e-3);
}

// The trapezoid term is real and has the predicted sign and size: a sustained net torque F with
// no disturbance reads as tau_e = -sum_j E_j F = +(T/fc)^2/4 F (2.8 % at fc = 3 T, 11 % at
// fc = 1.5 T), i.e. the observer behaves as if Jm^ were that much lower than the plant's
// (the safe side, PAPER.md). Checked against the signed prediction, where the error allowed is
// quantisation and the 2 % model slack only, well below the predicted value itself.
TEST(Dob, SustainedAccelerationReadsAsTheTrapezoidTerm) {
  for (double fc : {3e-3, 1.5e-3}) {
    Scenario sc;
    sc.config.filter_time_constant_s = fc;
    sc.drive = [](double, double, double) { return 0.05; };
    sc.periods = 40;  // reaches 600 rad/s
    const SimRun run = simulate(sc);
    const Q31Theory theory(fc, sc.plant_jm, sc.plant_bm);
    for (std::size_t m = static_cast<std::size_t>(10 * fc / kPeriod); m < run.time.size(); ++m) {
      double predicted = 0.0, magnitude = 0.0;
      for (std::size_t j = 0; j < theory.trapezoid_error.size() && j <= m; ++j) {
        predicted -= theory.trapezoid_error[j] * run.net_torque[m - j];
        magnitude += std::fabs(theory.trapezoid_error[j] * run.net_torque[m - j]);
      }
      const double slack = 0.02 * magnitude + theory.quantisation_bound +
                           sc.plant_bm * 0.05 / sc.plant_jm * kPeriod / 2 * 1.5;
      ASSERT_NEAR(run.est_double[m], predicted, slack) << "fc " << fc << " t " << run.time[m];
      ASSERT_GT(predicted, 1.5 * slack);  // the effect stands out of the noise
      const double ratio = (kPeriod / fc) * (kPeriod / fc) / 4;
      ASSERT_NEAR(predicted, ratio * run.net_torque[m], 0.15 * ratio * 0.05);
    }
  }
}

TEST(Dob, NominalPlantWithoutDisturbanceGivesAnEstimateNearZero) {
  Scenario sc;
  sc.drive = [](double t, double, double) { return 0.004 * std::sin(2 * kPiRef * 5 * t); };
  sc.periods = 1000;
  const SimRun run = simulate(sc);
  const Q31Theory theory(sc.config.filter_time_constant_s, sc.plant_jm, sc.plant_bm);
  expect_within_theory(run, theory, sc.plant_jm, sc.plant_bm, 0, "no disturbance");
  double worst = 0.0;
  for (double e : run.est_double) worst = std::fmax(worst, std::fabs(e));
  // Near zero: the (T/fc)^2/4 = 2.8 % of the net torque (here <= 4 mNm) plus quantisation.
  EXPECT_LT(worst, 0.05 * 0.004 + theory.quantisation_bound);
}

TEST(Dob, ConstantDisturbanceIsEstimatedAtSteadyState) {
  Scenario sc;
  const double d = 0.02;
  sc.disturbance = [d](double) { return d; };
  sc.q_of_disturbance = [d](double t) { return d * test::q31_step(t, 3e-3); };
  sc.drive = speed_drive(50.0);
  sc.periods = 2000;
  const SimRun run = simulate(sc);
  const Q31Theory theory(3e-3, sc.plant_jm, sc.plant_bm);
  expect_within_theory(run, theory, sc.plant_jm, sc.plant_bm, 0, "constant");
  // Steady state (the speed loop settled after 1 s): the estimate is d within quantisation.
  for (std::size_t m = 1000; m < run.time.size(); ++m) {
    const double bound = theory.bound(run.net_torque, m, sc.plant_jm, sc.plant_bm);
    ASSERT_LT(bound, 1.5 * theory.quantisation_bound);  // the net torque is tiny by then
    ASSERT_NEAR(run.est_double[m], d, bound);
    ASSERT_NEAR(run.est_q16[m], d, bound + kQ16Extra);
    ASSERT_NEAR(run.est_float[m], d, bound + kFloatExtra);
  }
}

TEST(Dob, StepDisturbanceSettlesWithinTwoPercentInTenTimeConstants) {
  Scenario sc;
  const double d = 0.1, t0 = 0.3, fc = 3e-3;
  sc.disturbance = [=](double t) { return t >= t0 - 1e-12 ? d : 0.0; };
  sc.q_of_disturbance = [=](double t) { return d * test::q31_step(t - t0, fc); };
  sc.drive = speed_drive(50.0);
  sc.periods = 600;
  const SimRun run = simulate(sc);
  const Q31Theory theory(fc, sc.plant_jm, sc.plant_bm);
  expect_within_theory(run, theory, sc.plant_jm, sc.plant_bm, 0, "step");
  // Q31's own step response is within 0.4 % after 10 fc (e^-10 |1 + 10 - 100| = 0.40 %); the
  // rest of the 2 % is the velocity-branch error while the motor decelerates, and quantisation.
  for (std::size_t m = 0; m < run.time.size(); ++m) {
    if (run.time[m] < t0 + 10 * fc - 1e-9) continue;
    ASSERT_NEAR(run.est_double[m], d, 0.02 * d) << "t = " << run.time[m];
    ASSERT_NEAR(run.est_float[m], d, 0.02 * d) << "t = " << run.time[m];
    ASSERT_NEAR(run.est_q16[m], d, 0.02 * d) << "t = " << run.time[m];
  }
}

// A sinusoidal disturbance is tracked with the gain Q(jw) predicts (continuous d: the sampled
// estimate is the continuous Q[d] at the samples, up to the errors above).
void check_sinusoid(double hz) {
  Scenario sc;
  const double amp = 0.03, fc = 3e-3, w = 2 * kPiRef * hz;
  const std::complex<double> q = test::binomial_q_at(3, 1, fc, w);
  sc.disturbance = [=](double t) { return amp * std::sin(w * t); };
  // Steady state of Q applied to amp sin(wt): amp Im(Q(jw) e^jwt); the start transient decays
  // as e^-t/fc and is skipped (t > 0.1 s: e^-33).
  sc.q_of_disturbance = [=](double t) {
    return amp * std::imag(q * std::exp(std::complex<double>(0.0, w * t)));
  };
  sc.drive = speed_drive(50.0);
  const int per_cycle = static_cast<int>(std::lround(1.0 / (hz * kPeriod)));
  const int cycles = hz < 5 ? 2 : 20;
  const int skip = 200;
  sc.periods = skip + per_cycle * cycles;
  const SimRun run = simulate(sc);
  const Q31Theory theory(fc, sc.plant_jm, sc.plant_bm);
  expect_within_theory(run, theory, sc.plant_jm, sc.plant_bm, 100, "sinusoid");
  // The complex gain by correlation over whole cycles, against Q(jw): the error of the gain is
  // at most 2 max|error| / amp over the window.
  std::complex<double> acc = 0.0;
  double worst_bound = 0.0;
  for (std::size_t m = static_cast<std::size_t>(skip); m < run.time.size(); ++m) {
    acc += run.est_double[m] * std::exp(std::complex<double>(0.0, -w * run.time[m]));
    worst_bound = std::fmax(worst_bound, theory.bound(run.net_torque, m, sc.plant_jm, sc.plant_bm));
  }
  // est ~ amp Im(G e^jwt) = amp (G e^jwt - conj) / 2j: correlation with e^-jwt gives amp G / 2j.
  const std::complex<double> gain =
      acc * std::complex<double>(0.0, 2.0) / (amp * static_cast<double>(per_cycle * cycles));
  EXPECT_NEAR(std::abs(gain - q), 0.0, 2.0 * worst_bound / amp)
      << hz << " Hz: |Q| " << std::abs(q) << " measured " << std::abs(gain);
}

TEST(Dob, SinusoidalDisturbanceAtOneHertzIsTrackedWithTheGainOfQ) {
  check_sinusoid(1.0);
}
TEST(Dob, SinusoidalDisturbanceAtFiftyHertzIsTrackedWithTheGainOfQ) {
  check_sinusoid(50.0);
}

TEST(Dob, CompensatedMotorWithDisturbanceFollowsTheNominalMotor) {
  // tau_m = u + tau_e with d = a step of 0.05 Nm plus a 2 Hz ripple, against the same open-loop
  // u on the motor without disturbance and without observer.
  const double fc = 3e-3, d_step = 0.05, t0 = 0.2;
  auto u = [](double t, double, double) { return 0.004 * std::sin(2 * kPiRef * 3 * t) + 0.001; };
  auto d = [=](double t) {
    return (t >= t0 - 1e-12 ? d_step : 0.0) + 0.01 * std::sin(2 * kPiRef * 2 * t);
  };
  Scenario compensated;
  compensated.disturbance = d;
  compensated.drive = u;
  compensated.compensate = true;
  compensated.periods = 1500;
  Scenario nominal;
  nominal.drive = u;
  nominal.periods = 1500;
  Scenario uncompensated = compensated;
  uncompensated.compensate = false;
  const SimRun with = simulate(compensated);
  const SimRun without_d = simulate(nominal);
  const SimRun without_dob = simulate(uncompensated);
  // Prediction: the residual r = d - tau_e drives Jm dw' + bm dw = -r, so with R(t) = int_0^t r,
  // |dw| <= (|R(t)| + (1 - e^-bm t / Jm) max|R|) / Jm <= 2 max|R| / Jm. The parts of R:
  // - the step through 1 - Q: int (1 - s(t)) dt peaks at fc * int_0^1.618 e^-x (1 + x - x^2) dx
  //   (the zero of the integrand) and tends to 0 (1 - Q31 has a double zero at s = 0);
  double peak_area = 0.0, area = 0.0;
  for (double x = 0.0; x < 30.0; x += 1e-4) {
    const double xm = x + 0.5e-4;
    area += 1e-4 * std::exp(-xm) * (1 + xm - xm * xm);
    peak_area = std::fmax(peak_area, area);
  }
  EXPECT_NEAR(area, 0.0, 1e-6);
  const double r_step = d_step * fc * peak_area;
  // - the ripple through 1 - Q, integrated: |1 - Q(jw)| amp / w;
  const double wr = 2 * kPiRef * 2;
  const double r_ripple = std::abs(1.0 - test::binomial_q_at(3, 1, fc, wr)) * 0.01 / wr;
  // - the trapezoid term sum_j E_j F: integrates to sum_j E_j Jm (w(t - jT) - w(0)), at most
  //   sum|E| Jm max|w|; the quantisation term telescopes to at most sum_j |g_j| T (1 count).
  const Q31Theory theory(fc, compensated.plant_jm, compensated.plant_bm);
  double max_speed = 0.0;
  for (double v : with.velocity) max_speed = std::fmax(max_speed, std::fabs(v));
  const double r_errors =
      theory.sum_abs_trapezoid * compensated.plant_jm * max_speed + theory.sum_abs_g * kPeriod;
  const double jm = compensated.plant_jm;
  const double step_peak = 2.0 * r_step / jm, ripple = 2.0 * r_ripple / jm,
               errors = 2.0 * r_errors / jm;
  double worst = 0.0, worst_late = 0.0, worst_without = 0.0;
  for (std::size_t m = 0; m < with.time.size(); ++m) {
    const double dev = std::fabs(with.velocity[m] - without_d.velocity[m]);
    worst = std::fmax(worst, dev);
    if (with.time[m] > t0 + 0.2) worst_late = std::fmax(worst_late, dev);
    worst_without =
        std::fmax(worst_without, std::fabs(without_dob.velocity[m] - without_d.velocity[m]));
  }
  EXPECT_LT(worst, step_peak + ripple + errors);
  // After the step's transient only the ripple and the errors remain (the step's R is back to
  // e^-60 of its peak; its memory through bm is bm / Jm * 10 fc = 10 % of it at most).
  EXPECT_LT(worst_late, ripple + errors + 0.1 * step_peak);
  // And the test discriminates: without the observer the disturbance drives the motor away.
  EXPECT_GT(worst_without, 20.0 * (step_peak + ripple + errors));
}

TEST(Dob, LargeAbsoluteMotorAngleDoesNotDegradeTheFloatObserver) {
  // The same motion from 0 rad and from 1e5 rad (float's ulp there: 0.0078 rad = 20 counts). The
  // observer sees increments only, so the estimates differ by the quantisation phase alone:
  // at most twice the quantisation bound, plus float rounding of both.
  Scenario at_zero;
  at_zero.drive = [](double t, double, double) { return 0.004 * std::sin(2 * kPiRef * 5 * t); };
  at_zero.disturbance = [](double) { return 0.002; };
  at_zero.periods = 1000;
  Scenario far = at_zero;
  far.initial_angle = 1e5 + 0.37 * kRadPerCount;  // a different quantisation phase too
  const SimRun a = simulate(at_zero);
  const SimRun b = simulate(far);
  const Q31Theory theory(3e-3, at_zero.plant_jm, at_zero.plant_bm);
  for (std::size_t m = 0; m < a.time.size(); ++m) {
    ASSERT_NEAR(a.est_float[m], b.est_float[m], 2.0 * theory.quantisation_bound + 2 * kFloatExtra)
        << "t = " << a.time[m];
  }
}

TEST(Dob, EstimateIsClampedAndFlaggedAtTheLimit) {
  DobConfig config;
  config.estimate_limit_nm = 0.05;
  DisturbanceObserver<double> dob;
  dob.configure(config, signals());
  dob.reset(0.0);
  // A motor held still (zero increments) against 0.2 Nm: the estimate wants 0.2, gets 0.05.
  double e = 0.0;
  for (int k = 0; k < 100; ++k) e = dob.update(0.2, 0);
  EXPECT_EQ(e, 0.05);
  EXPECT_TRUE(dob.saturated());
  for (int k = 0; k < 100; ++k) e = dob.update(-0.2, 0);
  EXPECT_EQ(e, -0.05);
  EXPECT_TRUE(dob.saturated());
  for (int k = 0; k < 100; ++k) e = dob.update(0.01, 0);
  EXPECT_NEAR(e, 0.01, 1e-12);
  EXPECT_FALSE(dob.saturated());
}

TEST(Dob, ResetStartsAtTheHeldTorque) {
  // At rest holding tau: tau_m = d, so the estimate must start (and stay) at tau.
  for (double held : {-0.1, 0.0, 0.07}) {
    DisturbanceObserver<double> dd;
    DisturbanceObserver<Q16> dq;
    dd.configure(DobConfig{}, signals());
    dq.configure(DobConfig{}, signals());
    dd.reset(held);
    dq.reset(Q16::from_double(held));
    EXPECT_NEAR(dd.estimate(), held, 1e-12);
    for (int k = 0; k < 50; ++k) {
      ASSERT_NEAR(dd.update(held, 0), held, 1e-12);
      ASSERT_NEAR(dq.update(Q16::from_double(held), 0).to_double(), held, kQ16Extra + Q16::kLsb);
    }
  }
}

}  // namespace
}  // namespace tjc::control
