// The experiments joint_sil runs: what the joint is asked to do over time.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "app/joint.hpp"

namespace tjc::sil {

enum class StepSignal { none, joint_torque, link_angle };

struct ScenarioInfo {
  std::string name;
  std::string description;
  double default_duration_s;
  app::ControlMode mode;
  StepSignal step_signal;  // which response the step metrics describe
  double step_time_s;
  double step_size;
  // Metrics start here: the paper's run starts with a jump in the PD's velocity reference, and
  // that start-up transient is not what the experiment compares.
  double metrics_start_s;
};

struct Reference {
  double angle_rad = 0;
  double velocity_rad_s = 0;
  double torque_nm = 0;
};

const std::vector<ScenarioInfo>& scenarios();
std::optional<ScenarioInfo> find_scenario(const std::string& name);
Reference reference_at(const ScenarioInfo& scenario, double t_s, double duration_s);

// Scenario-specific plant changes (the disturbance-step scenario injects a motor-side step).
struct PlantOverrides {
  bool set_disturbance_step = false;
  double disturbance_step_nm = 0;
  double disturbance_step_time_s = 0;
};
PlantOverrides plant_overrides(const ScenarioInfo& scenario);

}  // namespace tjc::sil
