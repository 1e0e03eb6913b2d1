#pragma once
// The simulated flexible joint: PAPER.md Eq. 1-3 with the true sin(q), motor-side friction, a
// motor-side disturbance and an optional locked link (contact).
//
//   link :  tau   = Jl q'' + m g lc sin(q)                        (1)
//   motor:  tau_m = Jm th'' + bm th' + tau / n + rho_m + tau_F     (2)
//   joint:  tau   = ks (th / n - q) + kd (th' / n - q')            (3)
//
// th is the motor angle (motor side, rad), q the link angle (rad, 0 = hanging down), tau the joint
// torque the torque sensor measures, tau_m the motor torque the drive applies.
//
// Two integrators share one interface:
// - FlexibleJointPlant: the fast one for SIL (exact discretisation of the linear part, Lawson-ROS2
//   for the nonlinear rest; see flexible_joint_plant.cpp for the scheme and why it is stable).
// - Rk4ReferencePlant: plain classic RK4 with libm, the ground truth for tests.

#include <cstdint>

#include <Eigen/Core>

#include "sim_hal/friction_model.hpp"
#include "sim_hal/param_error.hpp"

namespace tjc::sim {

// rho_m(t, th) = (t >= step_time ? step : 0) + ripple_amplitude * sin(ripple_per_motor_rev * th + phase)
// Positive rho_m loads the motor like friction does (it is subtracted from tau_m in Eq. 2).
struct DisturbanceParams {
  double step_nm = 0.0;
  double step_time_s = 0.0;
  double ripple_amplitude_nm = 0.0;
  double ripple_per_motor_rev = 0.0;  // ripple periods per motor revolution (e.g. cogging)
  double ripple_phase_rad = 0.0;
};

// Defaults: PAPER.md Table 1, gear ratio 100.
struct PlantParams {
  double motor_inertia_kg_m2 = 33.3e-7;
  double motor_damping_nm_s_per_rad = 1.14e-5;
  double link_mass_kg = 3.6;
  double link_com_m = 0.325;
  double link_inertia_kg_m2 = 0.2219;
  double joint_stiffness_nm_per_rad = 52.846;
  double joint_damping_nm_s_per_rad = 1.312;
  double gear_ratio = 100.0;
  double gravity_m_s2 = 9.81;
  FrictionParams friction;
  DisturbanceParams disturbance;
  bool link_locked = false;  // contact: q held at locked_angle_rad, q' = 0; the motor still moves
  double locked_angle_rad = 0.0;
};

// Empty when the parameters describe a plant the integrators can run; otherwise one entry per bad
// field ("friction.coulomb_nm", ...), with the value and the allowed range.
ParamErrors validate(const PlantParams& params);
ParamErrors validate(const DisturbanceParams& params);  // fields named "disturbance.*"

struct PlantState {
  double motor_angle_rad = 0.0;       // th
  double motor_velocity_rad_s = 0.0;  // th'
  double link_angle_rad = 0.0;        // q
  double link_velocity_rad_s = 0.0;   // q'
};

// Eq. 3 at a state.
double joint_torque_nm(const PlantParams& params, const PlantState& state);
// rho_m at a time and motor angle (libm; for logging and the reference plant).
double disturbance_torque_nm(const DisturbanceParams& params, double time_s, double motor_angle_rad);

namespace detail {

// What both integrators share: parameters, state, time and the read-outs. Not polymorphic on
// purpose (no vtable in a loop that runs millions of times); the two plants just look alike.
class PlantBase {
 public:
  // Simulated time: whole control periods since construction, without accumulated rounding.
  double time_s() const { return static_cast<double>(step_count_) * control_period_s_; }
  double control_period_s() const { return control_period_s_; }
  int substeps() const { return substeps_; }

  const PlantState& state() const { return state_; }
  // With the link locked, the link part of the state is overridden by the lock (q = locked angle,
  // q' = 0).
  void set_state(const PlantState& state);

