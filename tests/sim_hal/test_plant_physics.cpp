// Physics of the plant model, checked on both integrators: energy, static deflection, the locked
// link, the disturbance's sign and timing, and parameter validation.

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "plant_test_support.hpp"
#include "sim_hal/flexible_joint_plant.hpp"

namespace tjc::sim {
namespace {

using test::energy_j;
using test::lossless_params;

constexpr double kPeriod = 1e-3;

double gravity_torque_nm(const PlantParams& p, double q) {
  return p.link_mass_kg * p.gravity_m_s2 * p.link_com_m * std::sin(q);
}

// With every loss off and no input, mechanical energy is conserved. The free link swings through
// +-1 rad (gravity strongly nonlinear) with the spring mode excited too. Neither scheme is
// symplectic, so energy drifts by the integrator's own error: measured relative drift over 10 s
// 1.1e-10 for the fast plant (fourth-order coarse steps while the motor turns, second-order
// substeps around the reversals) and 3e-14 for RK4 with 100 substeps. Bounds: ~10x margin.
template <typename Plant>
double relative_energy_drift(int substeps) {
  const PlantParams p = lossless_params();
  Plant plant(p, kPeriod, substeps);
  plant.set_state({p.gear_ratio * 1.02, 0.0, 1.0, 0.0});
  const double e0 = energy_j(p, plant.state());
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    plant.step(0.0);
    worst = std::fmax(worst, std::fabs(energy_j(p, plant.state()) - e0));
  }
  return worst / e0;
}

TEST(PlantPhysics, EnergyConservedWithoutLosses) {
  const double fast = relative_energy_drift<FlexibleJointPlant>(10);
  const double reference = relative_energy_drift<Rk4ReferencePlant>(100);
  RecordProperty("fast_relative_energy_drift", test::sci(fast));
  RecordProperty("rk4_relative_energy_drift", test::sci(reference));
  EXPECT_LT(fast, 1e-9);
  EXPECT_LT(reference, 5e-13);
  // The drift is the integrator's, not the model's: it shrinks with the substep.
  EXPECT_LT(relative_energy_drift<FlexibleJointPlant>(40), fast);
}

// Locked link, no losses: the motor side is a linear oscillator, which the fast plant integrates
// exactly (its linear part is an exact discretisation), so energy holds to rounding.
TEST(PlantPhysics, LockedLinkEnergyExactInFastPlant) {
  PlantParams p = lossless_params();
  p.link_locked = true;
  p.locked_angle_rad = 0.4;
  FlexibleJointPlant plant(p, kPeriod);
  plant.set_state({p.gear_ratio * 0.4 + 3.0, 0.0, 0.0, 0.0});  // q is overridden by the lock
  EXPECT_EQ(plant.state().link_angle_rad, 0.4);
  const double e0 = energy_j(p, plant.state());
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    plant.step(0.0);
    worst = std::fmax(worst, std::fabs(energy_j(p, plant.state()) - e0));
  }
  EXPECT_LT(worst / e0, 1e-11);  // measured 2e-12 over 10 s
}

// A constant motor torque holds the link at q0 where n tau_m = m g lc sin(q0). Started undeflected,
// the joint swings and settles (bm, kd, viscous damping; Coulomb off, since its creep near
// standstill takes minutes); then the deflection th/n - q must equal m g lc sin(q) / ks.
template <typename Plant>
void expect_static_deflection(int substeps, double seconds) {
  PlantParams p;
  p.friction.coulomb_nm = 0.0;
  p.friction.stribeck_nm = 0.0;
  const double q0 = 0.7;
  const double hold_nm = gravity_torque_nm(p, q0) / p.gear_ratio;
  Plant plant(p, kPeriod, substeps);
  plant.set_state({p.gear_ratio * q0, 0.0, q0, 0.0});
  const int steps = static_cast<int>(seconds / kPeriod);
  for (int k = 0; k < steps; ++k) plant.step(hold_nm);
  const PlantState& s = plant.state();
  const double deflection = s.motor_angle_rad / p.gear_ratio - s.link_angle_rad;
  EXPECT_NEAR(s.link_angle_rad, q0, 1e-9);
  EXPECT_NEAR(deflection, gravity_torque_nm(p, s.link_angle_rad) / p.joint_stiffness_nm_per_rad,
              1e-12);
  EXPECT_NEAR(plant.joint_torque_nm(), p.gear_ratio * hold_nm, 1e-9);
  EXPECT_NEAR(s.link_velocity_rad_s, 0.0, 1e-9);
}

