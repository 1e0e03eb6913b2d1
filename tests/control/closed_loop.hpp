// A JointController<double> in closed loop with the test plant (test_support.hpp): the torque
// sensor reads the joint torque exactly, the encoders quantise, the drive holds the command over
// the next period. Records every ControlInput so other scalars can replay the same sequence.
#pragma once

#include <cmath>
#include <functional>
#include <vector>

#include "control/joint_controller.hpp"
#include "control/paper_gains.hpp"
#include "test_support.hpp"

namespace tjc::control::test {

// A recorded double-precision input in another scalar (for replaying one sequence on all three).
template <typename S>
ControlInput<S> convert_input(const ControlInput<double>& d) {
  using Ops = ScalarOps<S>;
  ControlInput<S> s;
  s.torque_ref_nm = Ops::from_double(d.torque_ref_nm);
  s.angle_ref_rad = Ops::from_double(d.angle_ref_rad);
  s.velocity_ref_rad_s = Ops::from_double(d.velocity_ref_rad_s);
  s.torque_ff_nm = Ops::from_double(d.torque_ff_nm);
  s.joint_torque_nm = Ops::from_double(d.joint_torque_nm);
  s.link_angle_rad = Ops::from_double(d.link_angle_rad);
  s.link_counts_delta = d.link_counts_delta;
  s.motor_counts_delta = d.motor_counts_delta;
  s.applied_motor_torque_nm = Ops::from_double(d.applied_motor_torque_nm);
  return s;
}

struct LoopRecord {
  std::vector<ControlInput<double>> inputs;
  std::vector<ControlOutput<double>> outputs;
  std::vector<double> time;          // of the sample (end of the period)
  std::vector<double> joint_torque;  // true joint torque at the sample
};

// The plant the closed-loop tests use: Table 1, n = 100, motor friction matching the friction
// compensator's defaults (coulomb 4 mNm, total viscous 3.1e-5 = bm + 1.96e-5).
inline FlexibleJoint paper_joint(bool locked) {
  FlexibleJoint j;
  j.p.coulomb = 4e-3;
  j.p.viscous = 3.1e-5 - j.p.bm;
  j.link_locked = locked;
  return j;
}

// Table 2 gains in SI (paper_gains.hpp), with the matching compensation.
inline ControllerConfig paper_config(Compensation c) {
  ControllerConfig cfg;
  cfg.compensation = c;
  const PaperGains g = c == Compensation::friction ? kPaperFrictionGains : kPaperDobGains;
  const SiTorqueGains si = to_si(g, kPaperTorqueConstantNmPerA, 1e-3);
  cfg.pi.kp = si.kp;
  cfg.pi.ki = si.ki;
  cfg.pd.kp_nm_per_rad = g.kpp;
  cfg.pd.kd_nm_s_per_rad = g.kpd;
  return cfg;
}

// `reference(t, in)` fills the reference fields of the input for the period starting at t.
// Substeps: the friction's tanh(70 w) makes the motor equation stiff (4 mNm * 70 / Jm = 8.4e4 /s):
// RK4 needs h < 2.8 / 8.4e4 = 33 us, so 40 substeps per 1 ms period.
inline LoopRecord run_closed_loop(
    JointController<double>& controller, FlexibleJoint plant, LoopMode mode,
    const ControllerConfig& cfg,
    const std::function<void(double, ControlInput<double>&)>& reference, int periods,
    int substeps = 40) {
  LoopRecord rec;
  Encoder motor_encoder(cfg.motor_counts_per_rev, plant.th);
  Encoder link_encoder(cfg.link_counts_per_rev, plant.q);
  const double period = cfg.period_s;
  double command = 0.0;
  for (int k = 1; k <= periods; ++k) {
    plant.advance(period, command, substeps);
    ControlInput<double> in;
    reference(k * period, in);
    in.joint_torque_nm = plant.joint_torque();
    in.link_counts_delta = link_encoder.delta(plant.q);
    in.link_angle_rad = static_cast<double>(link_encoder.last) * link_encoder.rad_per_count;
    in.motor_counts_delta = motor_encoder.delta(plant.th);
    in.applied_motor_torque_nm = command;
    const ControlOutput<double> out = controller.step(mode, in);
    command = out.motor_torque_nm;
    rec.inputs.push_back(in);
    rec.outputs.push_back(out);
    rec.time.push_back(k * period);
    rec.joint_torque.push_back(in.joint_torque_nm);
  }
  return rec;
}

}  // namespace tjc::control::test
