// Scenario files: what parses, and that every mistake is reported with its line.
#include "scenario.hpp"

#include <gtest/gtest.h>

#include <string>

namespace {

using namespace tjc::bench;

std::vector<tjc::sil::ConfigIssue> parse(const std::string& text, Scenario* out) {
  return parse_scenario(text, "test.toml", out);
}

const char* kValid = R"(
[scenario]
name = "step"
expect_faults = ["command_timeout"]

[sil]
controller = "friction"
link = "locked"
seed = 7

[limits]
max_joint_torque_nm = 12.5

[[step]]
action = "mode"
mode = "torque"

[[step]]
action = "enable"

[[step]]
label = "up"
action = "torque_chirp"
amplitude_nm = 2.0
f0_hz = 1.0
f1_hz = 30.0
sweep = "log"
duration_s = 3.0

[[step]]
action = "inject"
fault = "torque_sensor_offset"
value = 0.5

[[check]]
kind = "bandwidth"
step = "up"
min_hz = 8.0
)";

TEST(Scenario, AValidFileParsesIntoStepsAndChecks) {
  Scenario sc;
  const auto issues = parse(kValid, &sc);
  ASSERT_TRUE(issues.empty()) << issues.front().to_string();
  EXPECT_EQ(sc.name, "step");
  ASSERT_EQ(sc.steps.size(), 4u);
  EXPECT_EQ(sc.steps[0].action, Action::mode);
  EXPECT_EQ(sc.steps[0].mode, "torque");
  EXPECT_EQ(sc.steps[1].label, "step 2") << "default label";
  EXPECT_EQ(sc.steps[2].action, Action::torque_chirp);
  EXPECT_TRUE(sc.steps[2].log_sweep);
  EXPECT_DOUBLE_EQ(sc.steps[2].f1_hz, 30.0);
  EXPECT_EQ(sc.steps[3].injection, Injection::torque_sensor_offset);
  EXPECT_TRUE(sc.needs_sil());
  ASSERT_EQ(sc.checks.size(), 1u);
  EXPECT_EQ(sc.checks[0].kind, CheckKind::bandwidth);
  EXPECT_DOUBLE_EQ(sc.checks[0].limit, 8.0);
  EXPECT_EQ(sc.sil.controller, tjc::control::Compensation::friction);
  EXPECT_TRUE(sc.sil.link_locked);
  EXPECT_EQ(sc.sil.seed, 7u);
  EXPECT_DOUBLE_EQ(sc.limits.max_joint_torque_nm, 12.5);
  EXPECT_EQ(sc.expected_faults, std::vector<std::string>{"command_timeout"});
}

struct BadCase {
  const char* text;
  int line;
  const char* message;  // a part of the message
};

TEST(Scenario, MistakesAreReportedWithTheirLineAndWhatWasExpected) {
  const BadCase cases[] = {
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"jump\"\n", 3, "is not one of enable"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"torque_step\"\nduration_s = 1.0\n", 3,
       "'torque_nm' is required"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"torque_step\"\ntorque_nm = \"5\"\n"
       "duration_s = 1\n",
       5, "expected a number"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"hold\"\nduration_s = 1\ntorqe_nm = 1\n", 6,
       "unknown key 'step[1].torqe_nm'"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"hold\"\nduration_s = 1\n[[check]]\n"
       "kind = \"overshoot\"\nstep = \"nope\"\nmax_percent = 5\n",
       6, "no step is labelled 'nope'"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"hold\"\nduration_s = -1\n", 5,
       "out of range"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"inject\"\nfault = \"gremlins\"\n", 3,
       "fault 'gremlins' is not one of"},
      {"[scenario]\nname = \"x\"\n[[step]]\naction = \"hold\"\nduration_s = 1\n[sil]\nlink = "
       "\"wobbly\"\n",
       6, "expected free or locked"},
      {"[scenario]\nname = \"x\"\n[[step]\n", 3, ""},  // TOML syntax error
      {"[scenario]\ndescription = \"no name\"\n[[step]]\naction = \"enable\"\n", 1,
       "name is required"},
  };
  for (const BadCase& c : cases) {
    Scenario sc;
    sc.name = "untouched";
    const auto issues = parse(c.text, &sc);
    ASSERT_FALSE(issues.empty()) << c.text;
    bool found = false;
    for (const auto& i : issues) {
      if (i.line == c.line && i.message.find(c.message) != std::string::npos) found = true;
    }
    EXPECT_TRUE(found) << "expected line " << c.line << " '" << c.message << "' for\n"
                       << c.text << "got: " << issues.front().to_string();
    EXPECT_EQ(sc.name, "untouched") << "an invalid file changes nothing";
    EXPECT_EQ(issues.front().file, "test.toml");
  }
}

TEST(Scenario, TheShippedSuiteParses) {
  for (const char* name :
       {"paper-dob", "paper-friction", "torque-step-free", "torque-step-locked",
        "torque-chirp-free", "torque-chirp-locked", "disturbance-rejection", "command-timeout",
        "quick-stop", "lost-commands", "overload", "fault-torque-sensor-stuck",
        "fault-torque-sensor-drift", "fault-encoder-slip"}) {
    Scenario sc;
    const std::string path = std::string(TJC_SCENARIOS) + "/" + name + ".toml";
    const auto issues = load_scenario(path, &sc);
    EXPECT_TRUE(issues.empty()) << path << ": " << (issues.empty() ? "" : issues[0].to_string());
    EXPECT_EQ(sc.name, name);
  }
}

}  // namespace
