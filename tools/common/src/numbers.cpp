#include "tool_common/numbers.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace tjc::tools {

namespace {

std::string format_bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::string check_number(const std::string& text, double lo, double hi) {
  const std::string range = "[" + format_bound(lo) + ", " + format_bound(hi) + "]";
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || *end != '\0') {
    return "'" + text + "' is not a number (want one in " + range + ")";
  }
  if (!std::isfinite(v) || errno == ERANGE) {
    return "'" + text + "' is not a finite number (want one in " + range + ")";
  }
  if (v < lo || v > hi) return "'" + text + "' is outside " + range;
  return {};
}

CLI::Validator finite_range(double lo, double hi) {
  return CLI::Validator([lo, hi](std::string& text) { return check_number(text, lo, hi); },
                        "FINITE in [" + format_bound(lo) + ", " + format_bound(hi) + "]");
}

}  // namespace tjc::tools
