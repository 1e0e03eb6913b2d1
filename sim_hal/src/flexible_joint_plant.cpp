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
// The linear part is integrated exactly: E(s) = exp(A s) and the ZOH input response G(s) are
// computed once at construction (Eigen's matrix exponential), so springs and dampers add no error.
// The nonlinear part goes through a Lawson transform (x(t) = E(t - t_n) y(t) + G(t - t_n) u, so
// y' = E(-(t - t_n)) N) and one of three paths per control period T:
//
// 1. Coarse: when the motor turns faster than ~4 rad/s throughout the period (checked afterwards
//    at every stage, with a margin that covers what th' can do between stages), friction is exactly
//    the constant +-coulomb (tanh has rounded to 1, Stribeck is below 1e-17): it joins tau_m as a
//    constant input and is integrated exactly. What remains, gravity's sin(q) - q, is smooth and
//    non-stiff: one classic RK4 step on y over the whole period (Lawson-RK4, fourth order). This is
//    where the motor spends most of any motion, at about 1/10 of the cost of path 2.
// 2. Substeps: `substeps` steps of the IMEX Runge-Kutta scheme ARS(2,2,2) of Ascher, Ruuth &
//    Spiteri (1997): second order; its implicit half is SDIRK2 (L-stable, stiffly accurate), its
//    explicit half a two-stage RK. Mapped back to x, stage i is
//      X_i = E(c_i h) x_n + G(c_i h) u + h sum_j [aE_ij E((c_i-c_j) h) N_E(X_j) + aI_ij E(..)
//      N_I(X_j)]
//    N_I lives on th' alone and its diagonal term carries E(0) = I, so each implicit stage is ONE
//    scalar equation w + (h gamma / Jm) tau_F(w) = known, solved by safeguarded Newton
//    (FastFriction::solve_implicit). A linearly implicit (Rosenbrock/W) scheme was tried first: it
//    freezes the friction slope at the start of the substep and, when the motor is kicked out of
//    standstill, misses most of the sign change of friction inside it (first order, 1.5e-3 Nm on
//    the joint torque); a stiffly accurate implicit stage does not.
// 3. Refinement: a substep in which th' sweeps through the friction band faster than the band is
//    wide (a hard reversal: friction flips sign within a fraction of the substep) is redone as
//    kRefinement finer substeps. That turns the crossing's first-order error into a small one.
//
// No libm calls in any of them (fast_math), no allocation, no virtual calls.

#include "sim_hal/flexible_joint_plant.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstddef>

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

// Coarse path: |th'| must exceed the friction's constant-velocity by this margin at every stage
// and at the minimum of the parabola through th'(0), th'(T/2), th'(T). What th' does beyond that
// parabola is a cubic remainder, ~|d4 th/dt4| T^3 / 1000: far below 0.1 rad/s at T = 1 ms for any
// torque the drive can produce, so 1 rad/s is ample.
constexpr double kCoarseMarginRad_s = 1.0;
// Refinement: redo a substep when th' sweeps more than kRefineBandWidths widths of a friction
// band within it, the bands being |th'| < kBandExtent widths of v_smooth (tanh) and of v_s
// (Stribeck). Beyond kBandExtent widths each shape is within exp(-4) of its limit and smooth.
constexpr double kRefineBandWidths = 1.0;
constexpr double kBandExtent = 4.0;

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

struct Flow {
  Eigen::Matrix4d transition;
  Eigen::Vector4d input;
};

// exp(A s) and the ZOH input response over s, from the augmented matrix [[A, b], [0, 0]] s.
Flow exact_flow(const Continuous& c, double s, bool locked) {
  Eigen::Matrix<double, 5, 5> m = Eigen::Matrix<double, 5, 5>::Zero();
  m.topLeftCorner<4, 4>() = c.a * s;
  m.topRightCorner<4, 1>() = c.b * s;
  const Eigen::Matrix<double, 5, 5> phi = m.exp();
  Flow f{phi.topLeftCorner<4, 4>(), phi.topRightCorner<4, 1>()};
  if (locked) {
    // q and q' are constants: make that exact rather than exp()'s 1 +- eps.
    f.transition.row(kQ) = Eigen::RowVector4d::Unit(kQ);
    f.transition.row(kR) = Eigen::RowVector4d::Unit(kR);
    f.input(kQ) = 0.0;
    f.input(kR) = 0.0;
  }
  return f;
}

