// The runner on the in-process SIL: checks pass and fail for real, safety limits abort, and the
// joint is left disabled with its parameters restored whatever happened.
#include "runner.hpp"

#include <gtest/gtest.h>

#include "checks.hpp"
#include "report.hpp"
#include "sil_config.hpp"

namespace {

using namespace tjc;
using namespace tjc::bench;

Scenario parse_or_die(const std::string& text) {
  Scenario sc;
  const auto issues = parse_scenario(text, "inline.toml", &sc);
  EXPECT_TRUE(issues.empty()) << (issues.empty() ? "" : issues[0].to_string());
  return sc;
}

const char* kStep = R"(
[scenario]
name = "step"
[[step]]
action = "set_param"
name = "pi_kp"
value = 0.05
[[step]]
action = "mode"
mode = "torque"
[[step]]
action = "enable"
[[step]]
label = "step"
action = "torque_step"
torque_nm = 3.0
duration_s = 0.5
[[check]]
kind = "rms_torque_error"
step = "step"
from_s = 0.2
max_nm = LIMIT
)";

std::string with_limit(const char* text, const char* limit) {
  std::string s = text;
  s.replace(s.find("LIMIT"), 5, limit);
  return s;
}

TEST(Runner, AStepPassesALooseBoundAndFailsATightOne) {
  for (const auto& [limit, pass] : {std::pair{"0.5", true}, std::pair{"0.0001", false}}) {
    const Scenario sc = parse_or_die(with_limit(kStep, limit));
    SilTarget target(sil::default_config(), sc.sil);
    const double kp_before = target.world().board(0).joint().config().control.pi.kp;
    const RunRecord r = run_scenario(sc, target, {});
    EXPECT_TRUE(r.setup_error.empty()) << r.setup_error;
    EXPECT_GT(r.fast.size(), 500u);
    const ScenarioResult res = evaluate(sc, r);
    EXPECT_EQ(res.passed, pass) << limit << ": " << res.checks[0].message;
    EXPECT_FALSE(std::isnan(res.checks[0].measured));
    // Left disabled, the gain as it was.
    EXPECT_EQ(target.world().board(0).joint().state(), app::DriveState::disabled);
    // (parameters travel as float32: the restored gain is the float nearest the original)
    EXPECT_EQ(static_cast<float>(target.world().board(0).joint().config().control.pi.kp),
              static_cast<float>(kp_before));
  }
}

TEST(Runner, ASafetyLimitAbortsTheRunAndDisablesTheJoint) {
  // 8 Nm on a free link swings it past 0.3 rad: the bench aborts before the joint would.
  const Scenario sc = parse_or_die(R"(
[scenario]
name = "swing"
[limits]
max_angle_rad = 0.3
[[step]]
action = "mode"
mode = "torque"
[[step]]
action = "enable"
[[step]]
label = "push"
action = "torque_step"
torque_nm = 8.0
duration_s = 3.0
)");
  SilTarget target(sil::default_config(), sc.sil);
  const RunRecord r = run_scenario(sc, target, {});
  EXPECT_TRUE(r.aborted);
  EXPECT_NE(r.abort_reason.find("link angle"), std::string::npos) << r.abort_reason;
  EXPECT_LT(r.end_s, 2.0) << "stopped early";
  EXPECT_EQ(target.world().board(0).joint().state(), app::DriveState::disabled);
  const ScenarioResult res = evaluate(sc, r);
  EXPECT_FALSE(res.passed);
}

TEST(Runner, InjectedFaultsReachTheSimulatedSensorsAndAreClearedAfterwards) {
  const Scenario sc = parse_or_die(R"(
[scenario]
name = "offset"
[[step]]
action = "mode"
mode = "torque"
[[step]]
action = "enable"
[[step]]
label = "before"
action = "torque_step"
torque_nm = 0.0
duration_s = 0.3
[[step]]
action = "inject"
fault = "torque_sensor_offset"
value = 0.4
[[step]]
label = "after"
action = "torque_step"
torque_nm = 0.0
duration_s = 0.3
)");
  SilTarget target(sil::default_config(), sc.sil);
  const RunRecord r = run_scenario(sc, target, {});
  ASSERT_TRUE(r.setup_error.empty());
  EXPECT_EQ(target.world().board(0).sim().faults().torque_sensor_offset_nm, 0.0)
      << "cleared at the end";
  // The sensor reading jumps by the offset; the torque loop then pulls the reading back to 0
  // (moving the true torque to -0.4 Nm), which takes longer than the first 5 ms.
  double before = 0, first = 0;
  int nb = 0, nf = 0;
  for (const Sample& s : r.fast) {
    if (s.step == 2 && s.t_s > r.spans[2].start_s + 0.2) {
      before += static_cast<double>(s.torque_nm);
      ++nb;
    }
    if (s.step == 4 && s.t_s < r.spans[4].start_s + 0.005) {
      first += static_cast<double>(s.torque_nm);
      ++nf;
    }
  }
  ASSERT_GT(nb, 10);
  ASSERT_GT(nf, 2);
  EXPECT_GT(first / nf - before / nb, 0.25);
}

