// Simulated seconds per wall second of the whole SIL (plant + sensors + firmware tick) on the
// paper scenario, one core, no CSV. Target: >= 2000x real time (docs/PERFORMANCE.md).
#include <benchmark/benchmark.h>

#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"

namespace {

using namespace tjc::sil;

void run_paper(benchmark::State& state, tjc::control::Compensation comp, ControlScalar scalar) {
  const SilConfig config = default_config();
  const ScenarioInfo scenario = *find_scenario("paper");
  RunOptions options;
  options.duration_s = 10.0;
  options.scalar = scalar;
  for (auto _ : state) {
    RunResult r = run_scenario(config, scenario, comp, options);
    benchmark::DoNotOptimize(r.samples.data());
  }
  // Simulated seconds per wall second.
  state.counters["x_realtime"] = benchmark::Counter(
      options.duration_s * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SilPaperDobFloat(benchmark::State& s) {
  run_paper(s, tjc::control::Compensation::dob, ControlScalar::float32);
}
void BM_SilPaperFrictionFloat(benchmark::State& s) {
  run_paper(s, tjc::control::Compensation::friction, ControlScalar::float32);
}
void BM_SilPaperDobFixed(benchmark::State& s) {
  run_paper(s, tjc::control::Compensation::dob, ControlScalar::fixed_q16);
}
BENCHMARK(BM_SilPaperDobFloat)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SilPaperFrictionFloat)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SilPaperDobFixed)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