TEST(PlantPhysics, StaticDeflectionUnderGravityFast) {
  expect_static_deflection<FlexibleJointPlant>(10, 60.0);
}
TEST(PlantPhysics, StaticDeflectionUnderGravityReference) {
  expect_static_deflection<Rk4ReferencePlant>(10, 60.0);
}

// Locked link, losses on, friction off: the motor side is the damped oscillator
//   Jm th'' + c th' + (ks/n^2) th = u + (ks/n) q_lock,   c = bm + viscous + kd/n^2,
// whose closed-form response the plant must reproduce.
TEST(PlantPhysics, LockedLinkMotorSideMatchesClosedForm) {
  PlantParams p;
  p.friction.coulomb_nm = 0.0;
  p.friction.stribeck_nm = 0.0;
  const double n = p.gear_ratio;
  const double q_lock = -0.3;
  const double u = 0.02;
  FlexibleJointPlant fast(p, kPeriod);
  Rk4ReferencePlant reference(p, kPeriod, 100);
  fast.set_link_locked(true, q_lock);
  reference.set_link_locked(true, q_lock);
  const PlantState start{n * q_lock, 0.0, q_lock, 0.0};
  fast.set_state(start);
  reference.set_state(start);

  const double jm = p.motor_inertia_kg_m2;
  const double c = p.motor_damping_nm_s_per_rad + p.friction.viscous_nm_s_per_rad +
                   p.joint_damping_nm_s_per_rad / (n * n);
  const double k = p.joint_stiffness_nm_per_rad / (n * n);
  const double th_eq = (u + p.joint_stiffness_nm_per_rad / n * q_lock) / k;
  const double sigma = c / (2.0 * jm);
  const double wd = std::sqrt(k / jm - sigma * sigma);  // underdamped with these values
  const double a = n * q_lock - th_eq;                  // th(0) - th_eq, th'(0) = 0
  double worst_fast = 0.0;
  double worst_reference = 0.0;
  for (int step = 1; step <= 500; ++step) {
    fast.step(u);
    reference.step(u);
    const double t = step * kPeriod;
    const double th =
        th_eq + a * std::exp(-sigma * t) * (std::cos(wd * t) + sigma / wd * std::sin(wd * t));
    worst_fast = std::fmax(worst_fast, std::fabs(fast.state().motor_angle_rad - th));
    worst_reference = std::fmax(worst_reference, std::fabs(reference.state().motor_angle_rad - th));
    ASSERT_EQ(fast.state().link_angle_rad, q_lock);
    ASSERT_EQ(fast.state().link_velocity_rad_s, 0.0);
  }
  EXPECT_LT(worst_fast, 1e-10);  // exact discretisation: rounding only
  EXPECT_LT(worst_reference, 1e-8);
  // Settled against the spring: joint torque = n u.
  for (int step = 0; step < 2000; ++step) fast.step(u);
  EXPECT_NEAR(fast.joint_torque_nm(), n * u, 1e-9);
}

TEST(PlantPhysics, LockFromParamsStartsRelaxedAndUnlockReleases) {
  PlantParams p;
  p.link_locked = true;
  p.locked_angle_rad = 0.5;
  FlexibleJointPlant plant(p, kPeriod);
  EXPECT_EQ(plant.state().link_angle_rad, 0.5);
  EXPECT_EQ(plant.state().motor_angle_rad, p.gear_ratio * 0.5);
  EXPECT_EQ(plant.joint_torque_nm(), 0.0);
  // Held at 0.5 rad with no torque: gravity does nothing while locked...
  for (int k = 0; k < 100; ++k) plant.step(0.0);
  EXPECT_EQ(plant.state().link_angle_rad, 0.5);
  // ...and pulls the link down once released.
  plant.set_link_locked(false, 0.0);
  EXPECT_FALSE(plant.params().link_locked);
  for (int k = 0; k < 100; ++k) plant.step(0.0);
  EXPECT_LT(plant.state().link_angle_rad, 0.49);
  EXPECT_LT(plant.state().link_velocity_rad_s, 0.0);
}