TEST(Runner, ATargetThatDoesNotAnswerIsASetupError) {
  const Scenario sc = parse_or_die(with_limit(kStep, "1"));
  SilTarget target(sil::default_config(), sc.sil);
  target.world().bus().set_loss_probability(1.0);
  const RunRecord r = run_scenario(sc, target, {});
  EXPECT_FALSE(r.setup_error.empty());
  const ScenarioResult res = evaluate(sc, r);
  EXPECT_FALSE(res.error.empty());
  const std::string xml = junit_xml({res}, "sil");
  EXPECT_NE(xml.find("<error message="), std::string::npos) << xml;
  EXPECT_NE(xml.find("errors=\"1\""), std::string::npos) << xml;
}

TEST(Report, JunitNamesEveryScenarioAndItsFailures) {
  ScenarioResult ok;
  ok.scenario = "a<b";
  ok.passed = true;
  ScenarioResult bad;
  bad.scenario = "bad";
  bad.checks.push_back({"overshoot in 'step'", false, false, 30.0, 25.0, "30 % > 25 %"});
  ScenarioResult skipped;
  skipped.scenario = "inject";
  skipped.skipped = true;
  const std::string xml = junit_xml({ok, bad, skipped}, "can (vcan0, node 1)");
  EXPECT_NE(xml.find("tests=\"3\" failures=\"1\" errors=\"0\" skipped=\"1\""), std::string::npos)
      << xml;
  EXPECT_NE(xml.find("name=\"a&lt;b\""), std::string::npos);
  EXPECT_NE(xml.find("<failure message=\"overshoot in 'step': 30 % &gt; 25 %\">"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<skipped"), std::string::npos);
}

}  // namespace

// The shipped locked-link chirp: with the paper's Table 2 DOB gains (joint_sil's defaults) the
// torque loop resonates and resonance_peak fails it, though the bandwidth check alone passes;
// with the tuned gains it names (tools/joint_sil/configs/tuned.toml) both pass.
TEST(Runner, ResonancePeakFailsTheTable2ChirpAndPassesTheTunedOne) {
  Scenario sc;
  const std::string file = std::string(TJC_SCENARIOS) + "/torque-chirp-locked.toml";
  const auto issues = load_scenario(file, &sc);
  ASSERT_TRUE(issues.empty()) << issues[0].to_string();
  ASSERT_EQ(sc.sil.config, "../../joint_sil/configs/tuned.toml");
  sil::SilConfig tuned = sil::default_config();
  const auto config_issues =
      sil::load_config_file(std::string(TJC_SCENARIOS) + "/" + sc.sil.config, &tuned);
  ASSERT_TRUE(config_issues.empty()) << config_issues[0].to_string();
  for (const auto& [config, name] :
       {std::pair{sil::default_config(), "Table 2"}, std::pair{tuned, "tuned"}}) {
    SilTarget target(config, sc.sil);
    const ScenarioResult res = evaluate(sc, run_scenario(sc, target, {}));
    const CheckResult* peak = nullptr;
    const CheckResult* bandwidth = nullptr;
    for (const CheckResult& c : res.checks) {
      if (c.name.rfind("resonance_peak", 0) == 0) peak = &c;
      if (c.name.rfind("bandwidth", 0) == 0) bandwidth = &c;
    }
    ASSERT_NE(peak, nullptr);
    ASSERT_NE(bandwidth, nullptr);
    EXPECT_TRUE(bandwidth->passed) << name << ": " << bandwidth->message;
    const bool table2 = std::string(name) == "Table 2";
    EXPECT_EQ(peak->passed, !table2) << name << ": " << peak->message;
    EXPECT_EQ(res.passed, !table2) << name;
    if (table2) {
      EXPECT_GT(peak->measured, 3.0) << "a resonance several times the command";
    } else {
      EXPECT_LT(peak->measured, 1.41);
      EXPECT_GT(peak->measured, 0.8) << "the gain curve was measured";
    }
  }
}
