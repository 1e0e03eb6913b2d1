// Cost of one 1 ms control period of the simulated joint: the fast plant (FlexibleJointPlant,
// default 10 substeps) against plain RK4 with 10 substeps (Rk4ReferencePlant), both with friction
// on and driven by a varying torque. "x_realtime" is simulated seconds per wall-clock second for
// the plant alone.
//
// Scenarios:
//   paper  - the paper's experiment, q_r = 0.5 sin(2 pi 0.5 t), motor-side PD: mostly turning,
//            reversing every second (the fast plant's coarse path, plus substeps at reversals)
//   hold   - holding a position with a small dithering torque: the motor sticks and creeps, the
//            stiff friction solve runs every substep (the fast plant's most expensive regime)
//   ripple - paper with torque ripple on, which forces substeps in every period
//
// The machine is noisy (shared VM); compare minima:
//   build/host/bench/bench_plant --benchmark_repetitions=10 --benchmark_report_aggregates_only

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "sim_hal/flexible_joint_plant.hpp"

namespace {

using tjc::sim::FlexibleJointPlant;
using tjc::sim::PlantParams;
using tjc::sim::PlantState;
using tjc::sim::Rk4ReferencePlant;

constexpr double kPeriod = 1e-3;

enum class Scenario { paper, hold, ripple };

// The reference sine by a rotating phasor (two multiply-adds a tick) so that libm's sin/cos do
// not dominate the torque computation being timed with the plant.
class Excitation {
 public:
  Excitation(const PlantParams& p, Scenario scenario)
      : n_(p.gear_ratio),
        gravity_(p.link_mass_kg * p.gravity_m_s2 * p.link_com_m),
        scenario_(scenario),
        cos_step_(std::cos(kOmega * kPeriod)),
        sin_step_(std::sin(kOmega * kPeriod)) {}

  double torque_nm(const PlantState& s) {
    const double c = cos_ * cos_step_ - sin_ * sin_step_;
    sin_ = sin_ * cos_step_ + cos_ * sin_step_;
    cos_ = c;
    if (scenario_ == Scenario::hold) {
      const double q_hold = 0.3;
      return 0.01 * (n_ * q_hold - s.motor_angle_rad) - 7e-4 * s.motor_velocity_rad_s +
             gravity_ * std::sin(q_hold) / n_ + 0.003 * sin_;
    }
    const double q_ref = 0.5 * sin_;
    const double qd_ref = 0.5 * kOmega * cos_;
    // sin(q_ref) ~ q_ref - q_ref^3/6 is plenty for a feedforward in a benchmark.
    const double gravity_ff = gravity_ * (q_ref - q_ref * q_ref * q_ref / 6.0) / n_;
    return 0.01 * (n_ * q_ref - s.motor_angle_rad) + 7e-4 * (n_ * qd_ref - s.motor_velocity_rad_s) +
           gravity_ff;
  }

 private:
  static constexpr double kOmega = 2.0 * std::numbers::pi * 0.5;
  double n_;
  double gravity_;
  Scenario scenario_;
  double cos_step_;
  double sin_step_;
  double cos_ = 1.0;
  double sin_ = 0.0;
};

PlantParams params_for(Scenario scenario) {
  PlantParams p;  // friction on (defaults)
  if (scenario == Scenario::ripple) {
    p.disturbance.ripple_amplitude_nm = 2e-3;
    p.disturbance.ripple_per_motor_rev = 6.0;
  }
  return p;
}

template <typename Plant>
void run(benchmark::State& state, Scenario scenario) {
  const PlantParams p = params_for(scenario);
  Plant plant(p, kPeriod, 10);
  if (scenario == Scenario::hold) {
    plant.set_state({p.gear_ratio * 0.3, 0.0, 0.3, 0.0});
  } else {
    const double qd = 0.5 * 2.0 * std::numbers::pi * 0.5;
    plant.set_state({0.0, p.gear_ratio * qd, 0.0, qd});
  }
  Excitation excitation(p, scenario);
  for (auto _ : state) {
    plant.step(excitation.torque_nm(plant.state()));
    double velocity = plant.state().motor_velocity_rad_s;
    benchmark::DoNotOptimize(velocity);
  }
  // Simulated seconds per wall-clock second.
  state.counters["x_realtime"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * kPeriod, benchmark::Counter::kIsRate);
}

void BM_FastPlant_Paper(benchmark::State& s) {
  run<FlexibleJointPlant>(s, Scenario::paper);
}
void BM_Rk4Plant10_Paper(benchmark::State& s) {
  run<Rk4ReferencePlant>(s, Scenario::paper);
}
void BM_FastPlant_Hold(benchmark::State& s) {
  run<FlexibleJointPlant>(s, Scenario::hold);
}
void BM_Rk4Plant10_Hold(benchmark::State& s) {
  run<Rk4ReferencePlant>(s, Scenario::hold);
}
void BM_FastPlant_Ripple(benchmark::State& s) {
  run<FlexibleJointPlant>(s, Scenario::ripple);
}
void BM_Rk4Plant10_Ripple(benchmark::State& s) {
  run<Rk4ReferencePlant>(s, Scenario::ripple);
}

// Each run simulates whole 2 s cycles of the excitation (2000 periods per cycle).
BENCHMARK(BM_FastPlant_Paper)->Iterations(200000);
BENCHMARK(BM_Rk4Plant10_Paper)->Iterations(20000);
BENCHMARK(BM_FastPlant_Hold)->Iterations(100000);
BENCHMARK(BM_Rk4Plant10_Hold)->Iterations(20000);
BENCHMARK(BM_FastPlant_Ripple)->Iterations(100000);
BENCHMARK(BM_Rk4Plant10_Ripple)->Iterations(20000);

}  // namespace

BENCHMARK_MAIN();
