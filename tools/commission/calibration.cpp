#include "calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tjc::commission {

namespace {

double mean(std::span<const double> v) {
  double s = 0;
  for (const double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

std::string format(const char* fmt, double a, double b) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b);
  return buf;
}

}  // namespace

RestResult judge_rest(const RestRecord& r, const RestLimits& limits) {
  RestResult out;
  out.samples = r.torque_nm.size();
  if (out.samples < limits.min_samples || r.link_angle_rad.size() != out.samples ||
      r.link_velocity_rad_s.size() != out.samples) {
    out.error = "too little telemetry at rest (" + std::to_string(out.samples) + " samples, " +
                std::to_string(limits.min_samples) +
                " needed): is the joint sending telemetry_fast?";
    return out;
  }
  for (const double v : r.torque_nm) {
    if (!std::isfinite(v)) {
      out.error = "a non-finite torque reading at rest";
      return out;
    }
  }
  out.torque_mean_nm = mean(r.torque_nm);
  double var = 0;
  for (const double v : r.torque_nm) var += (v - out.torque_mean_nm) * (v - out.torque_mean_nm);
  out.torque_std_nm = std::sqrt(var / static_cast<double>(out.samples - 1));
  const std::size_t half = out.samples / 2;
  out.torque_drift_nm = mean(r.torque_nm.subspan(half)) - mean(r.torque_nm.subspan(0, half));
  out.link_mean_rad = mean(r.link_angle_rad);
  const auto [lo, hi] = std::minmax_element(r.link_angle_rad.begin(), r.link_angle_rad.end());
  out.link_span_rad = *hi - *lo;
  for (const double v : r.link_velocity_rad_s) {
    out.link_velocity_peak_rad_s = std::max(out.link_velocity_peak_rad_s, std::fabs(v));
  }
  if (out.link_span_rad > limits.max_link_motion_rad ||
      out.link_velocity_peak_rad_s > limits.max_link_velocity_rad_s) {
    out.error = format(
        "the joint is not at rest: the link moved %.3g rad (peak velocity %.3g rad/s); let it "
        "settle with the drive off",
        out.link_span_rad, out.link_velocity_peak_rad_s);
  } else if (out.torque_std_nm > limits.max_noise_nm) {
    out.error = format(
        "the torque sensor is too noisy at rest: %.3g Nm standard deviation (at "
        "most %.3g Nm)",
        out.torque_std_nm, limits.max_noise_nm);
  } else if (std::fabs(out.torque_drift_nm) > limits.max_drift_nm) {
    out.error = format(
        "the torque sensor drifts at rest: its mean moved %.3g Nm in the window "
        "(at most %.3g Nm); let it warm up and settle",
        out.torque_drift_nm, limits.max_drift_nm);
  }
  return out;
}

ZeroResult zeros_from_rest(const RestResult& rest, const SensorCalibration& now,
                           bool set_link_zero) {
  ZeroResult z;
  // torque = sign (code - offset) nm_per_code: the offset that reads the mean as 0.
  const double sign = now.torque_inverted ? -1.0 : 1.0;
  const double code =
      static_cast<double>(now.offset_code) + sign * rest.torque_mean_nm / now.nm_per_code;
  if (!std::isfinite(code) || std::fabs(code) > 8388607.0) {
    z.error = format(
        "the torque offset comes out at code %.0f, outside the parameter's range "
        "(|code| <= %.0f)",
        code, 8388607.0);
    return z;
  }
  z.offset_code = static_cast<int32_t>(std::lround(code));
  // q = angle - offset: the offset that reads the rest angle as 0.
  z.link_zero_offset_rad = now.link_zero_offset_rad;
  if (set_link_zero) {
    z.link_zero_offset_rad = now.link_zero_offset_rad + rest.link_mean_rad;
    if (std::fabs(z.link_zero_offset_rad) > 3.2) {
      z.error = format(
          "the link zero comes out at %.4g rad, outside the parameter's range "
          "(|offset| <= %.2g rad)",
          z.link_zero_offset_rad, 3.2);
    }
  }
  return z;
}

DirectionResult judge_directions(const PulseDeltas& d, bool motor_inverted, bool link_inverted,
                                 bool torque_inverted, const PulseLimits& limits) {
  DirectionResult out;
  std::string still, wrong;
  const auto judge = [&](double delta, double min, bool inverted, const char* what,
                         const char* parameter, std::optional<bool>& ok) {
    if (!std::isfinite(delta) || std::fabs(delta) < min) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "%s%s moved %.3g (at least %.3g needed to tell)",
                    still.empty() ? "" : "; ", what, delta, min);
      still += buf;
      return;
    }
    ok = delta > 0;
    if (!*ok) {
      wrong += std::string(wrong.empty() ? "" : "; ") + what +
               " runs against the drive's torque: set " + parameter + " = " +
               (inverted ? "false" : "true");
    }
  };
  judge(d.motor_angle_rad, limits.min_motor_rad, motor_inverted, "the motor encoder",
        "motor_encoder_inverted", out.motor_ok);
  if (!limits.link_locked) {
    judge(d.link_angle_rad, limits.min_link_rad, link_inverted, "the link encoder",
          "link_encoder_inverted", out.link_ok);
  }
  judge(d.joint_torque_nm, limits.min_torque_nm, torque_inverted, "the torque sensor",
        "torque_sensor_inverted", out.torque_ok);
  if (!wrong.empty()) {
    out.error = "directions disagree: " + wrong;
  } else if (!still.empty()) {
    out.error = "the pulse moved too little to tell the directions (" + still +
                "): is the link blocked or the drive off? try a larger --pulse";
  }
  return out;
}

}  // namespace tjc::commission
