// No false positives: the SIL scenarios with the default sensor noise raise no fault, and every
// consistency check keeps a margin to its threshold (the peaks of the joint's FaultMonitor).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "safety_harness.hpp"
#include "scenarios.hpp"
#include "sil_runner.hpp"

namespace {

using namespace tjc;
using safety_test::Rig;
namespace p = tjc::protocol;

// A scenario through the CAN rig: the host sends the scenario's setpoint every tick.
app::FaultMonitor run_over_can(const std::string& name, Rig& rig) {
  const sil::ScenarioInfo s = *sil::find_scenario(name);
  const sil::PlantOverrides o = sil::plant_overrides(s);
  if (o.set_disturbance_step) {
    sim::DisturbanceParams d = rig.config.plant.disturbance;
    d.step_nm = o.disturbance_step_nm;
    d.step_time_s = o.disturbance_step_time_s;
    rig.sim().plant().set_disturbance(d);
  }
  const bool position = s.mode == app::ControlMode::position;
  rig.enable(position ? p::Mode::position : p::Mode::torque);
  const int ticks = static_cast<int>(s.default_duration_s * 1000);
  app::FaultMonitor peaks;  // the largest |value| of each signal
  for (int i = 0; i < ticks; ++i) {
    const sil::Reference r = sil::reference_at(s, i * 1e-3, s.default_duration_s);
    if (position) {
      rig.position(static_cast<float>(r.angle_rad), static_cast<float>(r.velocity_rad_s));
    } else {
      rig.torque(static_cast<float>(r.torque_nm));
    }
    rig.step();
    app::keep_peaks(peaks, rig.joint().monitor());
    if (rig.joint().faults() != 0) break;
  }
  return peaks;
}

class NoFalsePositives : public ::testing::TestWithParam<std::string> {};

TEST_P(NoFalsePositives, OverCanWithMarginsToEveryThreshold) {
  Rig rig;
  const app::FaultMonitor m = run_over_can(GetParam(), rig);
  EXPECT_EQ(rig.joint().faults(), 0) << "faults 0x" << std::hex << rig.joint().faults();
  EXPECT_TRUE(rig.reports.empty());
  EXPECT_EQ(rig.joint().state(), app::DriveState::enabled);
  const app::FaultDetectionConfig& d = rig.joint().config().detection;
  std::printf(
      "%s: residual %.3f / %.3f Nm, noise %.3f / %.3f Nm, spring %.2f Nm, following %.3f / "
      "%.3f rad, dob %.4f / %.4f Nm, steps motor %d link %d counts, jitter max %u us\n",
      GetParam().c_str(), static_cast<double>(m.residual_nm), d.deflection_mismatch_nm,
      static_cast<double>(m.noise_nm), d.torque_noise_limit_nm,
      static_cast<double>(m.spring_torque_nm), static_cast<double>(m.following_error_rad),
      d.following_error_rad, static_cast<double>(m.dob_excess_nm), d.dob_fault_limit_nm,
      m.motor_step_counts, m.link_step_counts, rig.joint().timing().jitter_max_us);
  // Margins: at most half of each threshold (so model and noise changes show up here first).
  EXPECT_LT(m.residual_nm, 0.5 * d.deflection_mismatch_nm);
  EXPECT_LT(m.noise_nm, 0.5 * d.torque_noise_limit_nm);
  EXPECT_LT(m.spring_torque_nm, 0.5 * d.encoder_deflection_limit_nm);
  EXPECT_EQ(rig.joint().timing().overruns, 0u);
  EXPECT_EQ(rig.joint().timing().jitter_max_us, 0u) << "the SIL's clock is exact";
}

INSTANTIATE_TEST_SUITE_P(Scenarios, NoFalsePositives,
                         ::testing::Values("paper", "position-step", "torque-step", "torque-sine",
                                           "torque-chirp", "disturbance-step"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

// The same scenarios through joint_sil's own runner (every compensation, no CAN): no fault bit in
// any sample.
TEST(NoFalsePositivesRunner, EveryScenarioAndCompensation) {
  for (const sil::ScenarioInfo& s : sil::scenarios()) {
    for (const control::Compensation c :
         {control::Compensation::dob, control::Compensation::friction,
          control::Compensation::none}) {
      const sil::RunResult r = sil::run_scenario(sil::default_config(), s, c, {});
      uint16_t faults = 0;
      for (const sil::Sample& x : r.samples) faults |= x.fault;
      EXPECT_EQ(faults, 0) << s.name << " / " << sil::compensation_name(c) << ": 0x" << std::hex
                           << faults;
    }
  }
}

}  // namespace
