// Reference models for the control-core tests, written independently of firmware/control: the
// binomial Q-filter in closed form and in controllable canonical form, the rigid motor and the
// paper's flexible joint (Eq. 1-3, Table 1), and an encoder. Only the standard library is used.
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <cstdint>
#include <functional>
#include <vector>

namespace tjc::control::test {

inline constexpr double kPiRef = 3.14159265358979323846;

inline double binomial_coefficient(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// Q_NM(s) = sum_{k<=M} C(N,k) (tau s)^k / (tau s + 1)^N, evaluated at s = j w.
inline std::complex<double> binomial_q_at(int order, int numerator_order, double tau, double w) {
  const std::complex<double> p(0.0, w * tau);
  std::complex<double> num = 0.0;
  std::complex<double> pk = 1.0;
  for (int k = 0; k <= numerator_order; ++k) {
    num += binomial_coefficient(order, k) * pk;
    pk *= p;
  }
  std::complex<double> den = 1.0;
  for (int k = 0; k < order; ++k) den *= 1.0 + p;
  return num / den;
}

// Step response of Q_NM at the given times, integrated in controllable canonical form with RK4.
// The denominator in s, divided by tau^N: s^N + a_{N-1} s^{N-1} + ... + a_0 with
// a_k = C(N,k) tau^(k-N); the numerator b_k = C(N,k) tau^(k-N) for k <= M.
inline std::vector<double> binomial_q_step_rk4(int order, int numerator_order, double tau,
                                               const std::vector<double>& times, double dt_max) {
  const int n = order;
  std::vector<double> a(static_cast<std::size_t>(n)), b(static_cast<std::size_t>(n), 0.0);
  for (int k = 0; k < n; ++k) {
    a[static_cast<std::size_t>(k)] = binomial_coefficient(n, k) * std::pow(tau, k - n);
    if (k <= numerator_order) {
      b[static_cast<std::size_t>(k)] = binomial_coefficient(n, k) * std::pow(tau, k - n);
    }
  }
  std::vector<double> x(static_cast<std::size_t>(n), 0.0);
  auto deriv = [&](const std::vector<double>& s, std::vector<double>& d) {
    for (int i = 0; i + 1 < n; ++i)
      d[static_cast<std::size_t>(i)] = s[static_cast<std::size_t>(i + 1)];
    double last = 1.0;  // unit step input
    for (int i = 0; i < n; ++i)
      last -= a[static_cast<std::size_t>(i)] * s[static_cast<std::size_t>(i)];
    d[static_cast<std::size_t>(n - 1)] = last;
  };
  std::vector<double> k1(x.size()), k2(x.size()), k3(x.size()), k4(x.size()), tmp(x.size());
  auto rk4 = [&](double h) {
    deriv(x, k1);
    for (std::size_t i = 0; i < x.size(); ++i) tmp[i] = x[i] + 0.5 * h * k1[i];
    deriv(tmp, k2);
    for (std::size_t i = 0; i < x.size(); ++i) tmp[i] = x[i] + 0.5 * h * k2[i];
    deriv(tmp, k3);
    for (std::size_t i = 0; i < x.size(); ++i) tmp[i] = x[i] + h * k3[i];
    deriv(tmp, k4);
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  };
  std::vector<double> y;
  double t = 0.0;
  for (double target : times) {
    const double span = target - t;
    const int steps = static_cast<int>(std::ceil(span / dt_max - 1e-9));
    for (int i = 0; i < steps; ++i) rk4(span / steps);
    t = target;
    double out = 0.0;
    for (int i = 0; i < n; ++i)
      out += b[static_cast<std::size_t>(i)] * x[static_cast<std::size_t>(i)];
    y.push_back(out);
  }
  return y;
}

// The paper's Q31 in closed form (x = t / fc): step response 1 - e^-x (1 + x - x^2), impulse
// response e^-x (3x - x^2) / fc (the derivative of the step response).
inline double q31_step(double t, double fc) {
  const double x = t / fc;
  return t <= 0.0 ? 0.0 : 1.0 - std::exp(-x) * (1.0 + x - x * x);
}
inline double q31_impulse(double t, double fc) {
  const double x = t / fc;
  return t < 0.0 ? 0.0 : std::exp(-x) * (3.0 * x - x * x) / fc;
}

// Table 1 and the study's defaults.
struct JointParameters {
  double jm = 33.3e-7;  // kg m^2
  double bm = 1.14e-5;  // N m s/rad
  double m = 3.6;       // kg
  double lc = 0.325;    // m
  double jl = 0.2219;   // kg m^2
  double ks = 52.846;   // N m/rad
  double kd = 1.312;    // N m s/rad
  double n = 100.0;     // gear ratio
  double g = 9.81;
  // Motor-side friction tau_F = coulomb tanh(alpha th') + viscous th' (on top of bm).
  double coulomb = 0.0;
  double viscous = 0.0;
  double alpha = 70.0;
};

// Rigid motor Jm th'' + bm th' = tau_m - d(t), integrated with RK4 (substeps per call).
struct RigidMotor {
  double jm = 33.3e-7;
  double bm = 1.14e-5;
  double angle = 0.0;     // rad
  double velocity = 0.0;  // rad/s
  double time = 0.0;

  // Advance one period with tau_m held and the disturbance d(t) evaluated continuously.
  void advance(double period, double tau_m, const std::function<double(double)>& d,
               int substeps = 20) {
    const double h = period / substeps;
    for (int i = 0; i < substeps; ++i) {
      auto acc = [&](double t, double w) { return (tau_m - d(t) - bm * w) / jm; };
      const double t = time;
      const double w = velocity;
      const double k1v = acc(t, w), k1x = w;
      const double k2v = acc(t + h / 2, w + h / 2 * k1v), k2x = w + h / 2 * k1v;
      const double k3v = acc(t + h / 2, w + h / 2 * k2v), k3x = w + h / 2 * k2v;
      const double k4v = acc(t + h, w + h * k3v), k4x = w + h * k3v;
      angle += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      velocity += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      time += h;
    }
  }
};

// Incremental encoder: counts = floor(angle / rad_per_count); reports the increment since the
// previous read. The quantisation error of each reading is in [0, 1) count.
struct Encoder {
  double rad_per_count;
  int64_t last = 0;
  explicit Encoder(double counts_per_rev, double initial_angle = 0.0)
      : rad_per_count(2.0 * kPiRef / counts_per_rev),
        last(static_cast<int64_t>(std::floor(initial_angle / rad_per_count))) {}
  int32_t delta(double angle) {
    const auto now = static_cast<int64_t>(std::floor(angle / rad_per_count));
    const int64_t d = now - last;
    last = now;
    return static_cast<int32_t>(d);
  }
};

// The flexible joint of the paper, Eq. 1-3, motor side friction optional, link free or locked.
struct FlexibleJoint {
  JointParameters p;
  bool link_locked = false;
  // state
  double q = 0.0, dq = 0.0, th = 0.0, dth = 0.0;
  double rho = 0.0;  // extra motor-side disturbance (Nm), constant over a period

  double joint_torque() const { return p.ks * (th / p.n - q) + p.kd * (dth / p.n - dq); }

  // Puts the joint at rest at link angle q0 with the spring holding gravity; returns the motor
  // torque that holds it there.
  double rest_at(double q0) {
    q = q0;
    dq = 0.0;
    const double tau = link_locked ? 0.0 : p.m * p.g * p.lc * std::sin(q0);
    th = p.n * (q0 + tau / p.ks);
    dth = 0.0;
    return tau / p.n;
  }

  void advance(double period, double tau_m, int substeps) {
    const double h = period / substeps;
    for (int i = 0; i < substeps; ++i) {
      auto f = [&](const std::array<double, 4>& s) {
        const double tau = p.ks * (s[2] / p.n - s[0]) + p.kd * (s[3] / p.n - s[1]);
        const double friction = p.coulomb * std::tanh(p.alpha * s[3]) + p.viscous * s[3];
        const double ddth = (tau_m - p.bm * s[3] - tau / p.n - friction - rho) / p.jm;
        const double ddq = link_locked ? 0.0 : (tau - p.m * p.g * p.lc * std::sin(s[0])) / p.jl;
        return std::array<double, 4>{link_locked ? 0.0 : s[1], ddq, s[3], ddth};
      };
      const std::array<double, 4> s0{q, dq, th, dth};
      auto axpy = [](const std::array<double, 4>& x, double a, const std::array<double, 4>& y) {
        return std::array<double, 4>{x[0] + a * y[0], x[1] + a * y[1], x[2] + a * y[2],
                                     x[3] + a * y[3]};
      };
      const auto k1 = f(s0);
      const auto k2 = f(axpy(s0, h / 2, k1));
      const auto k3 = f(axpy(s0, h / 2, k2));
      const auto k4 = f(axpy(s0, h, k3));
      std::array<double, 4> s;
      for (std::size_t j = 0; j < 4; ++j) {
        s[j] = s0[j] + h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
      }
      q = s[0];
      dq = s[1];
      th = s[2];
      dth = s[3];
    }
  }
};

}  // namespace tjc::control::test
