// joint_sil's configuration: defaults, the shipped files, and every kind of bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "control/paper_gains.hpp"
#include "sil_config.hpp"

namespace {

using namespace tjc::sil;

std::vector<ConfigIssue> parse(const std::string& text, SilConfig* out) {
  return parse_config(text, "test.toml", default_config(), out);
}

TEST(SilConfig, DefaultsAreValidAndArePapersTable2Converted) {
  const SilConfig c = default_config();
  EXPECT_TRUE(validate(c, "").empty());
  // PAPER.md: Kp = 420 mA/Nm * 25.9 mNm/A = 0.0109 Nm/Nm, Ki = 40 * 25.9e-6 / 1 ms = 1.04 /s.
  EXPECT_NEAR(c.dob_gains.torque_kp, 0.0109, 1e-4);
  EXPECT_NEAR(c.dob_gains.torque_ki, 1.04, 1e-2);
  EXPECT_NEAR(c.friction_gains.torque_kp, 0.0083, 1e-4);
  EXPECT_NEAR(c.friction_gains.torque_ki, 0.91, 1e-2);
  EXPECT_DOUBLE_EQ(c.dob_gains.position_kp, 8.0);
  EXPECT_DOUBLE_EQ(c.plant.gear_ratio, 100.0);
}

TEST(SilConfig, ShippedDefaultFileEqualsTheBuiltInDefaults) {
  SilConfig parsed;
  const auto issues = load_config_file(std::string(TJC_CONFIG_DIR) + "/default.toml", &parsed);
  ASSERT_TRUE(issues.empty()) << issues.front().to_string();
  EXPECT_EQ(to_toml(parsed), to_toml(default_config()));
}

TEST(SilConfig, ShippedTunedFileParsesAndChangesOnlyGains) {
  SilConfig tuned;
  const auto issues = load_config_file(std::string(TJC_CONFIG_DIR) + "/tuned.toml", &tuned);
  ASSERT_TRUE(issues.empty()) << issues.front().to_string();
  EXPECT_GT(tuned.dob_gains.torque_kp, default_config().dob_gains.torque_kp);
  EXPECT_TRUE(tuned.gravity_feedforward);
  EXPECT_EQ(tuned.plant.gear_ratio, default_config().plant.gear_ratio);
}

TEST(SilConfig, PrintedConfigParsesBackToTheSame) {
  SilConfig changed = default_config();
  changed.plant.friction.coulomb_nm = 0.0123456789;
  changed.seed = 42;
  changed.torque_sensor.bits = 12;
  SilConfig back;
  const auto issues = parse(to_toml(changed), &back);
  ASSERT_TRUE(issues.empty()) << issues.front().to_string();
  EXPECT_EQ(to_toml(back), to_toml(changed));
  EXPECT_EQ(back.seed, 42u);
}

TEST(SilConfig, AbsentKeysKeepTheirDefaults) {
  SilConfig c;
  ASSERT_TRUE(parse("[plant]\ngear_ratio = 120\n", &c).empty());
  EXPECT_DOUBLE_EQ(c.plant.gear_ratio, 120.0);
  EXPECT_DOUBLE_EQ(c.plant.link_mass_kg, default_config().plant.link_mass_kg);
}

TEST(SilConfig, ModelAndCalibrationSectionsSetTheFirmwareSide) {
  SilConfig c;
  ASSERT_TRUE(parse("[model]\njoint_stiffness_nm_per_rad = 40\ngear_ratio = 80\n"
                    "[calibration]\ntorque_sensor_offset_code = -12\ntorque_sensor_gain = 1.05\n"
                    "link_encoder_inverted = true\nlink_zero_offset_rad = 0.3\n",
                    &c)
                  .empty());
  const tjc::app::JointConfig j = joint_config_for(c, tjc::control::Compensation::dob);
  EXPECT_DOUBLE_EQ(j.model.stiffness_nm_per_rad, 40.0);
  EXPECT_DOUBLE_EQ(j.model.gear_ratio, 80.0);
  EXPECT_EQ(j.torque_sensor.offset_code, -12);
  EXPECT_DOUBLE_EQ(j.torque_sensor.nm_per_code, 1.05 * 50.0 / 32768.0);
  EXPECT_TRUE(j.control.link_encoder_inverted);
  EXPECT_FALSE(j.control.motor_encoder_inverted);
  EXPECT_DOUBLE_EQ(j.link.zero_offset_rad, 0.3);
  // The simulated joint is the config's own: its plant did not change.
  EXPECT_DOUBLE_EQ(simulated_plant(c).plant.gear_ratio, 100.0);
}

TEST(SilPlant, APlantFileChangesOnlyTheSimulatedJoint) {
  SilConfig c = default_config();
  c.torque_sensor.noise_std_nm = 0.01;  // the config's plant is the base of the plant file
  TruePlant p;
  const auto issues = parse_plant(
      "[plant]\njoint_stiffness_nm_per_rad = 37\n[link_encoder]\ninverted = true\n"
      "zero_offset_rad = -0.2\n[torque_sensor]\noffset_nm = 0.5\n",
      "plant.toml", c, &p);
  ASSERT_TRUE(issues.empty()) << issues.front().to_string();
  EXPECT_DOUBLE_EQ(p.plant.joint_stiffness_nm_per_rad, 37.0);
  EXPECT_DOUBLE_EQ(p.plant.gear_ratio, 100.0);
  EXPECT_TRUE(p.link_encoder.inverted);
  EXPECT_DOUBLE_EQ(p.link_encoder.zero_offset_rad, -0.2);
  EXPECT_DOUBLE_EQ(p.torque_sensor.offset_nm, 0.5);
  EXPECT_DOUBLE_EQ(p.torque_sensor.noise_std_nm, 0.01);
  c.true_plant = p;
  EXPECT_DOUBLE_EQ(simulated_plant(c).plant.joint_stiffness_nm_per_rad, 37.0);
  // The firmware keeps what the config told it.
  EXPECT_DOUBLE_EQ(joint_config_for(c, tjc::control::Compensation::dob).model.stiffness_nm_per_rad,
                   default_config().joint.model.stiffness_nm_per_rad);
  // Printed, it reads back to the same.
  TruePlant back;
  ASSERT_TRUE(parse_plant(to_toml(p), "printed.toml", default_config(), &back).empty());
  EXPECT_EQ(to_toml(back), to_toml(p));
}

TEST(SilPlant, FirmwareSectionsAndBadValuesAreRejectedWithFileAndLine) {
  const SilConfig c = default_config();
  TruePlant p;
  p.plant.gear_ratio = 7.0;  // untouched on error
  auto issues = parse_plant("[plant]\ngear_ratio = 80\n\n[controller]\ntorque_ref_limit_nm = 3\n",
                            "plant.toml", c, &p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].to_string().rfind("plant.toml:4: unknown key 'controller'", 0), 0u)
      << issues[0].to_string();
  issues = parse_plant("[drive]\ntorque_constant_nm_per_a = 0.02\n", "plant.toml", c, &p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].line, 2);
  issues = parse_plant("[plant]\ngear_ratio = 0.5\n", "plant.toml", c, &p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].to_string(),
            "plant.toml:2: plant.gear_ratio: 0.5 is out of range (allowed 1 .. 10000)");
  issues = parse_plant("[plant\n", "plant.toml", c, &p);
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_EQ(issues[0].line, 1);
  EXPECT_DOUBLE_EQ(p.plant.gear_ratio, 7.0);
}

