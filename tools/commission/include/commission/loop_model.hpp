// The torque loop as the firmware runs it, linearised: the locked joint sampled with the drive's
// zero-order hold and delay, the PI exactly as control/pi_controller.hpp sums it, and the DOB's
// two branches with the coefficients control/cascade_design.hpp gives the firmware. Built as one
// discrete state space (by probing a linear tick), so stability is the eigenvalues and every
// response (loop gain, sensitivity, closed loop, step) comes from the same matrices.
#pragma once

#include <complex>
#include <vector>

#include "control/cascade_design.hpp"
#include "control/friction_compensator.hpp"

namespace tjc::commission {

struct LoopPlant {
  double motor_inertia_kg_m2 = 33.3e-7;
  double motor_damping_nm_s_per_rad = 3.14e-5;  // bm + viscous friction
  double stiffness_nm_per_rad = 52.846;
  double damping_nm_s_per_rad = 1.312;
  double gear_ratio = 100;
  int drive_delay_ticks = 1;  // whole ticks between the command and the hold
  double period_s = 1e-3;
  double motor_rad_per_count = 2 * 3.14159265358979323846 / 16384;
};

struct LoopController {
  double kp = 0.0109;
  double ki = 1.04;
  bool dob = true;
  double nominal_inertia_kg_m2 = 33.3e-7;
  double nominal_damping_nm_s_per_rad = 1.14e-5;
  double filter_time_constant_s = 0.003;
  control::BinomialQShape q_shape{};
  // The friction feed-forward beside the DOB (control::FrictionFeedforward), its Coulomb term
  // `friction_ff_scale` x the identified one. It acts from the reference, outside the loop this
  // model linearises (and it is a friction term, which the model does not know): analyse() ignores
  // it, the SIL choice (commission::choose_on_sil) scores it.
  bool friction_ff = false;
  double friction_ff_scale = 1.0;
  double friction_ff_band_rad_s = 5.0;
  // The reference feed-forward (2-DOF, control::ReferenceFeedforward): the prefilter's tf and the
  // firmware's spring model (the identified one; the plant may differ from it). It is in the
  // model: the margins and the sensitivity (the loop broken at the command) do not depend on it,
  // the closed loop, the bandwidth and the step do.
  bool reference_ff = false;
  double prefilter_s = 0.002;
  control::SpringGear reference_spring{};
};

struct LoopAnalysis {
  bool stable = false;
  double spectral_radius = 0;
  double phase_margin_deg = 0;  // the smallest over the gain crossings (180 with none)
  double gain_margin_db = 0;    // the smallest over the phase crossings (inf with none)
  double sensitivity_peak_db = 0;
  double closed_loop_peak_db = 0;  // max |T| (tau / tau_ref)
  double bandwidth_hz = 0;         // first frequency where |T| < -3 dB
  double overshoot_pct = 0;        // linear step response
  // RMS of the true torque per RMS of white torque-sensor noise (the feedback's complementary
  // sensitivity, by Parseval): what the loop puts of the sensor's noise on the joint.
  double noise_gain = 0;
};

LoopAnalysis analyse(const LoopPlant& plant, const LoopController& controller);

// The closed loop tau / tau_ref and the loop gain L (broken at the motor command) at f_hz.
struct LoopPoint {
  double f_hz;
  std::complex<double> closed_loop, loop_gain;
};
std::vector<LoopPoint> loop_response(const LoopPlant& plant, const LoopController& controller,
                                     const std::vector<double>& f_hz);

// The locked plant's tau / u (motor torque to joint torque) in continuous time, at f_hz.
std::complex<double> plant_response(const LoopPlant& plant, double f_hz);

// The highest frequency at which the drive's torque limit still lets the joint torque reach
// `amplitude_nm` / sqrt(2) (the -3 dB point of a sine of that amplitude): the bandwidth no
// controller can exceed at that amplitude.
double torque_limited_bandwidth_hz(const LoopPlant& plant, double amplitude_nm,
                                   double max_motor_torque_nm);

}  // namespace tjc::commission
