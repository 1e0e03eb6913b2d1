// The firmware's model and calibration are parameters, and the simulated joint can differ from
// them (--plant): a joint unlike the defaults trips the model checks until the firmware is told
// the truth, and sensors mounted the other way read the same once their directions are set.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "app/fault_table.hpp"
#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"

namespace {

using namespace tjc;

const sil::ScenarioInfo& scenario(const std::string& name) {
  for (const auto& s : sil::scenarios()) {
    if (s.name == name) return s;
  }
  throw std::runtime_error("no scenario " + name);
}

uint16_t faults_of(const sil::SilConfig& c, const std::string& name) {
  sil::RunOptions o;
  const sil::RunResult r = sil::run_scenario(c, scenario(name), control::Compensation::dob, o);
  EXPECT_FALSE(r.samples.empty());
  uint16_t f = 0;
  for (const sil::Sample& s : r.samples) f |= s.fault;
  return f;
}

sil::SilConfig with_plant(const sil::TruePlant& p) {
  sil::SilConfig c = sil::default_config();
  c.true_plant = p;
  return c;
}

TEST(ModelParameters, ASofterJointTripsTheDefaultModelButNotItsOwn) {
  sil::TruePlant soft = sil::simulated_plant(sil::default_config());
  soft.plant.joint_stiffness_nm_per_rad *= 0.7;
  sil::SilConfig c = with_plant(soft);
  EXPECT_TRUE(faults_of(c, "torque-step") & app::kFaultDeflectionMismatch);
  c.joint.model.stiffness_nm_per_rad = soft.plant.joint_stiffness_nm_per_rad;
  EXPECT_EQ(faults_of(c, "torque-step"), 0);
}

TEST(ModelParameters, AnotherGearRatioTripsTheDefaultModelButNotItsOwn) {
  sil::TruePlant geared = sil::simulated_plant(sil::default_config());
  geared.plant.gear_ratio = 80.0;
  sil::SilConfig c = with_plant(geared);
  EXPECT_TRUE(faults_of(c, "torque-step") & app::kFaultDeflectionMismatch);
  c.joint.model.gear_ratio = 80.0;
  EXPECT_EQ(faults_of(c, "torque-step"), 0);
}

// Every sensor the other way round and the link encoder 0.4 rad off: the firmware told so runs
// as the one with the sensors as built, whatever the scenario moves.
class MountedTheOtherWay : public ::testing::TestWithParam<std::string> {};

TEST_P(MountedTheOtherWay, ReadsTheSameOnceTheDirectionsAndTheZeroAreSet) {
  sil::SilConfig normal = sil::default_config();
  normal.torque_sensor.noise_std_nm = 0.0;  // the sign would flip the noise, not the signal
  sil::TruePlant flipped = sil::simulated_plant(normal);
  flipped.motor_encoder.inverted = true;
  flipped.link_encoder.inverted = true;
  flipped.link_encoder.zero_offset_rad = 0.4;
  flipped.torque_sensor.inverted = true;
  sil::SilConfig told = normal;
  told.true_plant = flipped;
  told.joint.control.motor_encoder_inverted = true;
  told.joint.control.link_encoder_inverted = true;
  told.joint.torque_sensor.inverted = true;
  // The encoder reads 0.4 rad at the link's zero; counted the other way, that is -0.4.
  told.joint.link.zero_offset_rad = -0.4;

  sil::RunOptions o;
  const auto& sc = scenario(GetParam());
  const sil::RunResult a = sil::run_scenario(normal, sc, control::Compensation::dob, o);
  const sil::RunResult b = sil::run_scenario(told, sc, control::Compensation::dob, o);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  double q_error = 0, tau_error = 0;
  uint16_t faults = 0;
  for (size_t i = 0; i < a.samples.size(); ++i) {
    q_error = std::max(q_error, std::fabs(a.samples[i].q_rad - b.samples[i].q_rad));
    tau_error = std::max(tau_error, std::fabs(a.samples[i].tau_true_nm - b.samples[i].tau_true_nm));
    faults |= b.samples[i].fault;
  }
  EXPECT_EQ(faults, 0);
  // Encoder quantisation rounds the other way: a count or two apart, no more.
  EXPECT_LT(q_error, 1e-3);
  EXPECT_LT(tau_error, 0.05);

  // Not told: the loop closes the wrong way or the checks see a sensor that disagrees.
  sil::SilConfig untold = normal;
  untold.true_plant = flipped;
  EXPECT_NE(faults_of(untold, GetParam()), 0);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, MountedTheOtherWay,
                         ::testing::Values("torque-step", "position-step"));

TEST(ModelParameters, TheLinkZeroShiftsTheAngleTheFirmwareReports) {
  sil::SilConfig c = sil::default_config();
  c.torque_sensor.noise_std_nm = 0.0;
  sil::TruePlant p = sil::simulated_plant(c);
  p.link_encoder.zero_offset_rad = 0.25;  // the encoder reads 0.25 rad with the link at 0
  c.true_plant = p;
  sil::RunOptions o;
  o.duration_s = 0.05;
  o.link_locked = true;  // at the plant's locked angle, 0
  const auto& sc = scenario("torque-step");
  const sil::RunResult untold = sil::run_scenario(c, sc, control::Compensation::dob, o);
  c.joint.link.zero_offset_rad = 0.25;
  const sil::RunResult told = sil::run_scenario(c, sc, control::Compensation::dob, o);
  EXPECT_NEAR(untold.samples.back().q_rad, 0.25, 2e-5);
  EXPECT_NEAR(told.samples.back().q_rad, 0.0, 2e-5);
}

}  // namespace
