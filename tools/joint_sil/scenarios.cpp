#include "scenarios.hpp"

#include <cmath>

namespace tjc::sil {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

const std::vector<ScenarioInfo>& scenarios() {
  static const std::vector<ScenarioInfo> list = {
      {"paper", "the paper's experiment: q_r = 0.5 sin(2 pi 0.5 t) rad -> PD -> torque loop", 10.0,
       app::ControlMode::position, StepSignal::none, 0, 0, 1.0},
      {"position-step", "q_r steps 0 -> 0.5 rad at t = 0.5 s", 3.0, app::ControlMode::position,
       StepSignal::link_angle, 0.5, 0.5, 0.0},
      {"torque-step", "tau_r steps 0 -> 5 Nm at t = 0.5 s", 2.0, app::ControlMode::torque,
       StepSignal::joint_torque, 0.5, 5.0, 0.0},
      {"torque-sine", "tau_r = 3 sin(2 pi 2 t) Nm", 3.0, app::ControlMode::torque, StepSignal::none,
       0, 0, 0.5},
      {"torque-chirp", "tau_r = 2 sin(phase), frequency sweeping 2 -> 30 Hz (logarithmic)", 10.0,
       app::ControlMode::torque, StepSignal::none, 0, 0, 0.0},
      {"disturbance-step", "hold q = 0 while a 0.02 Nm motor-side disturbance steps in at t = 1 s",
       3.0, app::ControlMode::position, StepSignal::none, 0, 0, 0.5},
  };
  return list;
}

std::optional<ScenarioInfo> find_scenario(const std::string& name) {
  for (const ScenarioInfo& s : scenarios()) {
    if (s.name == name) return s;
  }
  return std::nullopt;
}

Reference reference_at(const ScenarioInfo& s, double t, double duration) {
  Reference r;
  if (s.name == "paper") {
    r.angle_rad = 0.5 * std::sin(2 * kPi * 0.5 * t);
    r.velocity_rad_s = 0.5 * 2 * kPi * 0.5 * std::cos(2 * kPi * 0.5 * t);
  } else if (s.name == "position-step" || s.name == "torque-step") {
    const double v = t >= s.step_time_s ? s.step_size : 0.0;
    (s.mode == app::ControlMode::position ? r.angle_rad : r.torque_nm) = v;
  } else if (s.name == "torque-sine") {
    r.torque_nm = 3.0 * std::sin(2 * kPi * 2.0 * t);
  } else if (s.name == "torque-chirp") {
    // Logarithmic sweep f(t) = f0 (f1/f0)^(t/T); phase is its integral.
    const double f0 = 2.0, f1 = 30.0, k = std::log(f1 / f0) / duration;
    r.torque_nm = 2.0 * std::sin(2 * kPi * f0 * std::expm1(k * t) / k);
  }
  return r;
}

PlantOverrides plant_overrides(const ScenarioInfo& s) {
  PlantOverrides o;
  if (s.name == "disturbance-step") {
    o.set_disturbance_step = true;
    o.disturbance_step_nm = 0.02;
    o.disturbance_step_time_s = 1.0;
  }
  return o;
}

}  // namespace tjc::sil
