// The fast integrator.
//
// Split the right-hand side of Eq. 1-3 as x' = A x + b tau_m + N_I(x) + N_E(x, t),
// x = [th, th', q, q']:
// - A holds everything linear: spring, joint damping, bm, viscous friction, and gravity linearised
//   at q = 0 (only to shrink the remainder; the full sin(q) stays in the model).
// - N_I = -tau_Coulomb+Stribeck(th') / Jm on the th' row: the stiff part. Near th' = 0 its slope is
//   (coulomb + stribeck) / v_smooth / Jm = 3.6e4 1/s with the defaults, h * slope = 3.6 at 0.1 ms:
//   outside every explicit method's stability region, so it is treated implicitly.
// - N_E = [0, -rho_m(t, th) / Jm, 0, -(m g lc / Jl) (sin q - q)]: smooth, treated explicitly.
//
// Linear part: E(s) = exp(A s) and the ZOH input response are computed once, exactly (Eigen's
// matrix exponential), so springs and dampers cost 4x4 products and add no error.
//
// Nonlinear part: Lawson transform (x(t) = E(t - t_n) y(t) + ZOH response, y' = E(-(t - t_n)) N)
// and on y the IMEX Runge-Kutta scheme ARS(2,2,2) of Ascher, Ruuth & Spiteri (1997): second order,
// its implicit half is SDIRK2 (L-stable and stiffly accurate). Mapped back to x, stage i is
//   X_i = E(c_i h) x_n + G(c_i h) u + h sum_j [aE_ij E((c_i - c_j) h) N_E(X_j) + aI_ij E(..) N_I(X_j)]
// and because N_I lives on th' alone and its diagonal term carries E(0) = I, each implicit stage
// reduces to ONE scalar equation w + (h gamma / Jm) tau_F(w) = known, solved by safeguarded Newton
// (FastFriction::solve_implicit). Why this and not a cheaper linearly implicit scheme: when the
// motor is kicked out of standstill, friction switches sign within a fraction of a substep; a
// W-method/Rosenbrock scheme freezes the slope at the start and misses most of that impulse
// (first-order error, 1.5e-3 Nm on the joint torque), a stiffly accurate implicit stage does not.
//
// Cost per substep: 4x4 products for two stages, two sin() for gravity (and two for ripple when
// on), and the two scalar friction solves, which are closed form when the motor is clear of
// standstill (|th'| > ~3 rad/s) and 1-4 Newton iterations near it. No libm calls.

#include "sim_hal/flexible_joint_plant.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

#include <unsupported/Eigen/MatrixFunctions>

#include "sim_hal/fast_math.hpp"

