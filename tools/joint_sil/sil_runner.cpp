#include "sil_runner.hpp"

#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "app/joint.hpp"
#include "sim_hal/deterministic_timer.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::sil {

namespace {

// 1 kHz on the wall clock with absolute-time sleeps, so errors do not accumulate.
class WallClockPacer {
 public:
  WallClockPacer(double period_s, RealtimeStats* stats)
      : period_ns_(std::llround(period_s * 1e9)), stats_(stats) {
    stats_->enabled = true;
    sched_param sp{};
    sp.sched_priority = 80;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
      stats_->sched_fifo = true;
      stats_->sched_message = "SCHED_FIFO priority 80";
    } else {
      stats_->sched_message = std::string("SCHED_FIFO not permitted (") + std::strerror(errno) +
                              "): running at normal priority; expect more jitter";
    }
    clock_gettime(CLOCK_MONOTONIC, &next_);
  }
  void wait_next() {
    add_ns(&next_, period_ns_);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (diff_ns(now, next_) > 0) {
      ++stats_->overruns;  // already late: run at once, keep the schedule
    } else {
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next_, nullptr) == EINTR) {
      }
      clock_gettime(CLOCK_MONOTONIC, &now);
    }
    const double jitter_us = static_cast<double>(diff_ns(now, next_)) * 1e-3;
    // A histogram in 1 us bins, not a list: constant memory however long the run.
    const auto bin =
        static_cast<size_t>(std::clamp(jitter_us, 0.0, static_cast<double>(kBins - 1)));
    ++histogram_[bin];
    ++count_;
    max_us_ = std::max(max_us_, jitter_us);
  }
  void finish() {
    if (count_ == 0) return;
    auto pct = [&](double p) {
      const auto rank = static_cast<uint64_t>(p * static_cast<double>(count_));
      uint64_t seen = 0;
      for (size_t b = 0; b < kBins; ++b) {
        seen += histogram_[b];
        if (seen > rank) return static_cast<double>(b);
      }
      return max_us_;
    };
    stats_->jitter_p50_us = pct(0.50);
    stats_->jitter_p99_us = pct(0.99);
    stats_->jitter_max_us = max_us_;
  }

 private:
  static void add_ns(timespec* t, int64_t ns) {
    t->tv_nsec += ns;
    while (t->tv_nsec >= 1000000000) {
      t->tv_nsec -= 1000000000;
      ++t->tv_sec;
    }
  }
  static int64_t diff_ns(const timespec& a, const timespec& b) {  // a - b
    return (static_cast<int64_t>(a.tv_sec) - b.tv_sec) * 1000000000 + (a.tv_nsec - b.tv_nsec);
  }
  int64_t period_ns_;
  RealtimeStats* stats_;
  timespec next_{};
  static constexpr size_t kBins = 100'000;  // 0..100 ms; later ticks count in the last bin
  std::vector<uint32_t> histogram_ = std::vector<uint32_t>(kBins);
  uint64_t count_ = 0;
  double max_us_ = 0;
};

sim::SilJointParams sim_params(const SilConfig& c, const ScenarioInfo& scenario, bool locked) {
  sim::SilJointParams p = sil_joint_params(c, locked);
  const PlantOverrides o = plant_overrides(scenario);
  if (o.set_disturbance_step) {
    p.plant.disturbance.step_nm = o.disturbance_step_nm;
    p.plant.disturbance.step_time_s = o.disturbance_step_time_s;
  }
  return p;
}

