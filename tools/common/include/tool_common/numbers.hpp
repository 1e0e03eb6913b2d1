// One check for every number on every command line: finite (no nan, inf) and inside the option's
// range. CLI11's Range lets NaN through (every comparison with it is false); this does not.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace tjc::tools {

// Empty when `text` is a finite number in [lo, hi]; else why not ("nan is not a finite
// number", "1e9 is outside [0, 3600]").
std::string check_number(const std::string& text, double lo, double hi);

// A CLI11 validator for check_number; CLI11 prefixes the option's name to the message.
CLI::Validator finite_range(double lo, double hi);

}  // namespace tjc::tools
