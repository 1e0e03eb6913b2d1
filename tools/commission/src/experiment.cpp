#include "commission/experiment.hpp"

#include <cmath>
#include <cstdio>

#include "app/joint.hpp"
#include "sil_runner.hpp"
#include "sim_hal/deterministic_timer.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::commission {

ExperimentResult run_experiment(const sil::SilConfig& truth, const app::JointConfig& firmware,
                                const Experiment& x) {
  ExperimentResult result;
  if (const control::ConfigError e = app::validate(firmware)) {
    result.aborted = true;
    result.problem = std::string("the firmware configuration is invalid: ") + e.field;
    return result;
  }
  sim::SilJointParams params = sil::sil_joint_params(truth, x.link_locked);
  params.seed = truth.seed + 0x9E37'79B9'7F4A'7C15ULL * (x.seed_offset + 1);
  sim::SilJoint sim(params);
  using JointApp = app::Joint<sim::SilJoint::Hal, float>;
  JointApp joint(sim.hal);
  if (joint.configure(firmware)) {
    result.aborted = true;
    result.problem = "the firmware refused the configuration";
    return result;
  }
  sim::DeterministicTimer timer;
  timer.start(
      static_cast<uint32_t>(std::llround(truth.period_s * 1e6)),
      [](void* j) { static_cast<JointApp*>(j)->tick(); }, &joint);

  const auto ticks = static_cast<int64_t>(std::llround(x.duration_s / truth.period_s));
  result.ticks.reserve(static_cast<size_t>(ticks));
  const double q0 = sim.plant().state().link_angle_rad;
  bool stopping = false;
  for (int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * truth.period_s;
    if (k == 0 && x.drive_on) {
      joint.submit({app::Command::Kind::select_mode, x.mode});
      joint.submit({app::Command::Kind::enable});
    }
    if (x.drive_on && !stopping && x.reference) {
      app::Command setpoint;
      setpoint.sequence = static_cast<uint8_t>(k);
      if (x.mode == app::ControlMode::position) {
        setpoint.kind = app::Command::Kind::position_setpoint;
        setpoint.angle_rad = static_cast<float>(x.reference(t));
        setpoint.velocity_rad_s =
            x.velocity_reference ? static_cast<float>(x.velocity_reference(t)) : 0.0f;
      } else {
        setpoint.kind = app::Command::Kind::torque_setpoint;
        setpoint.torque_nm = static_cast<float>(x.reference(t));
      }
      joint.submit(setpoint);
    }
    if (x.injected_offset_time_s >= 0 && t >= x.injected_offset_time_s) {
      sim.faults().torque_sensor_offset_nm = x.injected_offset_nm;
    }
    const double true_torque = sim.plant().joint_torque_nm();
    timer.fire();
    joint.background();
    const app::Telemetry tm = joint.telemetry();
    const auto raw = joint.raw_inputs();
    RawTick r;
    r.t_s = t;
    r.motor_counts = raw.motor_counts;
    r.link_code = raw.link_code;
    r.torque_code = raw.torque_code;
    r.applied_nm = raw.applied_motor_torque_nm;
    r.command_nm = tm.motor_torque_nm;
    r.faults = tm.faults;
    r.state = static_cast<uint8_t>(tm.state);
    r.tau_true_nm = true_torque;
    r.tau_ref_nm = static_cast<double>(tm.torque_ref_nm);
    result.ticks.push_back(r);
    sim.advance();
    if (stopping) continue;
    // Abort on any fault, or at the window and velocity limits: disable and record why.
    const double q = sim.plant().state().link_angle_rad;
    const double dq = sim.plant().state().link_velocity_rad_s;
    char why[160] = "";
    if (tm.faults != 0) {
      std::snprintf(why, sizeof why, "the joint faulted (fault bits 0x%04x) at t = %.3f s",
                    static_cast<unsigned>(tm.faults), t);
      result.faults = tm.faults;
    } else if (x.angle_window_rad > 0 && std::fabs(q - q0) > x.angle_window_rad) {
      std::snprintf(why, sizeof why, "the link left the angle window (+-%.3g rad) at t = %.3f s",
                    x.angle_window_rad, t);
    } else if (x.velocity_limit_rad_s > 0 && std::fabs(dq) > x.velocity_limit_rad_s) {
      std::snprintf(why, sizeof why, "the link exceeded %.3g rad/s at t = %.3f s",
                    x.velocity_limit_rad_s, t);
    }
    if (why[0] != '\0') {
      result.aborted = true;
      result.problem = why;
      joint.submit({app::Command::Kind::disable});
      stopping = true;
      // A few ticks more: the disable is taken and the drive is seen off.
      if (ticks - k > 5) {
        const int64_t stop_at = k + 5;
        while (k + 1 < stop_at) {
          ++k;
          timer.fire();
          joint.background();
          sim.advance();
        }
        break;
      }
    }
  }
  joint.submit({app::Command::Kind::disable});
  timer.fire();
  result.left_disabled = joint.state() != app::DriveState::enabled;
  return result;
}

}  // namespace tjc::commission