// int_0^s exp(A r) dr, from the augmented matrix [[A, I], [0, 0]] s.
Eigen::Matrix4d flow_integral(const Continuous& c, double s, bool locked) {
  Eigen::Matrix<double, 8, 8> m = Eigen::Matrix<double, 8, 8>::Zero();
  m.topLeftCorner<4, 4>() = c.a * s;
  m.topRightCorner<4, 4>() = Eigen::Matrix4d::Identity() * s;
  Eigen::Matrix4d integral = m.exp().topRightCorner<4, 4>();
  if (locked) {
    integral.row(kQ).setZero();  // nothing drives q or q' while locked
    integral.row(kR).setZero();
  }
  return integral;
}

std::array<double, 16> rows(const Eigen::Matrix4d& m) {
  std::array<double, 16> a{};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) a[static_cast<std::size_t>(4 * i + j)] = m(i, j);
  }
  return a;
}

std::array<double, 4> column(const Eigen::Vector4d& v) {
  return {v[0], v[1], v[2], v[3]};
}

// One row of a 4x4 product, summed pairwise (a shorter dependency chain than left to right).
inline double dot4(const std::array<double, 16>& m, std::size_t row, double a, double b, double c,
                   double d) {
  return (m[4 * row] * a + m[4 * row + 1] * b) + (m[4 * row + 2] * c + m[4 * row + 3] * d);
}

}  // namespace

FlexibleJointPlant::ImexLevel FlexibleJointPlant::discretise_imex(const PlantParams& p, double h,
                                                                  bool locked) {
  const Continuous c = linear_part(p, locked);
  const Flow stage = exact_flow(c, kGamma * h, locked);
  const Flow full = exact_flow(c, h, locked);
  const Flow rest = exact_flow(c, (1.0 - kGamma) * h, locked);
  ImexLevel d;
  d.h = h;
  d.beta = h * kGamma / p.motor_inertia_kg_m2;
  d.inv_gamma_h = 1.0 / (kGamma * h);
  d.inv_h = 1.0 / h;
  d.transition_stage = rows(stage.transition);
  d.input_stage = column(stage.input);
  d.transition = rows(full.transition);
  d.input = column(full.input);
  // Explicit weights in exponential (ETD) form: E-weighted quadratures replaced by the exact
  // integrals F(s) = int_0^s E wherever the order conditions leave the choice. Same order (2),
  // but constant forcing is now integrated exactly, so a static equilibrium is an exact fixed
  // point of the step (plain Lawson weights shifted it by ~4e-9 rad).
  const Eigen::Matrix4d stage_integral = flow_integral(c, kGamma * h, locked);
  const Eigen::Matrix4d end_first =
      flow_integral(c, h, locked) - h * (1.0 - kDelta) * rest.transition;
  d.stage_w = column(stage_integral.col(kW));
  d.stage_r = column(stage_integral.col(kR));
  d.end_w1 = column(end_first.col(kW));
  d.end_r1 = column(end_first.col(kR));
  d.end_w2 = column(h * rest.transition.col(kW));
  d.end_r2 = column(h * rest.transition.col(kR));
  return d;
}

FlexibleJointPlant::CoarseLevel FlexibleJointPlant::discretise_coarse(const PlantParams& p,
                                                                      double period_s,
                                                                      bool locked) {
  const Continuous c = linear_part(p, locked);
  const Flow half = exact_flow(c, 0.5 * period_s, locked);
  const Flow full = exact_flow(c, period_s, locked);
  CoarseLevel d;
  d.half_transition = rows(half.transition);
  d.half_input = column(half.input);
  d.transition = rows(full.transition);
  d.input = column(full.input);
  d.half_r = column(0.5 * period_s * half.transition.col(kR));
  d.full_r = column(period_s * full.transition.col(kR));
  return d;
}