// rho_m enters Eq. 2 like a load: a positive step decelerates the motor, and at rest against the
// locked link the joint torque settles at n (u - rho).
TEST(PlantPhysics, DisturbanceStepLoadsTheMotorAtItsTime) {
  PlantParams p;
  p.friction.coulomb_nm = 0.0;
  p.friction.stribeck_nm = 0.0;
  p.link_locked = true;
  DisturbanceParams d;
  d.step_nm = 0.01;
  d.step_time_s = 1.00005;  // inside a substep on purpose
  const double u = 0.004;
  for (const bool use_fast : {true, false}) {
    FlexibleJointPlant fast(p, kPeriod);
    Rk4ReferencePlant reference(p, kPeriod, 100);
    const auto run = [&](auto& plant) {
      plant.set_disturbance(d);
      for (int k = 0; k < 1000; ++k) plant.step(u);
      EXPECT_EQ(plant.disturbance_torque_nm(), 0.0);
      EXPECT_NEAR(plant.joint_torque_nm(), p.gear_ratio * u, 1e-6);  // settled before the step
      const double w_before = plant.state().motor_velocity_rad_s;
      plant.step(u);  // the period containing the step
      EXPECT_EQ(plant.disturbance_torque_nm(), d.step_nm);
      EXPECT_LT(plant.state().motor_velocity_rad_s, w_before - 1.0);  // decelerated hard
      for (int k = 0; k < 1500; ++k) plant.step(u);
      EXPECT_NEAR(plant.joint_torque_nm(), p.gear_ratio * (u - d.step_nm), 1e-6);
    };
    use_fast ? run(fast) : run(reference);
  }
}

TEST(PlantPhysics, DisturbanceRippleValueAndSign) {
  PlantParams p;
  p.friction.coulomb_nm = 0.0;
  p.friction.stribeck_nm = 0.0;
  p.link_locked = true;
  DisturbanceParams d;
  d.ripple_amplitude_nm = 5e-3;
  d.ripple_per_motor_rev = 3.0;
  d.ripple_phase_rad = 0.4;
  FlexibleJointPlant plant(p, kPeriod);
  plant.set_disturbance(d);
  plant.set_state({1.234, 0.0, 0.0, 0.0});
  EXPECT_NEAR(plant.disturbance_torque_nm(), 5e-3 * std::sin(3.0 * 1.234 + 0.4), 1e-18);

  // Settled at rest: ks (th/n - q) / n = u - A sin(k th + phase). Solve it by Newton and compare.
  const double u = 0.03;
  for (int k = 0; k < 3000; ++k) plant.step(u);
  const double n = p.gear_ratio;
  const double ks = p.joint_stiffness_nm_per_rad;
  double th = plant.state().motor_angle_rad;
  for (int i = 0; i < 50; ++i) {
    const double g = ks * th / (n * n) - u + d.ripple_amplitude_nm * std::sin(3.0 * th + 0.4);
    const double dg = ks / (n * n) + 3.0 * d.ripple_amplitude_nm * std::cos(3.0 * th + 0.4);
    th -= g / dg;
  }
  EXPECT_NEAR(plant.state().motor_angle_rad, th, 1e-9);
  // Where it settled the ripple is a sizeable load, so the opposite sign, n (u + rho), would be
  // off by 2 n |rho| > 0.2 Nm.
  EXPECT_GT(std::fabs(plant.disturbance_torque_nm()), 1e-3);
  EXPECT_NEAR(plant.joint_torque_nm(), n * (u - plant.disturbance_torque_nm()), 1e-9);
}

TEST(PlantPhysics, FrictionReadoutOpposesMotion) {
  PlantParams p;
  FlexibleJointPlant plant(p, kPeriod);
  for (int k = 0; k < 50; ++k) plant.step(0.05);
  ASSERT_GT(plant.state().motor_velocity_rad_s, 1.0);
  EXPECT_NEAR(
      plant.friction_torque_nm(),
      p.friction.coulomb_nm + p.friction.viscous_nm_s_per_rad * plant.state().motor_velocity_rad_s,
      1e-12);
}

TEST(PlantPhysics, TimeCountsWholePeriods) {
  FlexibleJointPlant plant(PlantParams{}, 1e-3);
  for (int k = 0; k < 12345; ++k) plant.step(0.0);
  EXPECT_EQ(plant.time_s(), 12345 * 1e-3);
}

// ----------------------------------------------------------------------------- validation

bool has_error(const ParamErrors& errors, const std::string& field) {
  for (const ParamError& e : errors) {
    if (e.field == field) return !e.allowed.empty();
  }
  return false;
}

