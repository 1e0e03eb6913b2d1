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
// - FlexibleJointPlant: the fast one for SIL: exact discretisation of the linear part, the stiff
//   friction implicit (L-stable), the rest explicit, libm-free; flexible_joint_plant.cpp explains
//   the scheme and why it is stable.
// - Rk4ReferencePlant: plain classic RK4 with libm, the ground truth for tests.

#include <array>
#include <cstdint>

#include "sim_hal/fast_math.hpp"
#include "sim_hal/friction_model.hpp"
#include "sim_hal/param_error.hpp"

namespace tjc::sim {

// rho_m(t, th) = (t >= step_time ? step : 0) + ripple_amplitude * sin(ripple_per_motor_rev * th +
// phase) Positive rho_m loads the motor like friction does (it is subtracted from tau_m in Eq. 2).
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
double disturbance_torque_nm(const DisturbanceParams& params, double time_s,
                             double motor_angle_rad);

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

// The fast plant for SIL. Per 1 ms step with the default 10 substeps (bench/bench_plant.cpp, one
// core of the development machine): ~80 ns on the paper's experiment (mostly the coarse path),
// ~580 ns with torque ripple on, ~780 ns while the motor sticks. Plain RK4 with 10 substeps takes
// 2200-2900 ns and, while the motor sticks, is barely stable and 100x less accurate. Deviation
// from Rk4ReferencePlant with 100 substeps on the paper's excitation: 4e-6 Nm of joint torque
// over 10 s (tests/sim_hal/test_plant_accuracy.cpp lists the other cases; all < 2e-5 Nm).
//
// Preconditions (asserted in debug builds): validate(params) is empty, control_period_s > 0 and
// finite, substeps >= 1. Initial state: at rest, no deflection, q = 0 (or the locked angle).
// step() does not allocate or throw, and calls libm only for sin() arguments beyond 1e5 rad (a
// ripple after very long runs); it keeps small caches, so a plant object is not shared between
// threads.
class FlexibleJointPlant : public detail::PlantBase {
 public:
  FlexibleJointPlant(const PlantParams& params, double control_period_s, int substeps = 10);

  // Advances one control period with motor_torque_nm held constant (zero-order hold).
  void step(double motor_torque_nm);

  // An external torque on the link (a push, a collision, an overload), constant until changed;
  // it enters q'' with the gravity term. No effect while the link is locked.
  void set_external_link_torque(double torque_nm) {
    external_link_accel_ = torque_nm / params_.link_inertia_kg_m2;
  }
  double external_link_torque_nm() const {
    return external_link_accel_ * params_.link_inertia_kg_m2;
  }

  // How the periods so far were integrated (see flexible_joint_plant.cpp); for tests and tuning.
  struct Statistics {
    std::int64_t coarse_periods = 0;    // one Lawson-RK4 step, friction constant
    std::int64_t substep_periods = 0;   // `substeps` IMEX substeps
    std::int64_t refined_substeps = 0;  // substeps redone finer at a fast friction-band crossing
  };
  const Statistics& statistics() const { return statistics_; }

 private:
  // Fine substeps per normal substep where th' sweeps fast through the friction band.
  static constexpr int kRefinement = 10;

  struct Vec4 {
    double th, w, q, r;
  };
  // Exact discretisation of the linear part for one IMEX substep h, one link mode, in the layout
  // the hot loop reads (row-major, plain arrays). E(s) = exp(A s), G(s) = int_0^s exp(A r) dr b.
  struct ImexLevel {
    double h = 0;
    double beta = 0;         // h gamma / Jm: the implicit friction weight on th'
    double inv_gamma_h = 0;  // 1 / (gamma h), to recover tau_F from the implicit update
    double inv_h = 0;
    std::array<double, 16> transition_stage;  // E(gamma h)
    std::array<double, 4> input_stage;        // G(gamma h): response to 1 Nm of tau_m
    std::array<double, 16> transition;        // E(h)
    std::array<double, 4> input;              // G(h)
    // Columns (th', q') that multiply the sparse nonlinear terms, with F(s) = int_0^s E:
    std::array<double, 4> stage_w, stage_r;  // F(gamma h)
    std::array<double, 4> end_w1, end_r1;    // F(h) - h (1 - delta) E((1 - gamma) h)
    std::array<double, 4> end_w2, end_r2;    // h E((1 - gamma) h)
  };
  // The same for one Lawson-RK4 step over the whole control period T.
  struct CoarseLevel {
    std::array<double, 16> half_transition;  // E(T/2)
    std::array<double, 4> half_input;        // G(T/2)
    std::array<double, 16> transition;       // E(T)
    std::array<double, 4> input;             // G(T)
    std::array<double, 4> half_r;            // T/2 E(T/2)(:, q')
    std::array<double, 4> full_r;            // T E(T)(:, q')
  };
  struct Mode {
    ImexLevel normal;  // h = T / substeps
    ImexLevel fine;    // h = T / (substeps * kRefinement)
    CoarseLevel coarse;
  };

  static ImexLevel discretise_imex(const PlantParams& params, double h, bool locked);
  static CoarseLevel discretise_coarse(const PlantParams& params, double period_s, bool locked);
  bool try_coarse_step(const Mode& mode, double motor_torque_nm);
  template <bool kRipple, bool kLocked>
  Vec4 imex_substep(const ImexLevel& level, const Vec4& x, double t, double motor_torque_nm,
                    double& stage_w);
  template <bool kRipple, bool kLocked>
  void substep_period(const Mode& mode, double motor_torque_nm);
  bool needs_refinement(double w0, double w_stage, double w1) const;

  Mode free_;
  Mode locked_;
  FastFriction friction_;
  double inv_motor_inertia_;
  double gravity_remainder_gain_;     // -(m g lc / Jl): multiplies sin(q) - q
  double external_link_accel_ = 0.0;  // tau_ext / Jl
  double coarse_min_speed_;           // |th'| above which friction is provably constant
  double tanh_band_rad_s_;            // |th'| where the smooth sign bends (refinement check)
  double stribeck_band_rad_s_;        // |th'| where the Stribeck term matters (0: off)
  Statistics statistics_;
  // Caches that only make step() faster; they change its result at most in the last bits.
  fast_math::SinRemainderTracker gravity_remainder_;
  FastFriction::WarmStart friction_warm_;
};

// Ground truth: classic RK4 on Eq. 1-3 with substeps fixed steps per control period, libm
// functions, nothing precomputed. Same preconditions and interface as FlexibleJointPlant.
// Note: near th' = 0 the smoothed friction has a slope of (coulomb + stribeck) / v_smooth / Jm,
// 3.6e4 1/s with the defaults; RK4 is stable only for h * slope < 2.78 (>= 13 substeps per 1 ms)
// and accurate there only with many more: while the motor sticks, 10 substeps are off by 4e-4 Nm.
// The tests use 100 to 1000.
class Rk4ReferencePlant : public detail::PlantBase {
 public:
  Rk4ReferencePlant(const PlantParams& params, double control_period_s, int substeps = 10);

  void step(double motor_torque_nm);

 private:
  using Vec = std::array<double, 4>;  // [th, th', q, q']
  Vec derivative(const Vec& x, double time_s, double motor_torque_nm) const;
};

}  // namespace tjc::sim