FlexibleJointPlant::FlexibleJointPlant(const PlantParams& params, double control_period_s,
                                       int substeps)
    : PlantBase(params, control_period_s, substeps),
      friction_(params.friction),
      inv_motor_inertia_(1.0 / params.motor_inertia_kg_m2),
      gravity_remainder_gain_(-params.link_mass_kg * params.gravity_m_s2 * params.link_com_m /
                              params.link_inertia_kg_m2),
      coarse_min_speed_(friction_.constant_velocity_rad_s() + kCoarseMarginRad_s),
      tanh_band_rad_s_(kBandExtent * params.friction.smoothing_velocity_rad_s),
      stribeck_band_rad_s_(params.friction.stribeck_nm > 0.0
                               ? kBandExtent * params.friction.stribeck_velocity_rad_s
                               : 0.0),
      gravity_remainder_(gravity_remainder_gain_) {
  for (const bool locked : {false, true}) {
    Mode& m = locked ? locked_ : free_;
    m.normal = discretise_imex(params, substep_s_, locked);
    m.fine = discretise_imex(params, substep_s_ / kRefinement, locked);
    m.coarse = discretise_coarse(params, control_period_s_, locked);
  }
}

bool FlexibleJointPlant::try_coarse_step(const Mode& mode, double motor_torque_nm) {
  const CoarseLevel& c = mode.coarse;
  const DisturbanceParams& dist = params_.disturbance;
  const double th = state_.motor_angle_rad;
  const double w = state_.motor_velocity_rad_s;
  const double q = state_.link_angle_rad;
  const double r = state_.link_velocity_rad_s;
  if (!(std::fabs(w) >= coarse_min_speed_)) return false;
  // The disturbance step must be on or off for the whole period to be a constant input.
  const double t0 = time_s();
  const bool step_on = t0 >= dist.step_time_s;
  if (step_on != (t0 + control_period_s_ >= dist.step_time_s)) return false;

  // Friction (the constant +-coulomb) and the step join tau_m as one constant input.
  const double sign = w > 0.0 ? 1.0 : -1.0;
  const double input_nm =
      motor_torque_nm - sign * friction_.coulomb_nm() - (step_on ? dist.step_nm : 0.0);
  const bool locked = params_.link_locked;
  const auto remainder = [&](double angle) {
    return locked ? 0.0 : gravity_remainder_(angle) + external_link_accel_;
  };

  // Lawson-RK4 in x; only the q' row carries a nonlinear term (N = [0, 0, 0, n_r(q)]):
  //   X2 = lh + T/2 E(T/2) N1,  X3 = lh + T/2 N2,  X4 = lf + T E(T/2) N3,
  //   x+ = lf + T/6 (E(T) N1 + 2 E(T/2) (N2 + N3) + N4),  lh, lf = the linear flows over T/2, T.
  const double lh_w = dot4(c.half_transition, 1, th, w, q, r) + c.half_input[1] * input_nm;
  const double lh_q = dot4(c.half_transition, 2, th, w, q, r) + c.half_input[2] * input_nm;
  const double n1 = remainder(q);
  const double x2_w = lh_w + c.half_r[1] * n1;
  const double n2 = remainder(lh_q + c.half_r[2] * n1);
  const double x3_w = lh_w;
  const double n3 = remainder(lh_q);
  const double lf[4] = {dot4(c.transition, 0, th, w, q, r) + c.input[0] * input_nm,
                        dot4(c.transition, 1, th, w, q, r) + c.input[1] * input_nm,
                        dot4(c.transition, 2, th, w, q, r) + c.input[2] * input_nm,
                        dot4(c.transition, 3, th, w, q, r) + c.input[3] * input_nm};
  const double x4_w = lf[1] + 2.0 * c.half_r[1] * n3;
  const double n4 = remainder(lf[2] + 2.0 * c.half_r[2] * n3);
  const double n23 = (2.0 / 3.0) * (n2 + n3);
  const auto end = [&](std::size_t k) {
    return lf[k] + (c.full_r[k] * (n1 / 6.0) + c.half_r[k] * n23);
  };
  Vec4 x{end(0), end(1), end(2), end(3) + control_period_s_ / 6.0 * n4};

  // Valid only if the motor stayed clear of the friction band throughout: at every stage, and at
  // the vertex of the parabola through the speeds at 0, T/2 and T if it lies inside the period.
  const auto clear = [&](double v) { return sign * v >= coarse_min_speed_; };
  if (!(clear(x2_w) && clear(x3_w) && clear(x4_w) && clear(x.w))) return false;
  const double v0 = sign * w;
  const double v_half = sign * x3_w;
  const double v1 = sign * x.w;
  const double a = 2.0 * (v0 + v1 - 2.0 * v_half);  // speed(s) = v0 + b s + a s^2, s = t / T
  const double b = 4.0 * v_half - 3.0 * v0 - v1;
  if (a > 0.0 && b < 0.0 && -b < 2.0 * a && v0 - b * b / (4.0 * a) < coarse_min_speed_) {
    return false;
  }
  if (locked) {
    x.q = params_.locked_angle_rad;
    x.r = 0.0;
  }
  state_ = {x.th, x.w, x.q, x.r};
  return true;
}