namespace tjc::sim {

namespace {

constexpr int kTh = 0;  // state indices
constexpr int kW = 1;
constexpr int kQ = 2;
constexpr int kR = 3;

// ARS(2,2,2): gamma = 1 - 1/sqrt(2) (L-stable SDIRK2), delta = 1 - 1/(2 gamma).
//   implicit  c = [0, gamma, 1]   A_I = [[0,0,0], [0,gamma,0], [0,1-gamma,gamma]]
//   explicit                      A_E = [[0,0,0], [gamma,0,0], [delta,1-delta,0]]
// Both are stiffly accurate: x_{n+1} is the last stage.
constexpr double kGamma = 0.29289321881345247560;
constexpr double kDelta = -0.70710678118654752440;

struct Continuous {
  Eigen::Matrix4d a;
  Eigen::Vector4d b;
};

Continuous linear_part(const PlantParams& p, bool locked) {
  const double n = p.gear_ratio;
  const double jm = p.motor_inertia_kg_m2;
  const double jl = p.link_inertia_kg_m2;
  const double ks = p.joint_stiffness_nm_per_rad;
  const double kd = p.joint_damping_nm_s_per_rad;
  const double mglc = p.link_mass_kg * p.gravity_m_s2 * p.link_com_m;
  Continuous c{Eigen::Matrix4d::Zero(), Eigen::Vector4d::Zero()};
  c.a(kTh, kW) = 1.0;
  c.a(kW, kTh) = -ks / (n * n * jm);
  c.a(kW, kW) =
      -(p.motor_damping_nm_s_per_rad + p.friction.viscous_nm_s_per_rad + kd / (n * n)) / jm;
  c.a(kW, kQ) = ks / (n * jm);
  c.a(kW, kR) = kd / (n * jm);
  c.b(kW) = 1.0 / jm;
  if (!locked) {
    c.a(kQ, kR) = 1.0;
    c.a(kR, kTh) = ks / (n * jl);
    c.a(kR, kW) = kd / (n * jl);
    c.a(kR, kQ) = -(ks + mglc) / jl;
    c.a(kR, kR) = -kd / jl;
  }
  return c;
}

// exp(A s) and the ZOH input response over s, from the augmented matrix [[A, b], [0, 0]] s.
void exact_flow(const Continuous& c, double s, bool locked, Eigen::Matrix4d& transition,
                Eigen::Vector4d& input) {
  Eigen::Matrix<double, 5, 5> m = Eigen::Matrix<double, 5, 5>::Zero();
  m.topLeftCorner<4, 4>() = c.a * s;
  m.topRightCorner<4, 1>() = c.b * s;
  const Eigen::Matrix<double, 5, 5> phi = m.exp();
  transition = phi.topLeftCorner<4, 4>();
  input = phi.topRightCorner<4, 1>();
  if (locked) {
    // q and q' are constants: make that exact rather than exp()'s 1 +- eps.
    transition.row(kQ) = Eigen::RowVector4d::Unit(kQ);
    transition.row(kR) = Eigen::RowVector4d::Unit(kR);
    input(kQ) = 0.0;
    input(kR) = 0.0;
  }
}

}  // namespace

FlexibleJointPlant::Discretisation FlexibleJointPlant::discretise(const PlantParams& p,
                                                                  double substep_s, bool locked) {
  const Continuous c = linear_part(p, locked);
  const double h = substep_s;
  Discretisation d;
  exact_flow(c, kGamma * h, locked, d.transition_stage, d.input_stage);
  exact_flow(c, h, locked, d.transition, d.input);
  Eigen::Matrix4d transition_rest;
  Eigen::Vector4d unused;
  exact_flow(c, (1.0 - kGamma) * h, locked, transition_rest, unused);
  d.stage_w = h * kGamma * d.transition_stage.col(kW);
  d.stage_r = h * kGamma * d.transition_stage.col(kR);
  d.end_w1 = h * kDelta * d.transition.col(kW);
  d.end_r1 = h * kDelta * d.transition.col(kR);
  d.end_w2 = h * transition_rest.col(kW);
  d.end_r2 = h * transition_rest.col(kR);
  d.gravity_remainder_gain =
      locked ? 0.0 : -p.link_mass_kg * p.gravity_m_s2 * p.link_com_m / p.link_inertia_kg_m2;
  return d;
}

FlexibleJointPlant::FlexibleJointPlant(const PlantParams& params, double control_period_s,
                                       int substeps)
    : PlantBase(params, control_period_s, substeps),
      free_(discretise(params, substep_s_, false)),
      locked_(discretise(params, substep_s_, true)),
      friction_(params.friction),
      inv_motor_inertia_(1.0 / params.motor_inertia_kg_m2),
      implicit_beta_(substep_s_ * kGamma / params.motor_inertia_kg_m2) {}

void FlexibleJointPlant::step(double motor_torque_nm) {
  const Discretisation& d = params_.link_locked ? locked_ : free_;
  const DisturbanceParams& dist = params_.disturbance;
  const double h = substep_s_;
  const double t0 = time_s();
  const double inv_gamma_h = 1.0 / (kGamma * h);
  const bool ripple_on = dist.ripple_amplitude_nm != 0.0;

  // Explicit motor-side acceleration from rho_m (the step part is added per substep).
  const auto ripple_accel = [&](double th) {
    return ripple_on ? -dist.ripple_amplitude_nm * inv_motor_inertia_ *
                           fast_math::sin(dist.ripple_per_motor_rev * th + dist.ripple_phase_rad)
                     : 0.0;
  };
  const auto link_remainder = [&](double q) {
    return d.gravity_remainder_gain * (fast_math::sin(q) - q);
  };

  Eigen::Vector4d x(state_.motor_angle_rad, state_.motor_velocity_rad_s, state_.link_angle_rad,
                    state_.link_velocity_rad_s);
  const Eigen::Vector4d forced_stage = d.input_stage * motor_torque_nm;
  const Eigen::Vector4d forced = d.input * motor_torque_nm;

  for (int i = 0; i < substeps_; ++i) {
    const double t = t0 + i * h;
    // The step enters as its exact average over the substep, so its impulse is right even when
    // step_time falls inside one (sampling it at stage times would be off by up to h * step).
    const double on_fraction = std::clamp((t + h - dist.step_time_s) / h, 0.0, 1.0);
    const double step_accel = -dist.step_nm * on_fraction * inv_motor_inertia_;

    // Stage 1 = x_n: explicit terms only (the implicit column 1 is zero).
    const double e1w = step_accel + ripple_accel(x[kTh]);
    const double e1r = link_remainder(x[kQ]);

    // Stage 2 at t_n + gamma h: everything known except the implicit friction on th'.
    Eigen::Vector4d x2 = d.transition_stage * x + forced_stage + d.stage_w * e1w + d.stage_r * e1r;
    const double w2_explicit = x2[kW];
    x2[kW] = friction_.solve_implicit(w2_explicit, implicit_beta_);
    const double i2w = (x2[kW] - w2_explicit) * inv_gamma_h;  // = -tau_F(w2) / Jm
    const double e2w = step_accel + ripple_accel(x2[kTh]);
    const double e2r = link_remainder(x2[kQ]);

    // Stage 3 at t_n + h is x_{n+1} (stiffly accurate).
    x = d.transition * x + forced + d.end_w1 * e1w + d.end_r1 * e1r +
        d.end_w2 * ((1.0 - kDelta) * e2w + (1.0 - kGamma) * i2w) + d.end_r2 * ((1.0 - kDelta) * e2r);
    x[kW] = friction_.solve_implicit(x[kW], implicit_beta_);
  }
  state_ = {x[kTh], x[kW], x[kQ], x[kR]};
  ++step_count_;
  apply_lock();
}

}  // namespace tjc::sim