TEST(PlantValidation, DefaultsAreValid) {
  EXPECT_TRUE(validate(PlantParams{}).empty());
}

TEST(PlantValidation, EachBadFieldIsNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* field;
    void (*set)(PlantParams&, double);
    double bad;
  };
  const Case cases[] = {
      {"motor_inertia_kg_m2", [](PlantParams& p, double v) { p.motor_inertia_kg_m2 = v; }, 0.0},
      {"motor_damping_nm_s_per_rad",
       [](PlantParams& p, double v) { p.motor_damping_nm_s_per_rad = v; }, -1e-6},
      {"link_mass_kg", [](PlantParams& p, double v) { p.link_mass_kg = v; }, -3.6},
      {"link_com_m", [](PlantParams& p, double v) { p.link_com_m = v; }, nan},
      {"link_inertia_kg_m2", [](PlantParams& p, double v) { p.link_inertia_kg_m2 = v; }, 0.0},
      {"joint_stiffness_nm_per_rad",
       [](PlantParams& p, double v) { p.joint_stiffness_nm_per_rad = v; }, -52.0},
      {"joint_damping_nm_s_per_rad",
       [](PlantParams& p, double v) { p.joint_damping_nm_s_per_rad = v; }, inf},
      {"gear_ratio", [](PlantParams& p, double v) { p.gear_ratio = v; }, 0.0},
      {"gravity_m_s2", [](PlantParams& p, double v) { p.gravity_m_s2 = v; }, nan},
      {"friction.coulomb_nm", [](PlantParams& p, double v) { p.friction.coulomb_nm = v; }, -1e-3},
      {"friction.viscous_nm_s_per_rad",
       [](PlantParams& p, double v) { p.friction.viscous_nm_s_per_rad = v; }, nan},
      {"friction.stribeck_nm", [](PlantParams& p, double v) { p.friction.stribeck_nm = v; }, -1.0},
      {"friction.stribeck_velocity_rad_s",
       [](PlantParams& p, double v) { p.friction.stribeck_velocity_rad_s = v; }, 0.0},
      {"friction.smoothing_velocity_rad_s",
       [](PlantParams& p, double v) { p.friction.smoothing_velocity_rad_s = v; }, 0.0},
      {"disturbance.step_nm", [](PlantParams& p, double v) { p.disturbance.step_nm = v; }, inf},
      {"disturbance.step_time_s", [](PlantParams& p, double v) { p.disturbance.step_time_s = v; },
       nan},
      {"disturbance.ripple_amplitude_nm",
       [](PlantParams& p, double v) { p.disturbance.ripple_amplitude_nm = v; }, nan},
      {"disturbance.ripple_per_motor_rev",
       [](PlantParams& p, double v) { p.disturbance.ripple_per_motor_rev = v; }, -inf},
      {"disturbance.ripple_phase_rad",
       [](PlantParams& p, double v) { p.disturbance.ripple_phase_rad = v; }, nan},
      {"locked_angle_rad", [](PlantParams& p, double v) { p.locked_angle_rad = v; }, inf},
  };
  for (const Case& c : cases) {
    PlantParams p;
    c.set(p, c.bad);
    const ParamErrors errors = validate(p);
    ASSERT_EQ(errors.size(), 1U) << c.field;
    EXPECT_EQ(errors[0].field, c.field);
    EXPECT_FALSE(errors[0].allowed.empty());
    if (!std::isnan(c.bad)) {
      EXPECT_EQ(errors[0].value, c.bad) << c.field;
    }
  }
}

TEST(PlantValidation, ReportsEveryError) {
  PlantParams p;
  p.gear_ratio = -100.0;
  p.friction.smoothing_velocity_rad_s = -0.05;
  p.motor_inertia_kg_m2 = std::numeric_limits<double>::quiet_NaN();
  const ParamErrors errors = validate(p);
  EXPECT_EQ(errors.size(), 3U);
  EXPECT_TRUE(has_error(errors, "gear_ratio"));
  EXPECT_TRUE(has_error(errors, "friction.smoothing_velocity_rad_s"));
  EXPECT_TRUE(has_error(errors, "motor_inertia_kg_m2"));
  // Zero losses are valid (the lossless tests rely on it).
  EXPECT_TRUE(validate(test::lossless_params()).empty());
}

}  // namespace
}  // namespace tjc::sim
