#include "commission/loop_model.hpp"

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/MatrixFunctions>

#include "control/reference_feedforward.hpp"

namespace tjc::commission {

namespace {

constexpr double kPi = 3.14159265358979323846;
using C = std::complex<double>;

// The linear tick: state layout [th, w | drive delay line | u_prev, th_prev, sum | Q | Q/Pn |
// the reference feed-forward's x1, x2, z and held spring part, when on].
struct Layout {
  int delay, order;
  bool reference_ff;
  int th() const { return 0; }
  int line(int i) const { return 2 + i; }
  int u_prev() const { return 2 + delay; }
  int th_prev() const { return u_prev() + 1; }
  int sum() const { return u_prev() + 2; }
  int torque_branch(int i) const { return u_prev() + 3 + i; }
  int velocity_branch(int i) const { return u_prev() + 3 + order + i; }
  int x1() const { return u_prev() + 3 + 2 * order; }
  int x2() const { return x1() + 1; }
  int z() const { return x1() + 2; }
  int held() const { return x1() + 3; }
  int size() const { return x1() + (reference_ff ? 4 : 0); }
};

struct Discrete {
  Layout layout;
  Eigen::MatrixXd a;       // closed loop
  Eigen::VectorXd b;       // from tau_ref
  Eigen::RowVectorXd c;    // to tau
  Eigen::MatrixXd a_open;  // the loop broken at the command: input v replaces u downstream
  Eigen::VectorXd b_open;
  Eigen::RowVectorXd c_open;  // the command computed
};

Discrete discretise(const LoopPlant& p, const LoopController& k) {
  const double T = p.period_s;
  const double n = p.gear_ratio;
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m(0, 1) = 1;
  m(1, 0) = -p.stiffness_nm_per_rad / (n * n) / p.motor_inertia_kg_m2;
  m(1, 1) =
      -(p.motor_damping_nm_s_per_rad + p.damping_nm_s_per_rad / (n * n)) / p.motor_inertia_kg_m2;
  m(1, 2) = 1.0 / p.motor_inertia_kg_m2;
  const Eigen::Matrix3d e = (m * T).exp();
  const Eigen::Matrix2d ad = e.topLeftCorner<2, 2>();
  const Eigen::Vector2d bd = e.topRightCorner<2, 1>();

  const int order = k.dob ? k.q_shape.order : 0;
  control::CascadeDesign qt{}, qv{};
  if (k.dob) {
    const double tau = k.filter_time_constant_s;
    const control::PolynomialInP q = control::binomial_q_numerator(k.q_shape);
    qt = control::design_cascade(q, order, tau, T);
    const double velocity_per_count = p.motor_rad_per_count / T;
    control::PolynomialInP inv;
    inv.degree = 1;
    inv.coeff[0] = k.nominal_damping_nm_s_per_rad * velocity_per_count;
    inv.coeff[1] = k.nominal_inertia_kg_m2 / tau * velocity_per_count;
    qv = control::design_cascade(control::multiply(q, inv), order, tau, T);
  }
  const Layout L{p.drive_delay_ticks, order, k.reference_ff};
  control::ReferenceFeedforwardDesign rf{};
  if (k.reference_ff) {
    control::ReferenceFeedforwardConfig rc;
    rc.enabled = true;
    rc.prefilter_time_constant_s = k.prefilter_s;
    rf = control::design_reference_feedforward(
        rc, k.nominal_inertia_kg_m2, k.nominal_damping_nm_s_per_rad, k.reference_spring, T);
  }
  const int N = L.size();
  const double ks = p.stiffness_nm_per_rad, kd = p.damping_nm_s_per_rad;
  // One tick: next state, the torque measured and the command computed, for state x, reference r
  // and (open loop) the command v that goes downstream instead of the computed one.
  const auto tick = [&](const Eigen::VectorXd& x, double r, bool open, double v,
                        Eigen::VectorXd* next, double* tau_out, double* u_out) {
    next->setZero(N);
    const double th = x(0), w = x(1);
    const double tau = (ks * th + kd * w) / n;
    double tau_e = 0;
    // The reference feed-forward as control::ReferenceFeedforward::step computes it.
    double tracked = r, ff = 0;
    if (k.reference_ff) {
      const double x1 = x(L.x1()) + (r - x(L.x1())) * rf.prefilter_gain;
      const double d1 = x1 - x(L.x2());
      const double x2 = x(L.x2()) + d1 * rf.prefilter_gain;
      const double d2 = x2 - x(L.z());
      const double z = x(L.z()) + d2 * rf.spring_gain;
      const double spring_part = x2 * rf.inverse_gear;
      ff = d1 * rf.rate + spring_part + d2 * rf.spring;
      tracked = x2;
      (*next)(L.x1()) = x1;
      (*next)(L.x2()) = x2;
      (*next)(L.z()) = z;
      (*next)(L.held()) = k.dob ? spring_part : 0.0;
    }
    if (k.dob) {
      const double counts = (th - x(L.th_prev())) / p.motor_rad_per_count;
      double up_t = x(L.u_prev()) - (k.reference_ff ? x(L.held()) : 0.0), up_v = counts;
      for (int i = 0; i < order; ++i) {
        const double ot = x(L.torque_branch(i)), ov = x(L.velocity_branch(i));
        const double nt = ot + (up_t - ot) * qt.section_gain;
        const double nv = ov + (up_v - ov) * qv.section_gain;
        (*next)(L.torque_branch(i)) = nt;
        (*next)(L.velocity_branch(i)) = nv;
        tau_e += qt.output[static_cast<size_t>(i)] * nt - qv.output[static_cast<size_t>(i)] * nv;
        up_t = ot;
        up_v = ov;
      }
    }
    const double err = tracked - tau;
    const double sum = x(L.sum()) + err;
    (*next)(L.sum()) = sum;
    const double u = k.kp * err + k.ki * T * sum + tau_e + ff;
    const double down = open ? v : u;
    double held = down;
    if (L.delay > 0) {
      held = x(L.line(L.delay - 1));
      for (int i = L.delay - 1; i > 0; --i) (*next)(L.line(i)) = x(L.line(i - 1));
      (*next)(L.line(0)) = down;
    }
    const Eigen::Vector2d xp = ad * Eigen::Vector2d(th, w) + bd * held;
    (*next)(0) = xp(0);
    (*next)(1) = xp(1);
    (*next)(L.u_prev()) = down;
    (*next)(L.th_prev()) = th;
    *tau_out = tau;
    *u_out = u;
  };
  Discrete d{L,
             Eigen::MatrixXd(N, N),
             Eigen::VectorXd(N),
             Eigen::RowVectorXd(N),
             Eigen::MatrixXd(N, N),
             Eigen::VectorXd(N),
             Eigen::RowVectorXd(N)};
  Eigen::VectorXd next(N);
  double tau = 0, u = 0;
  for (int j = 0; j < N; ++j) {
    const Eigen::VectorXd x = Eigen::VectorXd::Unit(N, j);
    tick(x, 0, false, 0, &next, &tau, &u);
    d.a.col(j) = next;
    d.c(j) = tau;
    tick(x, 0, true, 0, &next, &tau, &u);
    d.a_open.col(j) = next;
    d.c_open(j) = u;
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(N);
  tick(zero, 1, false, 0, &next, &tau, &u);
  d.b = next;
  tick(zero, 0, true, 1, &next, &tau, &u);
  d.b_open = next;
  return d;
}

C transfer(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const Eigen::RowVectorXd& c, C z) {
  const auto n = a.rows();
  const Eigen::MatrixXcd m = z * Eigen::MatrixXcd::Identity(n, n) - a.cast<C>();
  const Eigen::VectorXcd x = m.partialPivLu().solve(b.cast<C>());
  return (c.cast<C>() * x)(0);
}

std::vector<double> grid(double period_s) {
  std::vector<double> f;
  const double lo = 0.5, hi = 0.49 / period_s;
  constexpr int kPoints = 100;
  for (int i = 0; i < kPoints; ++i) f.push_back(lo * std::pow(hi / lo, i / (kPoints - 1.0)));
  return f;
}

// The sensor's noise n enters as the measured torque tau + n: its path to tau is the 1-DOF loop's
// -tau / tau_ref (the feed-forward acts on the reference only). Parseval on the impulse response.
double noise_gain(const LoopPlant& plant, const LoopController& controller) {
  LoopController feedback = controller;
  feedback.reference_ff = false;
  const Discrete d = discretise(plant, feedback);
  if (d.a.eigenvalues().cwiseAbs().maxCoeff() >= 1.0)
    return std::numeric_limits<double>::infinity();
  Eigen::VectorXd x = d.b;
  double sq = 0;
  for (int k = 0; k < 4000; ++k) {
    const double y = d.c * x;
    sq += y * y;
    x = d.a * x;
  }
  return std::sqrt(sq);
}

}  // namespace

std::vector<LoopPoint> loop_response(const LoopPlant& plant, const LoopController& controller,
                                     const std::vector<double>& f_hz) {
  const Discrete d = discretise(plant, controller);
  std::vector<LoopPoint> out;
  for (double f : f_hz) {
    const C z = std::polar(1.0, 2 * kPi * f * plant.period_s);
    // The command computed from the command v sent: G; the loop gain is L = -G.
    const C g = transfer(d.a_open, d.b_open, d.c_open, z);
    out.push_back({f, transfer(d.a, d.b, d.c, z), -g});
  }
  return out;
}

LoopAnalysis analyse(const LoopPlant& plant, const LoopController& controller) {
  LoopAnalysis r;
  const Discrete d = discretise(plant, controller);
  const Eigen::VectorXcd ev = d.a.eigenvalues();
  r.spectral_radius = ev.cwiseAbs().maxCoeff();
  r.stable = r.spectral_radius < 1.0 - 1e-9;
  const std::vector<double> f = grid(plant.period_s);
  r.phase_margin_deg = 180;
  r.gain_margin_db = std::numeric_limits<double>::infinity();
  double s_peak = 0, t_peak = 0;
  C prev_l{};
  r.bandwidth_hz = 0;
  for (size_t i = 0; i < f.size(); ++i) {
    const C z = std::polar(1.0, 2 * kPi * f[i] * plant.period_s);
    const C l = -transfer(d.a_open, d.b_open, d.c_open, z);
    const C t = transfer(d.a, d.b, d.c, z);
    s_peak = std::max(s_peak, 1.0 / std::abs(1.0 + l));
    t_peak = std::max(t_peak, std::abs(t));
    if (r.bandwidth_hz == 0 && std::abs(t) < std::sqrt(0.5)) r.bandwidth_hz = f[i];
    if (i > 0) {
      if ((std::abs(prev_l) - 1) * (std::abs(l) - 1) <= 0) {
        const double pm = 180.0 + std::arg(l) * 180.0 / kPi;
        r.phase_margin_deg = std::min(r.phase_margin_deg, pm > 180 ? pm - 360 : pm);
      }
      if (prev_l.imag() * l.imag() <= 0 && l.real() < 0) {
        r.gain_margin_db = std::min(r.gain_margin_db, -20 * std::log10(std::abs(l)));
      }
    }
    prev_l = l;
  }
  r.sensitivity_peak_db = 20 * std::log10(s_peak);
  r.closed_loop_peak_db = 20 * std::log10(t_peak);
  if (r.stable) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(d.a.rows());
    double peak = 0, y = 0;
    for (int k = 0; k < 400; ++k) {
      y = d.c * x;
      peak = std::max(peak, y);
      x = d.a * x + d.b;
    }
    r.overshoot_pct = y > 0 ? std::max(0.0, 100.0 * (peak / y - 1.0)) : 1e9;
  } else {
    r.overshoot_pct = std::numeric_limits<double>::infinity();
  }
  r.noise_gain = noise_gain(plant, controller);
  return r;
}

C plant_response(const LoopPlant& p, double f_hz) {
  const C s(0, 2 * kPi * f_hz);
  const double n = p.gear_ratio;
  const C spring = (p.stiffness_nm_per_rad + p.damping_nm_s_per_rad * s) / n;
  const C motor = p.motor_inertia_kg_m2 * s * s + p.motor_damping_nm_s_per_rad * s + spring / n;
  return spring / motor;
}

double torque_limited_bandwidth_hz(const LoopPlant& plant, double amplitude_nm,
                                   double max_motor_torque_nm) {
  double f = 1.0;
  for (; f < 0.5 / plant.period_s; f *= 1.01) {
    if (amplitude_nm * std::sqrt(0.5) / std::abs(plant_response(plant, f)) > max_motor_torque_nm)
      break;
  }
  return f;
}

}  // namespace tjc::commission