struct BadCase {
  const char* text;
  int line;
  const char* message_part;
};

class SilConfigRejects : public ::testing::TestWithParam<BadCase> {};

TEST_P(SilConfigRejects, WithFileLineAndReason) {
  SilConfig out = default_config();
  out.seed = 777;  // must stay untouched on error
  const auto issues = parse(GetParam().text, &out);
  ASSERT_FALSE(issues.empty());
  EXPECT_EQ(issues.front().file, "test.toml");
  EXPECT_EQ(issues.front().line, GetParam().line) << issues.front().to_string();
  EXPECT_NE(issues.front().message.find(GetParam().message_part), std::string::npos)
      << issues.front().to_string();
  EXPECT_EQ(out.seed, 777u);
}

INSTANTIATE_TEST_SUITE_P(
    BadInput, SilConfigRejects,
    ::testing::Values(
        BadCase{"[plant]\nlink_mas_kg = 3.6\n", 2, "unknown key 'plant.link_mas_kg'"},
        BadCase{"[plantt]\n", 1, "unknown key 'plantt'"},
        BadCase{"[plant]\ngear_ratio = \"100\"\n", 2, "plant.gear_ratio: expected a number"},
        BadCase{"[drive]\ndelay_ticks = 1.5\n", 2, "drive.delay_ticks: expected an integer"},
        BadCase{"[drive]\ndelay_ticks = 16\n", 2,
                "drive.delay_ticks: 16 is out of range (allowed 0 .. 15)"},
        BadCase{"[torque_sensor]\ndelay_ticks = -1\n", 2,
                "torque_sensor.delay_ticks: -1 is out of range (allowed 0 .. 15)"},
        BadCase{"[motor_encoder]\ndelay_ticks = 16\n", 2,
                "motor_encoder.delay_ticks: 16 is out of range (allowed 0 .. 15)"},
        BadCase{"[link_encoder]\ndelay_ticks = nan\n", 2,
                "link_encoder.delay_ticks: expected an integer"},
        BadCase{"[plant]\n\ngear_ratio = -3\n", 3,
                "plant.gear_ratio: -3 is out of range (allowed 1 .. 10000)"},
        BadCase{"[torque_sensor]\nnoise_std_nm = nan\n", 2, "noise_std_nm: nan is out of range"},
        BadCase{"[torque_sensor]\nnoise_std_nm = inf\n", 2, "out of range"},
        BadCase{"[plant]\nlink_locked = 1\n", 2, "expected true or false"},
        BadCase{
            "[safety]\ncommand_timeout_reaction = \"explode\"\n", 2,
            "safety.command_timeout_reaction: expected one of zero_torque, damp, hold_position"},
        BadCase{"plant = 3\n", 1, "plant: expected a table"},
        BadCase{"[plant\n", 1, ""},  // TOML syntax error, reported by the parser with its line
        // Cross-field checks run after binding, and still find the line.
        BadCase{"[controller.dob]\nfilter_time_constant_s = 0.0002\n", 2,
                "controller.dob.filter_time_constant_s: 0.0002 is not allowed (allowed control "
                "period..1 s)"},
        BadCase{"[limits]\nmin_angle_rad = 1.0\nmax_angle_rad = 0.5\n", 3, "limits.max_angle_rad"},
        BadCase{"[controller]\ntorque_ref_limit_nm = 100.0\n", 2,
                "controller.torque_ref_limit_nm"}));

}  // namespace
