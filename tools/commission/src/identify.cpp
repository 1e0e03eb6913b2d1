#include "commission/identify.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numeric>

namespace tjc::commission {

namespace {

constexpr double kPi = 3.14159265358979323846;
// The fits low-pass every signal at this frequency (the same filter on both sides of an equation
// keeps it exact) and drop this many samples at each end (the filter's start-up).
constexpr double kFilterHz = 150.0;
constexpr size_t kTrim = 60;

std::string fmt(const char* f, double a, double b = 0) {
  char buf[200];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

struct Lsq {
  Eigen::VectorXd beta;
  Eigen::MatrixXd cov;
  double rss = 0;
  double r2 = 0;
  double rms = 0;
};

// Ordinary least squares with covariance. The residuals of low-passed signals are correlated
// over ~fs / (2 fc) samples, so the covariance counts only that many independent ones.
Lsq least_squares(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, double inflation) {
  Lsq r;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  r.beta = qr.solve(y);
  const Eigen::VectorXd e = y - x * r.beta;
  r.rss = e.squaredNorm();
  const auto n = static_cast<double>(x.rows());
  const auto p = static_cast<double>(x.cols());
  const double s2 = r.rss / std::max(1.0, n - p);
  const Eigen::MatrixXd xtx = x.transpose() * x;
  r.cov = s2 * inflation * xtx.ldlt().solve(Eigen::MatrixXd::Identity(x.cols(), x.cols()));
  const double ym = y.mean();
  const double tss = (y.array() - ym).square().sum();
  r.r2 = tss > 0 ? 1.0 - r.rss / tss : 0.0;
  r.rms = std::sqrt(r.rss / std::max(1.0, n));
  return r;
}

Estimate est(const Lsq& l, int i) {
  return {l.beta(i), std::sqrt(std::max(0.0, l.cov(i, i)))};
}

double inflation_for(double period_s) {
  return std::max(1.0, 1.0 / (2.0 * kFilterHz * period_s));
}

double range_of(const std::vector<double>& v, size_t a, size_t b) {
  if (a >= b) return 0;
  const auto [lo, hi] =
      std::minmax_element(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(b));
  return *hi - *lo;
}

}  // namespace

Signals to_signals(const std::vector<RawTick>& ticks, const SensorScales& sc) {
  Signals s;
  s.period_s = sc.period_s;
  const size_t n = ticks.size();
  s.theta.resize(n);
  s.q.resize(n);
  s.tau.resize(n);
  s.u.resize(n);
  s.command.resize(n);
  const double motor_rad = 2.0 * kPi / sc.motor_counts_per_rev;
  const auto cpr = static_cast<int64_t>(sc.link_counts_per_rev);
  const double link_rad = 2.0 * kPi / static_cast<double>(cpr);
  int64_t motor = 0, link = 0;
  for (size_t i = 0; i < n; ++i) {
    const RawTick& r = ticks[i];
    if (i == 0) {
      link = static_cast<int64_t>(r.link_code);
      if (link > cpr / 2) link -= cpr;
    } else {
      motor += static_cast<int32_t>(static_cast<uint32_t>(r.motor_counts) -
                                    static_cast<uint32_t>(ticks[i - 1].motor_counts));
      int64_t d = static_cast<int64_t>(r.link_code) - static_cast<int64_t>(ticks[i - 1].link_code);
      if (d > cpr / 2) d -= cpr;
      if (d < -cpr / 2) d += cpr;
      link += d;
    }
    s.theta[i] = static_cast<double>(motor) * motor_rad;
    s.q[i] = static_cast<double>(link) * link_rad;
    s.tau[i] = static_cast<double>(r.torque_code) * sc.torque_nm_per_code;
    s.u[i] = static_cast<double>(r.applied_nm);
    s.command[i] = static_cast<double>(r.command_nm);
    const bool on = r.state == static_cast<uint8_t>(app::DriveState::enabled);
    if (!on) ++s.disabled;
    const auto applied = static_cast<double>(r.applied_nm);
    if (on && (std::fabs(applied) >= 0.999 * sc.max_motor_torque_nm ||
               std::fabs(static_cast<double>(r.command_nm) - applied) > 1e-6)) {
      ++s.saturated;
    }
  }
  return s;
}

RestFit fit_rest(const Signals& s) {
  RestFit r;
  const size_t n = s.tau.size();
  if (n < 200) {
    r.problem = "rest record too short (" + std::to_string(n) + " ticks, need >= 200)";
    return r;
  }
  if (s.disabled != n) {
    r.problem = "the drive was on during the rest record (the offset needs it off)";
    return r;
  }
  const double mean = std::accumulate(s.tau.begin(), s.tau.end(), 0.0) / static_cast<double>(n);
  double sq = 0;
  for (double v : s.tau) sq += (v - mean) * (v - mean);
  r.noise_nm = std::sqrt(sq / static_cast<double>(n - 1));
  r.offset_nm = {mean, r.noise_nm / std::sqrt(static_cast<double>(n))};
  const size_t quarter = n / 4;
  const auto avg = [&](size_t a, size_t b) {
    return std::accumulate(s.tau.begin() + static_cast<long>(a),
                           s.tau.begin() + static_cast<long>(b), 0.0) /
           static_cast<double>(b - a);
  };
  r.drift_nm = std::fabs(avg(n - quarter, n) - avg(0, quarter));
  const double drift_allowed =
      std::max(0.01, 6.0 * r.noise_nm / std::sqrt(static_cast<double>(quarter)));
  if (range_of(s.theta, 0, n) > 0.05 || range_of(s.q, 0, n) > 0.01) {
    r.problem = fmt("the joint moved during the rest record (motor %.3g rad): it must be at rest",
                    range_of(s.theta, 0, n));
  } else if (r.noise_nm > 0.5) {
    r.problem = fmt("torque sensor too noisy at rest: %.3g Nm std dev (allowed 0.5)", r.noise_nm);
  } else if (r.drift_nm > drift_allowed) {
    r.problem = fmt("torque sensor drifts at rest: %.3g Nm over the record (allowed %.3g)",
                    r.drift_nm, drift_allowed);
  }
  return r;
}

LockedFit fit_locked(const Signals& s, double offset_nm, const Multisine& excitation) {
  LockedFit f;
  const size_t n = s.theta.size();
  const size_t on = n - s.disabled;
  const double T = s.period_s;
  const auto per = static_cast<size_t>(std::llround(excitation.period_s / T));
  if (on < 3 * per || per < 100) {
    f.problem = "locked record too short or the drive was off (" + std::to_string(on) +
                " ticks with the drive on, need 3 excitation periods)";
    return f;
  }
  if (static_cast<double>(s.saturated) > 0.02 * static_cast<double>(on)) {
    f.problem =
        fmt("the drive saturated on %.1f %% of the ticks (allowed 2 %%): lower the "
            "excitation",
            100.0 * static_cast<double>(s.saturated) / static_cast<double>(on));
    return f;
  }
  const double link_range = range_of(s.q, 0, n);
  if (link_range > 2e-3) {
    f.problem = fmt("the link moved %.3g rad during the locked record: it is not locked (fixture?)",
                    link_range);
    return f;
  }
  // Whole periods after the first (the transient), in the periodic steady state.
  const size_t first = per, periods = (n - per) / per, count = periods * per;
  const auto w = central_difference(filtfilt_lowpass(s.theta, kFilterHz, T), T);
  double w2 = 0;
  for (size_t k = first; k < first + count; ++k) w2 += w[k] * w[k];
  const double w_rms = std::sqrt(w2 / static_cast<double>(count));
  if (w_rms < 1.0) {
    f.problem =
        fmt("the joint is not moving (motor speed %.3g rad/s RMS, need >= 1): is the "
            "drive on, the excitation large enough?",
            w_rms);
    return f;
  }
  // The spectra at the excited lines: exact derivatives (j w), no filter.
  using C = std::complex<double>;
  const size_t lines = excitation.freq_hz.size();
  std::vector<C> th(lines), tq(lines), u(lines), sg(lines);
  for (size_t i = 0; i < lines; ++i) {
    const double wT = 2 * kPi * excitation.freq_hz[i] * T;
    C a_th, a_tq, a_u, a_sg;
    for (size_t k = first; k < first + count; ++k) {
      const C e = std::polar(1.0, -wT * static_cast<double>(k - first));
      a_th += s.theta[k] * e;
      a_tq += (s.tau[k] - offset_nm) * e;
      a_u += s.u[k] * e;
      a_sg += (w[k] > 0 ? 1.0 : -1.0) * e;
    }
    const double norm = 2.0 / static_cast<double>(count);
    th[i] = a_th * norm;
    tq[i] = a_tq * norm;
    u[i] = a_u * norm;
    sg[i] = a_sg * norm;
  }
  const auto rows = static_cast<Eigen::Index>(2 * lines);
  // Spring: T = (g ks / n + j w g kd / n) Th.
  {
    Eigen::MatrixXd x(rows, 2);
    Eigen::VectorXd y(rows);
    for (size_t i = 0; i < lines; ++i) {
      const double om = 2 * kPi * excitation.freq_hz[i];
      const C c0 = th[i], c1 = C(0, om) * th[i];
      const auto r = static_cast<Eigen::Index>(2 * i);
      x(r, 0) = c0.real();
      x(r + 1, 0) = c0.imag();
      x(r, 1) = c1.real();
      x(r + 1, 1) = c1.imag();
      y(r) = tq[i].real();
      y(r + 1) = tq[i].imag();
    }
    const Lsq l = least_squares(x, y, 1.0);
    f.spring = est(l, 0);
    f.spring_damping = est(l, 1);
    f.spring_residual_rms_nm = l.rms;
  }
  // Motor: U sinc(wT/2) e^{-j w d T} = Jm (-w^2) Th + b (j w) Th + T / (g n) + Fc S.
  Eigen::MatrixXd x(rows, 4);
  for (size_t i = 0; i < lines; ++i) {
    const double om = 2 * kPi * excitation.freq_hz[i];
    const C cols[4] = {-om * om * th[i], C(0, om) * th[i], tq[i], sg[i]};
    const auto r = static_cast<Eigen::Index>(2 * i);
    for (Eigen::Index c = 0; c < 4; ++c) {
      x(r, c) = cols[c].real();
      x(r + 1, c) = cols[c].imag();
    }
  }
  const auto fit_at = [&](double d) {
    Eigen::VectorXd y(rows);
    for (size_t i = 0; i < lines; ++i) {
      const double wT = 2 * kPi * excitation.freq_hz[i] * T;
      const double sinc = std::sin(wT / 2) / (wT / 2);
      const C v = u[i] * sinc * std::polar(1.0, -wT * d);
      y(static_cast<Eigen::Index>(2 * i)) = v.real();
      y(static_cast<Eigen::Index>(2 * i + 1)) = v.imag();
    }
    return least_squares(x, y, 1.0);
  };
  constexpr double kStep = 0.05, kMaxDelay = 6.0;
  double best_d = 0, best_rss = 1e300;
  std::vector<double> rss;
  for (double d = 0; d <= kMaxDelay + 1e-9; d += kStep) {
    rss.push_back(fit_at(d).rss);
    if (rss.back() < best_rss) {
      best_rss = rss.back();
      best_d = d;
    }
  }
  // A parabola through the best grid point and its neighbours: the minimum and its curvature.
  const auto bi = static_cast<size_t>(std::lround(best_d / kStep));
  double d0 = best_d, curvature = 0;
  if (bi > 0 && bi + 1 < rss.size()) {
    const double r0 = rss[bi - 1], r1 = rss[bi], r2 = rss[bi + 1];
    curvature = (r0 - 2 * r1 + r2) / (kStep * kStep);
    if (curvature > 0) d0 = best_d + 0.5 * kStep * (r0 - r2) / (r0 - 2 * r1 + r2);
  }
  const Lsq l = fit_at(d0);
  const double s2 = l.rss / std::max(1.0, static_cast<double>(rows) - 5.0);
  f.delay_ticks = {d0, curvature > 0 ? std::sqrt(2.0 * s2 / curvature) : kMaxDelay};
  f.inertia = est(l, 0);
  f.damping = est(l, 1);
  f.inv_gain_gear = est(l, 2);
  f.coulomb = est(l, 3);
  f.motor_residual_rms_nm = l.rms;
  f.motor_fit_r2 = l.r2;
  f.lines_hz = excitation.freq_hz;
  {
    // The model's u at the lines (the motor equation through the hold and delay, inverted),
    // synthesised over the last period with the measured mean.
    std::vector<C> um(lines);
    for (size_t i = 0; i < lines; ++i) {
      const double wT = 2 * kPi * excitation.freq_hz[i] * T;
      const double om = 2 * kPi * excitation.freq_hz[i];
      const C rhs = l.beta(0) * -om * om * th[i] + l.beta(1) * C(0, om) * th[i] +
                    l.beta(2) * tq[i] + l.beta(3) * sg[i];
      um[i] = rhs / (std::sin(wT / 2) / (wT / 2) * std::polar(1.0, -wT * d0));
    }
    double mean = 0;
    for (size_t k = first; k < first + count; ++k) mean += s.u[k];
    mean /= static_cast<double>(count);
    const size_t a = first + count - per;
    for (size_t k = a; k < first + count; ++k) {
      double v = mean;
      for (size_t i = 0; i < lines; ++i) {
        const double wT = 2 * kPi * excitation.freq_hz[i] * T;
        v += (um[i] * std::polar(1.0, wT * static_cast<double>(k - first))).real();
      }
      f.period_time_s.push_back(static_cast<double>(k - a) * T);
      f.period_u_nm.push_back(s.u[k]);
      f.period_model_nm.push_back(v);
    }
  }
  f.theta = th;
  f.tau = tq;
  f.u = u;
  if (l.r2 < 0.95) {
    f.problem =
        fmt("too much noise: the motor model explains only %.1f %% of the torque "
            "(need 95 %%)",
            100.0 * l.r2);
  } else if (f.inertia.value <= 0 || f.inertia.relative() > 0.05) {
    f.problem = fmt("the motor inertia is not determined (%.3g +- %.3g kg m^2)", f.inertia.value,
                    f.inertia.sigma);
  } else if (f.inv_gain_gear.value <= 0 || f.spring.value <= 0) {
    f.problem = "the fit gives a non-positive gear or stiffness: check the sensor signs";
  } else if (f.spring.relative() > 0.05) {
    f.problem = fmt("the stiffness is not determined (+- %.3g %%)", 100.0 * f.spring.relative());
  }
  return f;
}

FreeFit fit_free(const Signals& s, double offset_nm) {
  FreeFit f;
  const size_t n = s.theta.size();
  const size_t on = n - s.disabled;
  if (on < 1000) {
    f.problem = "free record too short or the drive was off";
    return f;
  }
  if (static_cast<double>(s.saturated) > 0.02 * static_cast<double>(on)) {
    f.problem = "the drive saturated during the free record: lower the excitation";
    return f;
  }
  f.link_range_rad = range_of(s.q, 0, n);
  if (f.link_range_rad < 5e-3) {
    f.problem =
        fmt("the link moved only %.3g rad during the free record: is it locked?", f.link_range_rad);
    return f;
  }
  const double T = s.period_s;
  const auto th = filtfilt_lowpass(s.theta, kFilterHz, T);
  const auto qf = filtfilt_lowpass(s.q, kFilterHz, T);
  std::vector<double> tau = s.tau;
  for (double& v : tau) v -= offset_nm;
  const auto tf = filtfilt_lowpass(tau, kFilterHz, T);
  const auto w = central_difference(th, T);
  const auto dq = central_difference(qf, T);
  const size_t lo = kTrim, hi = n - kTrim;
  const auto rows = static_cast<Eigen::Index>(hi - lo);
  // tau = A th + B th' - C q - D q' + c: A = g ks / n, C = g ks, so n = C / A.
  Eigen::MatrixXd x(rows, 5);
  Eigen::VectorXd y(rows);
  for (size_t k = lo; k < hi; ++k) {
    const auto r = static_cast<Eigen::Index>(k - lo);
    x(r, 0) = th[k] - th[lo];
    x(r, 1) = w[k];
    x(r, 2) = -(qf[k] - qf[lo]);
    x(r, 3) = -dq[k];
    x(r, 4) = 1.0;
    y(r) = tf[k];
  }
  const Lsq l = least_squares(x, y, inflation_for(T));
  const double A = l.beta(0), C = l.beta(2);
  f.spring = est(l, 0);
  f.stiffness = est(l, 2);
  f.damping = est(l, 3);
  const double nr = C / A;
  const double var =
      nr * nr * (l.cov(2, 2) / (C * C) + l.cov(0, 0) / (A * A) - 2.0 * l.cov(0, 2) / (A * C));
  f.gear_ratio = {nr, std::sqrt(std::max(0.0, var))};
  if (A <= 0 || C <= 0) {
    f.problem = "the free fit gives a non-positive stiffness: check the encoder directions";
  } else if (f.gear_ratio.relative() > 0.02) {
    f.problem = fmt("the gear ratio is not determined by the encoders (%.4g +- %.2g)", nr,
                    f.gear_ratio.sigma);
  }
  return f;
}

Identification combine(const RestFit& rest, const LockedFit& locked, const FreeFit* free,
                       const SensorScales& scales) {
  Identification id;
  id.rest = rest;
  id.locked = locked;
  if (free != nullptr) id.free = *free;
  if (!rest.problem.empty()) id.problems.push_back("rest: " + rest.problem);
  if (!locked.problem.empty()) id.problems.push_back("locked: " + locked.problem);
  if (free != nullptr && !free->problem.empty()) id.problems.push_back("free: " + free->problem);
  // Both records see the spring: g ks directly in the free one, g ks / n in the locked one. They
  // disagree when the free record is another joint's (or the fixture slipped).
  if (free != nullptr && id.problems.empty()) {
    const double ratio = locked.spring.value * free->gear_ratio.value / free->stiffness.value;
    if (!(std::fabs(ratio - 1.0) <= std::max(0.15, 3.0 * free->stiffness.relative()))) {
      id.problems.push_back(
          fmt("the free record's stiffness (g ks %.4g Nm/rad) is not the locked record's (%.4g): "
              "are they of one joint?",
              free->stiffness.value, locked.spring.value * free->gear_ratio.value));
    }
  }
  if (!id.problems.empty()) return id;
  IdentifiedModel& m = id.model;
  m.period_s = scales.period_s;
  m.max_motor_torque_nm = scales.max_motor_torque_nm;
  const double gn = 1.0 / locked.inv_gain_gear.value;
  const double gn_rel = locked.inv_gain_gear.relative();
  double nr = gn, n_rel = gn_rel, g = 1.0, g_rel = 0.0;
  if (free != nullptr) {
    nr = free->gear_ratio.value;
    n_rel = free->gear_ratio.relative();
    g = gn / nr;
    g_rel = std::hypot(gn_rel, n_rel);
    m.gear_ratio_from_encoders = true;
  }
  m.gear_ratio = {nr, nr * n_rel};
  m.torque_gain = {g, g * g_rel};
  const double ks = locked.spring.value * nr / g;
  m.joint_stiffness_nm_per_rad = {ks, ks * std::hypot(locked.spring.relative(), g_rel, n_rel)};
  const double kd = locked.spring_damping.value * nr / g;
  m.joint_damping_nm_s_per_rad = {
      kd, std::fabs(kd) * std::hypot(locked.spring_damping.relative(), g_rel, n_rel)};
  m.motor_inertia_kg_m2 = locked.inertia;
  m.motor_damping_nm_s_per_rad = locked.damping;
  m.coulomb_nm = locked.coulomb;
  m.delay_s = {locked.delay_ticks.value * scales.period_s,
               locked.delay_ticks.sigma * scales.period_s};
  m.torque_offset_nm = rest.offset_nm;
  m.torque_noise_nm = rest.noise_nm;
  if (kd <= 0) id.problems.push_back("the joint damping came out non-positive");
  // A joint with (almost) no Coulomb friction fits a value near zero of either sign: zero within
  // three sigma, or within 0.5 mNm, is zero; beyond that the fit is wrong. The floor because the
  // least-squares sigma takes the residuals as white, which they are not (the noise goes round
  // the loop), so it is optimistic: a frictionless SIL joint fitted -3.3 sigma, -0.1 mNm. 0.5 mNm
  // is under a tenth of the paper's Coulomb friction (6.4 mNm) and 0.2 % of the 0.3 Nm drive.
  constexpr double kCoulombZeroFloorNm = 5e-4;
  if (m.coulomb_nm.value < 0 &&
      m.coulomb_nm.value >= -std::max(3.0 * m.coulomb_nm.sigma, kCoulombZeroFloorNm)) {
    m.coulomb_nm.value = 0;
  } else if (m.coulomb_nm.value < 0) {
    id.problems.push_back(fmt("the Coulomb friction came out negative (%.3g +- %.2g Nm)",
                              m.coulomb_nm.value, m.coulomb_nm.sigma));
  }
  return id;
}

double Multisine::operator()(double t) const {
  double v = 0;
  for (size_t i = 0; i < freq_hz.size(); ++i)
    v += std::sin(2 * kPi * freq_hz[i] * t + phase_rad[i]);
  return scale * v;
}

Multisine make_multisine(double f_lo, double f_hi, int lines, double period_s, double peak) {
  Multisine m;
  m.period_s = period_s;
  const double f0 = 1.0 / period_s;
  std::vector<long> harmonics;
  for (int i = 0; i < lines; ++i) {
    const double f =
        lines > 1 ? f_lo * std::pow(f_hi / f_lo, static_cast<double>(i) / (lines - 1)) : f_lo;
    const long h = std::max(1L, std::lround(f / f0));
    if (harmonics.empty() || harmonics.back() != h) harmonics.push_back(h);
  }
  const auto count = static_cast<double>(harmonics.size());
  for (size_t i = 0; i < harmonics.size(); ++i) {
    const auto k = static_cast<double>(i + 1);
    m.freq_hz.push_back(static_cast<double>(harmonics[i]) * f0);
    m.phase_rad.push_back(-kPi * k * (k - 1) / count);  // Schroeder: low crest factor
  }
  double max = 0;
  for (double t = 0; t < period_s; t += 1e-4) max = std::max(max, std::fabs(m(t)));
  m.scale = max > 0 ? peak / max : 0;
  return m;
}

std::vector<double> filtfilt_lowpass(const std::vector<double>& x, double cutoff_hz,
                                     double period_s) {
  const double k = std::tan(kPi * cutoff_hz * period_s);
  const double q = std::sqrt(2.0);
  const double norm = 1.0 / (1.0 + q * k + k * k);
  const double b0 = k * k * norm, b1 = 2 * b0, b2 = b0;
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - q * k + k * k) * norm;
  std::vector<double> y(x.size());
  const auto pass = [&](auto begin, auto end, auto out) {
    if (begin == end) return;
    const double x0 = *begin;  // start in the steady state of the first sample
    double z1 = (b1 + b2 - a1 - a2) * x0, z2 = (b2 - a2) * x0;
    for (auto it = begin; it != end; ++it, ++out) {
      const double v = *it;
      const double o = b0 * v + z1;
      z1 = b1 * v - a1 * o + z2;
      z2 = b2 * v - a2 * o;
      *out = o;
    }
  };
  pass(x.begin(), x.end(), y.begin());
  std::vector<double> r(x.size());
  pass(y.rbegin(), y.rend(), r.rbegin());
  return r;
}

std::vector<double> central_difference(const std::vector<double>& x, double period_s) {
  std::vector<double> d(x.size(), 0.0);
  if (x.size() < 3) return d;
  for (size_t i = 1; i + 1 < x.size(); ++i) d[i] = (x[i + 1] - x[i - 1]) / (2 * period_s);
  d.front() = d[1];
  d.back() = d[x.size() - 2];
  return d;
}

}  // namespace tjc::commission
