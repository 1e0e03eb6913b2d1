// jointctl calibrate's verdicts: what at rest is usable, the zeros it gives, and which direction
// disagrees with the drive.
#include "calibration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace {

using namespace tjc::commission;

struct Rest {
  std::vector<double> torque, link, velocity;
  explicit Rest(std::size_t n, double torque_nm = 0.3, double link_rad = 0.01) {
    for (std::size_t i = 0; i < n; ++i) {
      // Deterministic "noise" of about 0.05 Nm.
      torque.push_back(torque_nm + 0.05 * std::sin(static_cast<double>(i) * 1.7));
      link.push_back(link_rad);
      velocity.push_back(0.0);
    }
  }
  RestResult judge(const RestLimits& l = {}) const {
    return judge_rest({torque, link, velocity}, l);
  }
};

TEST(CalibrationRest, AQuietJointGivesItsMeanAndNoError) {
  const RestResult r = Rest(1000).judge();
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_NEAR(r.torque_mean_nm, 0.3, 1e-3);
  EXPECT_NEAR(r.torque_std_nm, 0.05 / std::sqrt(2.0), 3e-3);
  EXPECT_NEAR(r.link_mean_rad, 0.01, 1e-12);
}

TEST(CalibrationRest, NoiseDriftMotionAndTooFewSamplesAreRefusedAndNamed) {
  Rest noisy(1000);
  for (std::size_t i = 0; i < noisy.torque.size(); ++i) noisy.torque[i] += (i % 2 ? 0.5 : -0.5);
  EXPECT_NE(noisy.judge().error.find("too noisy"), std::string::npos) << noisy.judge().error;

  Rest drifting(1000);
  for (std::size_t i = 0; i < drifting.torque.size(); ++i)
    drifting.torque[i] += 2e-4 * static_cast<double>(i);
  EXPECT_NE(drifting.judge().error.find("drifts"), std::string::npos) << drifting.judge().error;

  Rest moving(1000);
  for (std::size_t i = 0; i < moving.link.size(); ++i)
    moving.link[i] += 1e-5 * static_cast<double>(i);
  EXPECT_NE(moving.judge().error.find("not at rest"), std::string::npos);

  Rest swinging(1000);
  swinging.velocity[500] = 0.5;
  EXPECT_NE(swinging.judge().error.find("not at rest"), std::string::npos);

  EXPECT_NE(Rest(10).judge().error.find("too little telemetry"), std::string::npos);

  Rest broken(1000);
  broken.torque[3] = NAN;
  EXPECT_NE(broken.judge().error.find("non-finite"), std::string::npos);
}

TEST(CalibrationZeros, TheOffsetReadsTheRestAsZeroInEitherSensorDirection) {
  const RestResult r = Rest(1000, 0.5, -0.2).judge();
  SensorCalibration now;
  now.offset_code = 10;
  now.nm_per_code = 50.0 / 32768.0;
  now.link_zero_offset_rad = 0.05;
  ZeroResult z = zeros_from_rest(r, now, true);
  EXPECT_TRUE(z.error.empty()) << z.error;
  // torque = (code - offset) nm_per_code: 0.5 Nm more code means an offset 328 codes higher.
  EXPECT_EQ(z.offset_code, 10 + 328);
  EXPECT_NEAR(z.link_zero_offset_rad, 0.05 - 0.2, 1e-9);
  now.torque_inverted = true;  // torque = -(code - offset) nm_per_code
  z = zeros_from_rest(r, now, false);
  EXPECT_EQ(z.offset_code, 10 - 328);
  EXPECT_DOUBLE_EQ(z.link_zero_offset_rad, 0.05) << "kept";
  now.link_zero_offset_rad = 3.1;
  EXPECT_NE(zeros_from_rest(Rest(1000, 0.0, 0.2).judge(), now, true).error.find("link zero"),
            std::string::npos);
}

TEST(CalibrationDirections, EachDisagreementIsNamedWithTheValueToWrite) {
  EXPECT_TRUE(judge_directions({5.0, 0.03, 0.7}, false, false, false).error.empty());
  DirectionResult r = judge_directions({-5.0, 0.03, 0.7}, false, false, false);
  EXPECT_EQ(r.motor_ok, false);
  EXPECT_EQ(r.link_ok, true);
  EXPECT_NE(r.error.find("motor_encoder_inverted = true"), std::string::npos) << r.error;
  r = judge_directions({5.0, -0.03, -0.7}, false, true, false);
  EXPECT_NE(r.error.find("link_encoder_inverted = false"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("torque_sensor_inverted = true"), std::string::npos) << r.error;
  EXPECT_EQ(r.error.find("motor"), std::string::npos) << r.error;
  // A blocked link: the link cannot be told, and that is said.
  r = judge_directions({5.0, 0.0, 0.7}, false, false, false);
  EXPECT_FALSE(r.link_ok.has_value());
  EXPECT_NE(r.error.find("moved too little"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("link encoder"), std::string::npos) << r.error;
}

}  // namespace
