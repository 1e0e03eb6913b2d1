// One control period of the control core on the host: JointController::step in position mode with
// the disturbance observer (the paper's full controller: PD -> PI + DOB), for float (the
// Cortex-M4F build), Q16 (FPU-less parts) and double (host reference); and the DOB update alone.
// Inputs vary every iteration (a precomputed 1 s cycle of the paper's motion) so the branches and
// values are realistic; numbers and the command: docs/PERFORMANCE.md, "Control step (host)".
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "control/dob.hpp"
#include "control/fixed_point.hpp"
#include "control/joint_controller.hpp"
#include "control/paper_gains.hpp"
#include "control/scalar.hpp"

namespace {

using namespace tjc::control;

constexpr double kPi = 3.14159265358979323846;
constexpr int kCycle = 1000;  // one period of the inputs: 1 s at 1 kHz

ControllerConfig paper_dob_config() {
  ControllerConfig cfg;
  cfg.compensation = Compensation::dob;
  const SiTorqueGains si = to_si(kPaperDobGains, kPaperTorqueConstantNmPerA, cfg.period_s);
  cfg.pi.kp = si.kp;
  cfg.pi.ki = si.ki;
  cfg.pd.kp_nm_per_rad = kPaperDobGains.kpp;
  cfg.pd.kd_nm_s_per_rad = kPaperDobGains.kpd;
  cfg.pd.gravity_torque_nm = 3.6 * 9.81 * 0.325;
  return cfg;
}

template <typename S>
std::vector<ControlInput<S>> inputs() {
  using Ops = ScalarOps<S>;
  std::vector<ControlInput<S>> v(kCycle);
  for (int k = 0; k < kCycle; ++k) {
    const double t = k * 1e-3;
    ControlInput<S>& in = v[static_cast<std::size_t>(k)];
    in.angle_ref_rad = Ops::from_double(0.5 * std::sin(kPi * t));
    in.velocity_ref_rad_s = Ops::from_double(0.5 * kPi * std::cos(kPi * t));
    in.link_angle_rad = Ops::from_double(0.49 * std::sin(kPi * t - 0.02));
    in.joint_torque_nm = Ops::from_double(2.0 * std::sin(kPi * t + 0.3));
    in.link_counts_delta = static_cast<int32_t>(std::lround(130.0 * std::cos(kPi * t)));
    in.motor_counts_delta = static_cast<int32_t>(std::lround(420.0 * std::cos(kPi * t)));
    in.applied_motor_torque_nm = Ops::from_double(0.02 * std::sin(kPi * t + 0.5));
  }
  return v;
}

template <typename S>
void BM_JointControllerStepPositionDob(benchmark::State& state) {
  JointController<S> controller;
  if (controller.configure(paper_dob_config())) {
    state.SkipWithError("configure failed");
    return;
  }
  controller.reset(S{});
  const std::vector<ControlInput<S>> in = inputs<S>();
  std::size_t k = 0;
  for (auto _ : state) {
    ControlOutput<S> out = controller.step(LoopMode::position, in[k]);
    benchmark::DoNotOptimize(out);
    k = k + 1 == in.size() ? 0 : k + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

template <typename S>
void BM_DobUpdate(benchmark::State& state) {
  DisturbanceObserver<S> dob;
  DobSignals signals;
  signals.motor_rad_per_count = 2.0 * kPi / 16384.0;
  signals.max_counts_per_period = 900.0 * 1e-3 / signals.motor_rad_per_count;
  dob.configure(DobConfig{}, signals);
  dob.reset(S{});
  const std::vector<ControlInput<S>> in = inputs<S>();
  std::size_t k = 0;
  for (auto _ : state) {
    S e = dob.update(in[k].applied_motor_torque_nm, in[k].motor_counts_delta);
    benchmark::DoNotOptimize(e);
    k = k + 1 == in.size() ? 0 : k + 1;
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_JointControllerStepPositionDob<float>)
    ->Name("JointController::step/position+dob/float");
BENCHMARK(BM_JointControllerStepPositionDob<Q16>)->Name("JointController::step/position+dob/Q16");
BENCHMARK(BM_JointControllerStepPositionDob<double>)
    ->Name("JointController::step/position+dob/double");
BENCHMARK(BM_DobUpdate<float>)->Name("DisturbanceObserver::update/float");
BENCHMARK(BM_DobUpdate<Q16>)->Name("DisturbanceObserver::update/Q16");
BENCHMARK(BM_DobUpdate<double>)->Name("DisturbanceObserver::update/double");

}  // namespace

BENCHMARK_MAIN();
