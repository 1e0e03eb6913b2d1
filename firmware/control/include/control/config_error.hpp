// Configuration errors as values: which field, what it was, what would have been accepted.
// No heap and no exceptions, so the same type serves on the MCU and on the host.
#pragma once

namespace tjc::control {

struct ConfigError {
  const char* field = nullptr;    // dotted path, e.g. "dob.filter_time_constant_s"
  const char* allowed = nullptr;  // the accepted range or values, for the user to act on
  double value = 0.0;             // what was given

  constexpr explicit operator bool() const noexcept { return field != nullptr; }
};

// The usual check: a finite number inside [lo, hi]. Returns an empty error when it passes.
constexpr ConfigError check_range(const char* field, double value, double lo, double hi,
                                  const char* allowed) noexcept {
  const bool finite = value == value && value - value == 0.0;
  if (!finite || value < lo || value > hi) return ConfigError{field, allowed, value};
  return {};
}

}  // namespace tjc::control