// Inlined into the substep loops: as calls they cost a third of the substep in spills and latency.
template <bool kRipple, bool kLocked>
[[gnu::always_inline]] inline FlexibleJointPlant::Vec4 FlexibleJointPlant::imex_substep(
    const ImexLevel& d, const Vec4& x, double t, double motor_torque_nm, double& stage_w) {
  const DisturbanceParams& dist = params_.disturbance;
  const double h = d.h;
  const auto ripple_accel = [&](double th) {
    if constexpr (kRipple) {
      return -dist.ripple_amplitude_nm * inv_motor_inertia_ *
             fast_math::sin(dist.ripple_per_motor_rev * th + dist.ripple_phase_rad);
    } else {
      static_cast<void>(th);
      return 0.0;
    }
  };
  const auto link_remainder = [&](double q) {
    if constexpr (kLocked) {
      static_cast<void>(q);
      return 0.0;
    } else {
      return gravity_remainder_(q) + external_link_accel_;
    }
  };
  const double beta = d.beta;

  // The step enters as its exact average over the substep, so its impulse is right even when
  // step_time falls inside one (sampling it at stage times would be off by up to h * step).
  const double step_accel = -dist.step_nm * inv_motor_inertia_ *
                            std::clamp((t + h - dist.step_time_s) * d.inv_h, 0.0, 1.0);

  // Named scalars and rows written out: everything stays in registers, and the sums are ordered so
  // the late-arriving nonlinear terms come last (off the critical path). Loops over arrays here
  // made GCC vectorise across rows through the stack, at twice the cost.
  const auto& e1 = d.transition_stage;
  const auto& e2 = d.transition;
  const auto& g1 = d.input_stage;
  const auto& g2 = d.input;
  const double u = motor_torque_nm;
  // Linear parts of stages 2 and 3 (they depend on x_n only).
  const double l2th = dot4(e1, 0, x.th, x.w, x.q, x.r) + g1[0] * u;
  const double l2w = dot4(e1, 1, x.th, x.w, x.q, x.r) + g1[1] * u;
  const double l2q = dot4(e1, 2, x.th, x.w, x.q, x.r) + g1[2] * u;
  const double l3th = dot4(e2, 0, x.th, x.w, x.q, x.r) + g2[0] * u;
  const double l3w = dot4(e2, 1, x.th, x.w, x.q, x.r) + g2[1] * u;
  const double l3q = dot4(e2, 2, x.th, x.w, x.q, x.r) + g2[2] * u;
  const double l3r = dot4(e2, 3, x.th, x.w, x.q, x.r) + g2[3] * u;

  // Stage 1 = x_n: explicit terms only (the implicit column 1 is zero).
  const double e1w = step_accel + ripple_accel(x.th);
  const double e1r = link_remainder(x.q);

  // Stage 2 at t_n + gamma h: everything known except the implicit friction on th'. (Its q'
  // component is not needed: nothing nonlinear depends on q'.)
  const double th2 = (l2th + d.stage_w[0] * e1w) + d.stage_r[0] * e1r;
  const double w2_explicit = (l2w + d.stage_w[1] * e1w) + d.stage_r[1] * e1r;
  const double q2 = (l2q + d.stage_w[2] * e1w) + d.stage_r[2] * e1r;
  const double w2 = friction_.solve_implicit(w2_explicit, beta, friction_warm_);
  const double i2w = (w2 - w2_explicit) * d.inv_gamma_h;  // = -tau_F(w2) / Jm
  const double e2w = step_accel + ripple_accel(th2);
  const double e2r = link_remainder(q2);
  stage_w = w2;

  // Stage 3 at t_n + h is x_{n+1} (stiffly accurate).
  const double w_weight = (1.0 - kDelta) * e2w + (1.0 - kGamma) * i2w;
  const double r_weight = (1.0 - kDelta) * e2r;
  const auto end = [&](std::size_t k, double linear) {
    return ((linear + d.end_w1[k] * e1w) + (d.end_r1[k] * e1r + d.end_w2[k] * w_weight)) +
           d.end_r2[k] * r_weight;
  };
  const double w3_explicit = end(1, l3w);
  return {end(0, l3th), friction_.solve_implicit(w3_explicit, beta, friction_warm_), end(2, l3q),
          end(3, l3r)};
}

