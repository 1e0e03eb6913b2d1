// The safeguarded Newton loop of FastFriction::solve_implicit(), out of line: it runs only when
// the inline first iteration did not converge (leaving standstill, large jumps).

#include "sim_hal/friction_model.hpp"

#include <cmath>

namespace tjc::sim {

double FastFriction::solve_newton(double target, double beta, double start, WarmStart& warm) const {
  const double reach = beta * (coulomb_nm_ + stribeck_nm_);
  double lo = target - reach;
  double hi = target + reach;
  double v = start;
  double inverse_derivative = 0.0;
  for (int i = 0; i < kMaxIterations; ++i) {
    const Residual res = residual(v, target, beta);
    inverse_derivative = res.derivative > 0.0 ? res.scale / res.derivative : 0.0;
    if (res.value == 0.0) break;
    (res.value > 0.0 ? hi : lo) = v;
    double next = v - res.value / res.derivative;
    if (!(res.derivative > 0.0) || !(next >= lo && next <= hi)) next = 0.5 * (lo + hi);
    const double change = next - v;
    v = next;
    if (std::fabs(change) <= newton_tolerance_) break;
  }
  warm = {v, target, inverse_derivative};
  return v;
}

}  // namespace tjc::sim
