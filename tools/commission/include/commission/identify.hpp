// Identification of the flexible joint from its raw tick stream (what the raw_tick messages
// carry): least-squares fits with their covariance, and the reasons a record cannot be fitted.
//
// The model (PAPER.md Eq. 2-3, motor side, link locked or free):
//   u(t - d) = Jm th'' + b th' + tau / n + Fc sign(th')            (motor; b = bm + viscous)
//   tau_s    = g (ks (th / n - q) + kd (th' / n - q')) + offset    (the sensor reads tau_s)
// th, q from the encoders' counts, u the drive's reply. The sensor's gain g and the gear ratio n
// are confounded in the motor equation (it sees tau_s / (g n)); the free-link record separates
// them: its spring fit gives g ks / n and g ks, so n = (g ks) / (g ks / n) from the encoder counts
// alone, and then g from the motor equation.
#pragma once

#include <complex>
#include <cstdint>
#include <string>
#include <vector>

#include "commission/experiment.hpp"

namespace tjc::commission {

struct Estimate {
  double value = 0;
  double sigma = 0;  // one standard deviation
  double relative() const { return value != 0 ? sigma / std::abs(value) : 1e300; }
};

// How the raw codes scale (the sensors' resolutions: board constants, not identified).
struct SensorScales {
  double period_s = 1e-3;
  double motor_counts_per_rev = 16384;
  uint32_t link_counts_per_rev = 1u << 19;
  double torque_nm_per_code = 50.0 / 32768.0;  // the converter's ideal scale
  double max_motor_torque_nm = 0.3;            // the drive's limit (saturation check)
};

// The raw stream in SI, the counters unwrapped.
struct Signals {
  double period_s = 1e-3;
  std::vector<double> theta;  // motor angle (rad)
  std::vector<double> q;      // link angle (rad)
  std::vector<double> tau;    // torque sensor, ideal scale, uncalibrated (Nm)
  std::vector<double> u;      // drive reply (Nm motor)
  std::vector<double> command;
  size_t saturated = 0;  // ticks at the drive's limit
  size_t disabled = 0;   // ticks with the drive off
};
Signals to_signals(const std::vector<RawTick>& ticks, const SensorScales& scales);

// Drive off, joint at rest: the torque sensor's offset and noise.
struct RestFit {
  Estimate offset_nm;
  double noise_nm = 0;  // std dev of the reading
  double drift_nm = 0;  // |mean of the last quarter - mean of the first|
  std::string problem;  // empty when usable
};
RestFit fit_rest(const Signals& s);

struct LockedFit {
  Estimate inertia;         // Jm (kg m^2)
  Estimate damping;         // b = bm + viscous friction (Nm s/rad)
  Estimate inv_gain_gear;   // 1 / (g n)
  Estimate coulomb;         // Fc (Nm)
  Estimate delay_ticks;     // d: effective delay of the motor torque (ticks, ZOH included)
  Estimate spring;          // g ks / n (Nm/rad motor)
  Estimate spring_damping;  // g kd / n
  double motor_residual_rms_nm = 0;
  double motor_fit_r2 = 0;
  double spring_residual_rms_nm = 0;
  // The spectra at the excitation's lines (the report's measured frequency response).
  std::vector<double> lines_hz;
  std::vector<std::complex<double>> theta, tau, u;
  // The last whole period in the time domain: the drive's torque as measured and as the fitted
  // motor equation gives it from the measured motion and torque (the report's time-domain plot).
  std::vector<double> period_time_s, period_u_nm, period_model_nm;
  std::string problem;
};
struct Multisine;
// Fitted in the frequency domain at the excitation's lines, over whole periods after the first:
// the derivatives are exact (j w), the drive's zero-order hold is sinc(w T / 2), the delay is
// searched. `offset_nm`: the rest fit's offset, removed from the sensor first.
LockedFit fit_locked(const Signals& s, double offset_nm, const Multisine& excitation);

struct FreeFit {
  Estimate gear_ratio;  // n, from the encoder counts
  Estimate spring;      // g ks / n
  Estimate stiffness;   // g ks
  Estimate damping;     // g kd
  double link_range_rad = 0;
  std::string problem;
};
FreeFit fit_free(const Signals& s, double offset_nm);

// The identified joint, in the firmware's terms.
struct IdentifiedModel {
  Estimate motor_inertia_kg_m2;
  Estimate motor_damping_nm_s_per_rad;  // bm + viscous friction
  Estimate joint_stiffness_nm_per_rad;
  Estimate joint_damping_nm_s_per_rad;
  Estimate gear_ratio;
  Estimate coulomb_nm;
  Estimate delay_s;           // effective loop delay (drive + ZOH)
  Estimate torque_offset_nm;  // sensor reading at zero torque
  Estimate torque_gain;       // sensor reads g * tau (1 + gain error)
  double torque_noise_nm = 0;
  double max_motor_torque_nm = 0.3;
  double period_s = 1e-3;
  bool gear_ratio_from_encoders = false;  // a free-link record gave n (else g is taken as 1)
};

struct Identification {
  IdentifiedModel model;
  RestFit rest;
  LockedFit locked;
  FreeFit free;
  std::vector<std::string> problems;  // why the model is not usable (empty: it is)
  bool ok() const { return problems.empty(); }
};
// Combines the fits; `free` may be absent (has_free false): n then comes from the motor equation
// with g = 1.
Identification combine(const RestFit& rest, const LockedFit& locked, const FreeFit* free,
                       const SensorScales& scales);

// The excitation: a Schroeder-phased multisine, periodic over period_s, `lines` frequencies
// log-spaced on the period's harmonics in [f_lo, f_hi], scaled to peak exactly `peak`.
struct Multisine {
  double period_s = 1.0;
  std::vector<double> freq_hz;
  std::vector<double> phase_rad;
  double scale = 1.0;
  double operator()(double t) const;
};
Multisine make_multisine(double f_lo_hz, double f_hi_hz, int lines, double period_s, double peak);

// Zero-phase low-pass (2nd-order Butterworth, forward and backward) and central differences.
std::vector<double> filtfilt_lowpass(const std::vector<double>& x, double cutoff_hz,
                                     double period_s);
std::vector<double> central_difference(const std::vector<double>& x, double period_s);

}  // namespace tjc::commission