template <typename Scalar>
RunResult run_with(const SilConfig& config, const ScenarioInfo& scenario,
                   control::Compensation compensation, const RunOptions& options) {
  RunResult result;
  result.scenario = scenario.name;
  result.compensation = compensation;
  const double duration = options.duration_s > 0 ? options.duration_s : scenario.default_duration_s;
  const auto ticks = static_cast<int64_t>(std::llround(duration / config.period_s));

  sim::SilJoint sim(sim_params(config, scenario, options.link_locked));
  app::Joint<sim::SilJoint::Hal, Scalar> joint(sim.hal);
  // The config was validated as a whole, so this cannot fail; check anyway.
  if (joint.configure(joint_config_for(config, compensation))) return result;

  using JointApp = app::Joint<sim::SilJoint::Hal, Scalar>;
  sim::DeterministicTimer timer;  // plays the control interrupt
  timer.start(
      static_cast<uint32_t>(std::llround(config.period_s * 1e6)),
      [](void* j) { static_cast<JointApp*>(j)->tick(); }, &joint);

  std::optional<WallClockPacer> pacer;
  if (options.realtime) pacer.emplace(config.period_s, &result.realtime);

  const int64_t progress_every = std::max<int64_t>(1, ticks / 100);
  for (int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * config.period_s;
    // What the host would send over CAN: mode and enable once, then a fresh setpoint every tick.
    if (k == 0) {
      joint.submit({app::Command::Kind::select_mode, scenario.mode});
      joint.submit({app::Command::Kind::enable});
    }
    const Reference r = reference_at(scenario, t, duration);
    app::Command setpoint;
    setpoint.sequence = static_cast<uint8_t>(k);
    if (scenario.mode == app::ControlMode::position) {
      setpoint.kind = app::Command::Kind::position_setpoint;
      setpoint.angle_rad = static_cast<float>(r.angle_rad);
      setpoint.velocity_rad_s = static_cast<float>(r.velocity_rad_s);
    } else {
      setpoint.kind = app::Command::Kind::torque_setpoint;
      setpoint.torque_nm = static_cast<float>(r.torque_nm);
    }
    const bool host_silent = options.command_dropout_s >= 0 && t >= options.command_dropout_s;
    if (!host_silent) joint.submit(setpoint);
    if (pacer) pacer->wait_next();
    const double true_torque = sim.plant().joint_torque_nm();
    timer.fire();        // the control interrupt: Joint::tick()
    joint.background();  // the main loop's share of a parameter write
    const app::Telemetry tm = joint.telemetry();
    const Sample sample{t,
                        static_cast<double>(tm.link_angle_rad),
                        static_cast<double>(tm.angle_ref_rad),
                        static_cast<double>(tm.link_velocity_rad_s),
                        static_cast<double>(tm.motor_angle_rad),
                        static_cast<double>(tm.joint_torque_nm),
                        true_torque,
                        static_cast<double>(tm.torque_ref_nm),
                        static_cast<double>(tm.motor_torque_nm),
                        static_cast<double>(tm.compensation_nm),
                        static_cast<uint8_t>(tm.state),
                        tm.faults,
                        tm.status};
    if (options.keep_samples) result.samples.push_back(sample);
    if (options.on_sample) options.on_sample(sample);
    sim.advance();
    if (options.progress && k % progress_every == 0) {
      options.progress(static_cast<double>(k) / static_cast<double>(ticks));
    }
  }
  if (pacer) pacer->finish();
  if (options.progress) options.progress(1.0);
  return result;
}

}  // namespace

sim::SilJointParams sil_joint_params(const SilConfig& c, bool link_locked) {
  sim::SilJointParams p;
  const TruePlant truth = simulated_plant(c);
  p.plant = truth.plant;
  if (link_locked) p.plant.link_locked = true;
  p.motor_encoder = truth.motor_encoder;
  p.link_encoder = truth.link_encoder;
  p.torque_sensor = truth.torque_sensor;
  p.drive = truth.drive;
  p.period_s = c.period_s;
  p.substeps = c.substeps;
  p.seed = c.seed;
  return p;
}

RunResult run_scenario(const SilConfig& config, const ScenarioInfo& scenario,
                       control::Compensation compensation, const RunOptions& options) {
  return options.scalar == ControlScalar::fixed_q16
             ? run_with<control::Q16>(config, scenario, compensation, options)
             : run_with<float>(config, scenario, compensation, options);
}

}  // namespace tjc::sil