  double joint_torque_nm() const { return sim::joint_torque_nm(params_, state_); }
  double friction_torque_nm() const;     // tau_F at the current motor velocity
  double disturbance_torque_nm() const;  // rho_m at the current time and motor angle

  // Locking holds the link at angle_rad with zero velocity from now on; unlocking releases it from
  // where it is at rest (angle_rad is then ignored).
  void set_link_locked(bool locked, double angle_rad);
  // Precondition: validate(disturbance) is empty.
  void set_disturbance(const DisturbanceParams& disturbance);

  const PlantParams& params() const { return params_; }

 protected:
  PlantBase(const PlantParams& params, double control_period_s, int substeps);
  ~PlantBase() = default;
  PlantBase(const PlantBase&) = default;
  PlantBase& operator=(const PlantBase&) = default;

  void apply_lock();  // enforce q = locked angle, q' = 0 when locked

  PlantParams params_;
  double control_period_s_;
  int substeps_;
  double substep_s_;
  std::int64_t step_count_ = 0;
  PlantState state_;
};

}  // namespace detail

// The fast plant for SIL. One step() costs about 100 ns with the default 10 substeps (see
// bench/bench_plant.cpp); it follows Rk4ReferencePlant with 100 substeps to a joint torque
// deviation of ~1e-5 Nm on the paper's excitation (tests/sim_hal/test_plant_accuracy.cpp).
//
// Preconditions (asserted in debug builds): validate(params) is empty, control_period_s > 0 and
// finite, substeps >= 1. Initial state: at rest, no deflection, q = 0 (or the locked angle).
class FlexibleJointPlant : public detail::PlantBase {
 public:
  FlexibleJointPlant(const PlantParams& params, double control_period_s, int substeps = 10);

  // Advances one control period with motor_torque_nm held constant (zero-order hold).
  void step(double motor_torque_nm);

 private:
  // Exact discretisation of the linear part for the stage times of one substep h, for one link
  // mode. State order x = [th, th', q, q']; E(s) = exp(A s), G(s) = int_0^s exp(A r) dr b.
  struct Discretisation {
    Eigen::Matrix4d transition_stage;  // E(gamma h)
    Eigen::Vector4d input_stage;       // G(gamma h): response to 1 Nm of tau_m
    Eigen::Matrix4d transition;        // E(h)
    Eigen::Vector4d input;             // G(h)
    // Columns that multiply the sparse nonlinear terms, pre-scaled by the IMEX weights and h.
    Eigen::Vector4d stage_w, stage_r;  // h gamma E(gamma h)(:, th'), (:, q')
    Eigen::Vector4d end_w1, end_r1;    // h delta E(h)(:, th'), (:, q')
    Eigen::Vector4d end_w2, end_r2;    // h E((1 - gamma) h)(:, th'), (:, q')
    double gravity_remainder_gain = 0;  // -(m g lc / Jl): multiplies sin(q) - q; 0 when locked
  };

  static Discretisation discretise(const PlantParams& params, double substep_s, bool locked);

  Discretisation free_;
  Discretisation locked_;
  FastFriction friction_;
  double inv_motor_inertia_;
  double implicit_beta_;  // h gamma / Jm: the implicit friction weight on th'
};

// Ground truth: classic RK4 on Eq. 1-3 with substeps fixed steps per control period, libm
// functions, nothing precomputed. Same preconditions and interface as FlexibleJointPlant.
// Note: near th' = 0 the smoothed friction has a slope of (coulomb + stribeck) / v_smooth / Jm,
// 3.6e4 1/s with the defaults; RK4 is stable only for h * slope < 2.78, so use >= 13 substeps per
// 1 ms when the motor can stand still (tests use 100).
class Rk4ReferencePlant : public detail::PlantBase {
 public:
  Rk4ReferencePlant(const PlantParams& params, double control_period_s, int substeps = 10);

  void step(double motor_torque_nm);

 private:
  // Time derivative of [th, th', q, q'].
  Eigen::Vector4d derivative(const Eigen::Vector4d& x, double time_s, double motor_torque_nm) const;
};

}  // namespace tjc::sim
