// Configuration-time half of control/reference_feedforward.hpp: validation and the coefficients.
#include "control/reference_feedforward.hpp"

#include <cmath>

namespace tjc::control {

ConfigError validate(const ReferenceFeedforwardConfig& c, double period_s) noexcept {
  // Faster than a period the prefilter's derivative (x1 - x2) / tf is one sample's jump.
  return check_range("reference_ff.prefilter_time_constant_s", c.prefilter_time_constant_s,
                     period_s, 1.0, "control period..1 s");
}

ConfigError validate_reference_spring(const SpringGear& spring, double period_s) noexcept {
  const double spring_s = spring.damping_nm_s_per_rad / spring.stiffness_nm_per_rad;
  if (!(spring_s >= 2.0 * period_s)) {
    return {"model.damping_nm_s_per_rad",
            "with reference_ff: kd / ks of at least two control periods", spring_s};
  }
  return {};
}

ReferenceFeedforwardDesign design_reference_feedforward(const ReferenceFeedforwardConfig& c,
                                                        double jm, double bm,
                                                        const SpringGear& spring,
                                                        double period_s) noexcept {
  ReferenceFeedforwardDesign d;
  const double tf = c.prefilter_time_constant_s;
  const double n = spring.gear_ratio, ks = spring.stiffness_nm_per_rad;
  const double kd = spring.damping_nm_s_per_rad;
  d.prefilter_gain = 1.0 - std::exp(-period_s / tf);
  d.spring_gain = 1.0 - std::exp(-period_s * ks / kd);
  const double b = d.prefilter_gain, bz = d.spring_gain, T = period_s;
  d.rate = jm * n * b / (T * kd);
  d.inverse_gear = 1.0 / n;
  d.spring = n * bz * (bm - jm * ks / kd) / (T * ks);
  d.link_velocity = bm * n;
  d.link_acceleration = jm * n * b / T;
  d.deflection_velocity = n * bz / (T * ks);
  d.gear = n;
  return d;
}

}  // namespace tjc::control
