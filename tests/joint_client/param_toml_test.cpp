// Parameter files (param_toml.hpp): what a joint's backup holds, that it reads back to the same
// bits, and that a bad file is refused whole with each issue's line.
#include "param_toml.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sil_transport.hpp"

namespace {

using namespace tjc;
namespace p = tjc::protocol;

const p::ParamInfo& info(const char* name) {
  return *client::JointClient::find_param(name);
}

TEST(ParamToml, ValuesAreLabelsBooleansIntegersAndShortestFloats) {
  EXPECT_EQ(client::param_toml_value(info("pi_kp"), p::param_bits(0.010878f)), "0.010878");
  EXPECT_EQ(client::param_toml_value(info("gear_ratio"), p::param_bits(100.0f)), "100.0");
  EXPECT_EQ(client::param_toml_value(info("command_timeout_reaction"), 1), "\"damp\"");
  EXPECT_EQ(client::param_toml_value(info("compensation"), 2), "\"friction\"");
  EXPECT_EQ(client::param_toml_value(info("raw_stream"), 1), "true");
  EXPECT_EQ(client::param_toml_value(info("torque_sensor_offset_code"), p::param_bits(-12)), "-12");
}

TEST(ParamToml, SharedKeysUseJointSilsNamesAndTheGainSetOfTheCompensation) {
  EXPECT_EQ(client::param_toml_key(info("pi_kp"), "friction"), "gains.friction.torque_kp");
  EXPECT_EQ(client::param_toml_key(info("pd_kd_nm_s_per_rad"), "dob"), "gains.dob.position_kd");
  EXPECT_EQ(client::param_toml_key(info("max_angle_rad"), "dob"), "limits.max_angle_rad");
  EXPECT_EQ(client::param_toml_key(info("heartbeat_period_ms"), "dob"),
            "board.heartbeat_period_ms");
  EXPECT_EQ(client::param_toml_key(info("node_id"), "dob"), "");    // loads onto any node
  EXPECT_EQ(client::param_toml_key(info("uptime_ms"), "dob"), "");  // read-only
}

TEST(ParamToml, AJointsBackupParsesBackToTheSameBits) {
  const std::vector<uint8_t> nodes{1};
  client::SilTransport bus(sil::default_config(), nodes, {});
  client::JointClient c(bus);
  const auto values = client::read_file_params(c, 1);
  ASSERT_TRUE(values) << values.error().message;
  const std::string text = client::format_params_toml(*values, {"a header"});
  EXPECT_EQ(text.rfind("# a header\n", 0), 0u);
  const client::ParsedParamFile parsed = client::parse_params_toml(text, "joint.toml", "dob");
  ASSERT_TRUE(parsed.issues.empty()) << parsed.issues.front().to_string();
  ASSERT_EQ(parsed.entries.size(), values->size());
  for (size_t i = 0; i < values->size(); ++i) {
    EXPECT_EQ(parsed.entries[i].info, (*values)[i].info);
    EXPECT_EQ(parsed.entries[i].bits, (*values)[i].bits) << parsed.entries[i].key;
  }
  EXPECT_TRUE(client::write_params(c, 1, parsed.entries, "joint.toml", false));
}

TEST(ParamToml, ABadFileIsRefusedWholeWithTheLineOfEachIssue) {
  const std::string text =
      "[gains.dob]\n"
      "torque_kp = 0.02\n"
      "torque_ki = \"fast\"\n"
      "[board]\n"
      "node_id = 3\n"
      "telemetry_fast_divider = 1.5\n"
      "[limits]\n"
      "max_angle_rad = 7.0\n"
      "[gains.none]\n"
      "torque_kp = 0.01\n";
  const client::ParsedParamFile parsed = client::parse_params_toml(text, "j.toml", "dob");
  EXPECT_TRUE(parsed.entries.empty());  // nothing to write, not even the good line 2
  std::vector<std::string> got;
  for (const auto& i : parsed.issues) got.push_back(i.to_string());
  const std::vector<std::string> want{
      "j.toml:3: gains.dob.torque_ki: expects a number",
      "j.toml:5: unknown key 'board.node_id' (node_id is not loadable)",
      "j.toml:6: board.telemetry_fast_divider: expects an integer",
      "j.toml:8: limits.max_angle_rad: 7.0 is outside -6.5..6.5 rad",
      "j.toml:10: unknown key 'gains.none.torque_kp' (a board holds one gain set: this file "
      "loads [gains.dob])",
  };
  EXPECT_EQ(got, want);
}

TEST(ParamToml, ASyntaxErrorNamesItsLine) {
  const client::ParsedParamFile parsed =
      client::parse_params_toml("[limits]\nmax_angle_rad = \n", "j.toml", "dob");
  ASSERT_EQ(parsed.issues.size(), 1u);
  EXPECT_EQ(parsed.issues[0].line, 2);
  EXPECT_TRUE(parsed.entries.empty());
}

}  // namespace
