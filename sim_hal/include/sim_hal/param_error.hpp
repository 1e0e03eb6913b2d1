#pragma once
// One way to report a bad configuration value, shared by every sim_hal params struct.

#include <string>
#include <vector>

namespace tjc::sim {

// A parameter that is out of its allowed range: which one, the value given, and what is allowed,
// so the message can be shown to a user as is.
struct ParamError {
  std::string field;    // dotted path, e.g. "friction.coulomb_nm"
  double value = 0.0;   // the offending value
  std::string allowed;  // e.g. "> 0 and finite"
};

using ParamErrors = std::vector<ParamError>;

}  // namespace tjc::sim
