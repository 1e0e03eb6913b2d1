// How closely the fast plant follows the ground truth (classic RK4 with many substeps), how its
// error scales with the step (the scheme's order), and its stability where friction is stiff.
//
// Measured on the development machine (RelWithDebInfo), joint torque deviations:
//   paper excitation, in motion, 10 s, vs RK4 100 substeps:       4.0e-6 Nm (bound 1e-4)
//   same from standstill (start-up kick), 1 s, vs RK4 1000:        1.8e-5 Nm (bound 1e-4)
//   hard reversals (1.5 rad at 1 Hz), 2 s, vs RK4 100:             3.8e-6 Nm (bound 1e-4)
//   ripple + disturbance step, 3 s, vs RK4 400:                    1.6e-5 Nm (bound 1e-4)
//   holding still (sticking, dithered), 3 s, vs RK4 100:           5.1e-6 Nm (bound 5e-5)
// The brief's requirement is < 1e-3 Nm; the bounds keep >= 3x margin over the measurements.

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "plant_test_support.hpp"
#include "sim_hal/flexible_joint_plant.hpp"

namespace tjc::sim {
namespace {

using test::max_joint_torque_deviation;
using test::PaperExcitation;
using test::run;
using test::sci;

constexpr double kPeriod = 1e-3;

double max_link_angle_deviation(const std::vector<PlantState>& a,
                                const std::vector<PlantState>& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    worst = std::fmax(worst, std::fabs(a[k].link_angle_rad - b[k].link_angle_rad));
  }
  return worst;
}

int velocity_reversals(const std::vector<PlantState>& s, std::size_t from) {
  int count = 0;
  for (std::size_t k = from + 1; k < s.size(); ++k) {
    if (s[k].motor_velocity_rad_s * s[k - 1].motor_velocity_rad_s < 0.0) ++count;
  }
  return count;
}

// The paper's experiment: q_r = 0.5 sin(2 pi 0.5 t), friction on, ten motor reversals in 10 s.
TEST(PlantAccuracy, FastFollowsRk4OnThePaperExcitation) {
  const PlantParams p;
  const PaperExcitation excitation;
  FlexibleJointPlant fast(p, kPeriod);
  Rk4ReferencePlant reference(p, kPeriod, 100);
  fast.set_state(excitation.start_in_motion(p));
  reference.set_state(excitation.start_in_motion(p));
  const std::vector<PlantState> a = run(fast, excitation, 10000);
  const std::vector<PlantState> b = run(reference, excitation, 10000);
  ASSERT_GE(velocity_reversals(b, 0), 10);  // the excitation did pass through the friction band
  const double torque_deviation = max_joint_torque_deviation(p, a, b);
  RecordProperty("max_joint_torque_deviation_nm", sci(torque_deviation));
  EXPECT_LT(torque_deviation, 1e-4);
  EXPECT_LT(max_link_angle_deviation(a, b), 1e-6);
  // Most periods take the cheap coarse path; that is where the speed comes from.
  const auto& stats = fast.statistics();
  EXPECT_GT(stats.coarse_periods, 9 * stats.substep_periods);
}

// From standstill the first period kicks the motor out of the friction band within microseconds:
// the hardest case for any fixed-step scheme (friction flips sign inside one substep).
TEST(PlantAccuracy, FastFollowsRk4FromStandstill) {
  const PlantParams p;
  const PaperExcitation excitation;
  FlexibleJointPlant fast(p, kPeriod);
  Rk4ReferencePlant reference(p, kPeriod, 1000);
  const std::vector<PlantState> a = run(fast, excitation, 1000);
  const std::vector<PlantState> b = run(reference, excitation, 1000);
  const double deviation = max_joint_torque_deviation(p, a, b);
  RecordProperty("max_joint_torque_deviation_nm", sci(deviation));
  EXPECT_LT(deviation, 1e-4);
}

// Reversals at ~6000 rad/s^2 on the motor: the friction band is crossed within one substep, which
// the fast plant handles by refining that substep.
TEST(PlantAccuracy, FastFollowsRk4ThroughHardReversals) {
  const PlantParams p;
  PaperExcitation excitation;
  excitation.amplitude_rad = 1.5;
  excitation.frequency_hz = 1.0;
  FlexibleJointPlant fast(p, kPeriod);
  Rk4ReferencePlant reference(p, kPeriod, 100);
  fast.set_state(excitation.start_in_motion(p));
  reference.set_state(excitation.start_in_motion(p));
  const std::vector<PlantState> a = run(fast, excitation, 2000);
  const std::vector<PlantState> b = run(reference, excitation, 2000);
  const double deviation = max_joint_torque_deviation(p, a, b);
  RecordProperty("max_joint_torque_deviation_nm", sci(deviation));
  EXPECT_LT(deviation, 1e-4);
  EXPECT_GT(fast.statistics().refined_substeps, 0);
}

// Ripple (which forces the substep path) and a step landing inside a substep. The reference needs
// 400 substeps here: sampling the step at its stage times costs RK4 an O(h) error (5e-5 Nm at 100
// substeps), while the fast plant applies the step's exact average over the substep.
TEST(PlantAccuracy, FastFollowsRk4WithRippleAndDisturbanceStep) {
  PlantParams p;
  p.disturbance.ripple_amplitude_nm = 2e-3;
  p.disturbance.ripple_per_motor_rev = 6.0;
  p.disturbance.step_nm = 0.01;
  p.disturbance.step_time_s = 1.2345;
  const PaperExcitation excitation;
  FlexibleJointPlant fast(p, kPeriod);
  Rk4ReferencePlant reference(p, kPeriod, 400);
  fast.set_state(excitation.start_in_motion(p));
  reference.set_state(excitation.start_in_motion(p));
  const std::vector<PlantState> a = run(fast, excitation, 3000);
  const std::vector<PlantState> b = run(reference, excitation, 3000);
  const double deviation = max_joint_torque_deviation(p, a, b);
  RecordProperty("max_joint_torque_deviation_nm", sci(deviation));
  EXPECT_LT(deviation, 1e-4);
  EXPECT_EQ(fast.statistics().coarse_periods, 0);
}

// Holding a position with a small dither: the motor creeps back and forth through v = 0, where the
// friction slope is 3.6e4 1/s. The fast plant is accurate with 10 substeps and stays stable with
// ONE substep per period (h * slope = 36); RK4 at 5 substeps (h * slope = 7, beyond its stability
// limit of 2.78) overshoots.
template <typename Plant>
std::vector<PlantState> hold_with_dither(Plant& plant, int steps) {
  const PlantParams& p = plant.params();
  const double q_hold = 0.3;
  const double gravity = p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * std::sin(q_hold);
  plant.set_state({p.gear_ratio * q_hold, 0.0, q_hold, 0.0});
  std::vector<PlantState> states;
  for (int k = 0; k < steps; ++k) {
    const PlantState& s = plant.state();
    const double dither = 0.003 * std::sin(2.0 * std::numbers::pi * 2.0 * plant.time_s());
    plant.step(0.01 * (p.gear_ratio * q_hold - s.motor_angle_rad) - 7e-4 * s.motor_velocity_rad_s +
               gravity / p.gear_ratio + dither);
    states.push_back(plant.state());
  }
  return states;
}

double max_abs_motor_velocity(const std::vector<PlantState>& s, std::size_t from) {
  double worst = 0.0;
  for (std::size_t k = from; k < s.size(); ++k) {
    worst = std::fmax(worst, std::fabs(s[k].motor_velocity_rad_s));
  }
  return worst;
}

TEST(PlantAccuracy, StableAndAccurateWhileSticking) {
  const PlantParams p;
  Rk4ReferencePlant reference(p, kPeriod, 100);
  const std::vector<PlantState> truth = hold_with_dither(reference, 3000);
  const double creep = max_abs_motor_velocity(truth, 1000);
  ASSERT_LT(creep, 0.1);  // it does stick: creeping within the tanh band

  FlexibleJointPlant fast(p, kPeriod);
  const std::vector<PlantState> a = hold_with_dither(fast, 3000);
  const double deviation = max_joint_torque_deviation(p, a, truth);
  RecordProperty("max_joint_torque_deviation_nm", sci(deviation));
  EXPECT_LT(deviation, 5e-5);

  FlexibleJointPlant single(p, kPeriod, 1);
  const std::vector<PlantState> b = hold_with_dither(single, 3000);
  EXPECT_EQ(velocity_reversals(b, 1000), velocity_reversals(truth, 1000));
  EXPECT_LT(max_abs_motor_velocity(b, 1000), 1.1 * creep);
  EXPECT_LT(max_joint_torque_deviation(p, b, truth), 1e-3);

  Rk4ReferencePlant coarse_rk4(p, kPeriod, 5);
  const std::vector<PlantState> c = hold_with_dither(coarse_rk4, 3000);
  EXPECT_GT(max_abs_motor_velocity(c, 1000), 2.0 * creep);
}

// --------------------------------------------------------------------------- convergence order

// Substep path (ripple on forces it): a ramp that keeps the motor at ~30 rad/s with the ripple at
// 180 rad/s and gravity nonlinear. ARS(2,2,2) is second order: halving h divides the error by 4.
template <typename Plant>
PlantState ramp_with_ripple(Plant& plant) {
  const PlantParams& p = plant.params();
  plant.set_state({50.0, 30.0, 0.5, 0.3});
  for (int k = 0; k < 2000; ++k) {
    const PlantState& s = plant.state();
    const double q_ref = 0.5 + 0.3 * plant.time_s();
    const double gravity = p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * std::sin(q_ref);
    plant.step(0.01 * (p.gear_ratio * q_ref - s.motor_angle_rad) +
               7e-4 * (30.0 - s.motor_velocity_rad_s) + gravity / p.gear_ratio);
  }
  return plant.state();
}

TEST(PlantAccuracy, SubstepPathIsSecondOrder) {
  PlantParams p;
  p.disturbance.ripple_amplitude_nm = 2e-3;
  p.disturbance.ripple_per_motor_rev = 6.0;
  Rk4ReferencePlant reference(p, kPeriod, 1000);
  const double truth = joint_torque_nm(p, ramp_with_ripple(reference));
  double previous = 0.0;
  for (const int substeps : {4, 8, 16, 32}) {
    FlexibleJointPlant fast(p, kPeriod, substeps);
    const double error = std::fabs(joint_torque_nm(p, ramp_with_ripple(fast)) - truth);
    if (previous > 0.0) {
      const double ratio = previous / error;  // measured 4.06, 4.03, 4.01
      EXPECT_GT(ratio, 3.5) << substeps;
      EXPECT_LT(ratio, 4.5) << substeps;
    }
    previous = error;
    EXPECT_EQ(fast.statistics().coarse_periods, 0);
  }
}

// Coarse path: the link spinning over the top (gravity fully nonlinear), the motor at 1500-2400
// rad/s, so every period is one Lawson-RK4 step of the whole period: fourth order in the period.
template <typename Plant>
PlantState spin(Plant& plant) {
  plant.set_state({0.0, 2000.0, 0.0, 20.0});
  const auto steps = static_cast<int>(std::lround(1.0 / plant.control_period_s()));
  for (int k = 0; k < steps; ++k) plant.step(0.067);
  return plant.state();
}

TEST(PlantAccuracy, CoarsePathIsFourthOrder) {
  const PlantParams p;
  Rk4ReferencePlant reference(p, kPeriod, 400);
  const double truth = joint_torque_nm(p, spin(reference));
  double previous = 0.0;
  for (const double period : {8e-3, 4e-3, 2e-3, 1e-3}) {
    FlexibleJointPlant fast(p, period);
    const double error = std::fabs(joint_torque_nm(p, spin(fast)) - truth);
    if (previous > 0.0) {
      const double ratio = previous / error;  // measured 15.99, 15.99, 15.98
      EXPECT_GT(ratio, 14.0) << period;
      EXPECT_LT(ratio, 18.0) << period;
    }
    previous = error;
    EXPECT_EQ(fast.statistics().substep_periods, 0);
  }
  EXPECT_LT(previous, 1e-7);  // 4.0e-8 Nm at 1 ms
}

// The ground truth itself converges at RK4's order.
TEST(PlantAccuracy, ReferenceIsFourthOrder) {
  const PlantParams p;
  Rk4ReferencePlant truth_plant(p, kPeriod, 400);
  const double truth = joint_torque_nm(p, spin(truth_plant));
  Rk4ReferencePlant one(p, kPeriod, 1);
  Rk4ReferencePlant two(p, kPeriod, 2);
  const double e1 = std::fabs(joint_torque_nm(p, spin(one)) - truth);
  const double e2 = std::fabs(joint_torque_nm(p, spin(two)) - truth);
  EXPECT_GT(e1 / e2, 12.0);  // measured 17.2
  EXPECT_LT(e1 / e2, 20.0);
}

}  // namespace
}  // namespace tjc::sim
