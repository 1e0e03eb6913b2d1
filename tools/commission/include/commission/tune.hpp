// Torque-loop design from an identified model: a search over the existing parameters (PI gains,
// the DOB's nominal model, Q's order and time constant) on the discrete loop model, with the
// identified delay in the loop, robust over a range of the plant's inertia and stiffness.
#pragma once

#include <string>
#include <vector>

#include "app/joint_config.hpp"
#include "commission/identify.hpp"
#include "commission/loop_model.hpp"

namespace tjc::commission {

struct TuneOptions {
  double bandwidth_hz = 0;  // 0: the robust default (the highest bandwidth meeting every bound)
  double min_phase_margin_deg = 45;
  double min_gain_margin_db = 6;
  double max_sensitivity_db = 6;
  double max_closed_loop_peak_db = 2.5;  // nominal
  double max_overshoot_pct = 15;         // nominal, linear step
  double inertia_range = 0.5;            // robust over Jm (1 +- this)
  double stiffness_range = 0.3;          // and ks (1 +- this)
  // Also design 2-DOF controllers (control::ReferenceFeedforward): every feedback meeting the
  // margins with each prefilter, the closed-loop bounds on the 2-DOF response.
  bool reference_feedforward = true;
  double max_robust_two_dof_overshoot_pct = 25;  // linear, Jm or ks +-30 %
  bool coarse = false;  // a grid ~30x smaller (the tests, under the sanitizers too)
};

struct Design {
  LoopController controller;
  LoopAnalysis nominal;
  LoopAnalysis worst;  // the worst margins, sensitivity and overshoot over the robust corners
};

struct TuneResult {
  bool ok = false;
  Design design;
  std::string failure;  // which bound no design meets (empty when ok)
  std::string note;     // e.g. the target bandwidth was not reached
  int evaluated = 0;
  std::vector<Design> feasible;   // every design meeting the bounds, the best (by score) first
  std::vector<Design> two_dof;    // the same with the reference feed-forward, the quietest first
  double sil_overshoot_pct = -1;  // the chosen design's worst step on the identified SIL joint
};

LoopPlant loop_plant_of(const IdentifiedModel& m, const SensorScales& scales);
// A DOB design with the friction feed-forward's settings to try in the SIL (the linear bounds
// hold for each unchanged: the feed-forward is outside the loop); empty for a design without
// the DOB.
std::vector<LoopController> friction_feedforward_variants(const LoopController& dob_design);
// The 2-DOF variants of a feedback design: the prefilter's tf, the spring model the identified one.
std::vector<LoopController> reference_feedforward_variants(const LoopController& feedback,
                                                           const IdentifiedModel& m);
TuneResult tune(const IdentifiedModel& model, const SensorScales& scales, const TuneOptions& o);

// The firmware configuration for the design: `base` (limits, safety, PD) with the PI, the DOB,
// the torque sensor's calibration, the fault model and thresholds from the model.
app::JointConfig tuned_joint_config(const app::JointConfig& base, const IdentifiedModel& m,
                                    const SensorScales& scales, const Design& d);

}  // namespace tjc::commission
