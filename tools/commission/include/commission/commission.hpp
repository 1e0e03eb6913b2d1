// The commissioning flow on the in-process SIL: calibrate (rest) -> identify (locked and free
// multisines) -> tune -> verify, from the firmware's paper defaults, against a simulated joint
// that need not be the paper's. Nothing is written to the joint unless every step succeeds; the
// joint is left disabled after every experiment.
#pragma once

#include <string>
#include <vector>

#include "commission/identify.hpp"
#include "commission/tune.hpp"

namespace tjc::commission {

// What the firmware runs during identification: no compensation, a soft PI (stable on any joint
// in the commissioning range), the model-based fault checks off (the model is what is measured).
app::JointConfig identification_config(const app::JointConfig& base);

struct IdentifyRun {
  Identification id;
  std::vector<std::string> log;  // what each experiment did (amplitudes, retries, aborts)
};
IdentifyRun identify_on_sil(const sil::SilConfig& truth, const app::JointConfig& firmware,
                            const SensorScales& scales, bool free_link);

// Locked-link checks of a firmware configuration against the true joint.
struct Verification {
  double overshoot_pct[3] = {0, 0, 0};         // steps of 0.2, 2, 5 Nm: the ensemble average's
  double single_overshoot_pct[3] = {0, 0, 0};  // the same steps' first record alone
  double bandwidth_hz[3] = {0, 0, 0};          // at 0.5, 0.2, 2 Nm amplitude
  double peak_db = 0;                          // the largest closed-loop gain seen in those sweeps
  double paper_rms_nm = 0;                     // the paper's sine, tau_ref - tau_true
  int scenario_faults = 0;                     // of the six SIL scenarios, how many faulted
  std::string faulted;                         // their names
  double robust_overshoot_pct = 0;             // worst 2 Nm step with Jm, ks +-30 %
  bool robust_stable = true;
};
struct VerifyOptions {
  bool bandwidth = true;
  bool scenarios = true;
  bool robustness = true;
};
Verification verify(const sil::SilConfig& truth, const app::JointConfig& firmware,
                    const VerifyOptions& options = {});
// A locked torque step's overshoot (% of the step). With sensor noise one record's peak is the
// step response's plus the noise's largest excursion over the record (docs/CONTROL.md): the step
// response is the ensemble average of `records` steps with different noise seeds, the overshoot
// its peak; single_pct is the first record's peak alone (the measurement before the ensemble).
struct StepOvershoot {
  double ensemble_pct = 0;
  double single_pct = 0;
};
inline constexpr int kStepRecords = 8;
StepOvershoot step_overshoot(const sil::SilConfig& truth, const app::JointConfig& fw,
                             double step_nm, int records);
// step_overshoot(...).ensemble_pct with kStepRecords records.
double step_overshoot_pct(const sil::SilConfig& truth, const app::JointConfig& fw, double step_nm);
// One sine's gain (tau_true / reference).
// The paper's experiment (position mode, free link): RMS of tau_ref - tau_true from t = 1 s.
double paper_rms_nm(const sil::SilConfig& truth, const app::JointConfig& fw);
double sine_gain(const sil::SilConfig& truth, const app::JointConfig& fw, double amplitude_nm,
                 double f_hz);

struct CommissionResult {
  IdentifyRun identify;
  TuneResult tune;
  app::JointConfig tuned{};
  Verification verification;
  std::vector<std::string> problems;  // empty: commissioned
  bool ok() const { return problems.empty(); }
};
// `firmware`: the joint's configuration before commissioning (the paper defaults).
CommissionResult commission_on_sil(const sil::SilConfig& truth, const app::JointConfig& firmware,
                                   const TuneOptions& tune_options,
                                   const VerifyOptions& verify_options);

SensorScales scales_of(const sil::SilConfig& c);

// The linear model knows no friction: among t's feasible designs (the best of each compensation)
// choose the one whose steps and small-amplitude gains are best in the SIL on `identified` (the
// identified joint). Sets t->design and t->sil_overshoot_pct.
void choose_on_sil(const sil::SilConfig& identified, const app::JointConfig& firmware,
                   const IdentifiedModel& model, const SensorScales& scales, TuneResult* t);

// The SIL joint the identified model describes (the other fields from `like`): what tune checks
// its designs on, and what the report's predictions come from.
sil::SilConfig identified_joint(const sil::SilConfig& like, const IdentifiedModel& m);

}  // namespace tjc::commission
