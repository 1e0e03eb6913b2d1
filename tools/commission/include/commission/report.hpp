// The commissioning outputs: the identified model as TOML (read back by `jointctl tune`), the
// tuned firmware side as a joint_sil configuration, the Markdown report and a JSON summary.
#pragma once

#include <string>

#include "commission/commission.hpp"

namespace tjc::commission {

std::string model_to_toml(const IdentifiedModel& m);
// Empty on success, else what is wrong (key, value) in `file`.
std::string model_from_toml(const std::string& text, const std::string& file, IdentifiedModel* m);

// The free-link run's fit (`jointctl identify --link free`: DIR/free.toml), for a later locked
// run's --free. from_toml: empty on success, else what is wrong in `file`.
std::string free_to_toml(const FreeFit& f);
std::string free_from_toml(const std::string& text, const std::string& file, FreeFit* f);

// `like`: the SIL configuration the tuned one is based on (sensors, limits, PD gains). The
// result loads with `joint_sil --config`; its plant is the identified joint.
std::string tuned_to_toml(const sil::SilConfig& like, const IdentifiedModel& m, const Design& d);

std::string report_markdown(const CommissionResult& c);
std::string summary_json(const CommissionResult& c);

// Writes DIR/model.toml, DIR/tuned.toml, DIR/report.md, DIR/summary.json (DIR must exist).
// Empty on success, else the first write error.
std::string write_report(const std::string& dir, const sil::SilConfig& like,
                         const CommissionResult& c);

}  // namespace tjc::commission