[[gnu::always_inline]] inline bool FlexibleJointPlant::needs_refinement(double w0, double w_stage,
                                                                        double w1) const {
  const double lo = std::min({w0, w_stage, w1});  // not fmin: that is a libm call
  const double hi = std::max({w0, w_stage, w1});
  // Slow change (standing still, creeping, any smooth motion) is resolved already; so is anything
  // that stays clear of the band.
  const double sweep = hi - lo;
  const auto crosses = [&](double band) { return lo < band && hi > -band; };
  const FrictionParams& f = params_.friction;
  return (sweep > kRefineBandWidths * f.smoothing_velocity_rad_s && crosses(tanh_band_rad_s_)) ||
         (sweep > kRefineBandWidths * f.stribeck_velocity_rad_s && crosses(stribeck_band_rad_s_));
}

template <bool kRipple, bool kLocked>
void FlexibleJointPlant::substep_period(const Mode& mode, double motor_torque_nm) {
  const double t0 = time_s();
  Vec4 x{state_.motor_angle_rad, state_.motor_velocity_rad_s, state_.link_angle_rad,
         state_.link_velocity_rad_s};
  for (int i = 0; i < substeps_; ++i) {
    const double t = t0 + i * mode.normal.h;
    double stage_w = 0.0;
    Vec4 next = imex_substep<kRipple, kLocked>(mode.normal, x, t, motor_torque_nm, stage_w);
    if (needs_refinement(x.w, stage_w, next.w)) {
      ++statistics_.refined_substeps;
      next = x;
      for (int j = 0; j < kRefinement; ++j) {
        next = imex_substep<kRipple, kLocked>(mode.fine, next, t + j * mode.fine.h, motor_torque_nm,
                                              stage_w);
      }
    }
    x = next;
  }
  // A plant left at rest decays towards 0 forever; flush what would become subnormal (100x slower
  // arithmetic on x86) long before it does. 1e-150 is nothing physical.
  const auto flush = [](double v) { return std::fabs(v) < 1e-150 ? 0.0 : v; };
  state_ = {flush(x.th), flush(x.w), flush(x.q), flush(x.r)};
}

void FlexibleJointPlant::step(double motor_torque_nm) {
  const bool locked = params_.link_locked;
  const Mode& mode = locked ? locked_ : free_;
  // Ripple needs substeps (k th' is up to ~1e3 rad/s); otherwise try the coarse path first.
  const bool ripple = params_.disturbance.ripple_amplitude_nm != 0.0;
  if (!ripple && try_coarse_step(mode, motor_torque_nm)) {
    ++statistics_.coarse_periods;
  } else {
    ++statistics_.substep_periods;
    if (locked) {
      ripple ? substep_period<true, true>(mode, motor_torque_nm)
             : substep_period<false, true>(mode, motor_torque_nm);
    } else {
      ripple ? substep_period<true, false>(mode, motor_torque_nm)
             : substep_period<false, false>(mode, motor_torque_nm);
    }
  }
  ++step_count_;
  apply_lock();
}

}  // namespace tjc::sim
