// Configuration validation (src/config_validation.cpp): every field of ControllerConfig and its
// nested configs, non-finite and out of range, is rejected with that field's name; the defaults
// and the paper's configurations are valid; consistency checks name the field to change.
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "closed_loop.hpp"
#include "control/joint_controller.hpp"

namespace tjc::control {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct FieldCase {
  const char* field;                                   // the name the error must carry
  std::function<void(ControllerConfig&, double)> set;  // writes the value into the config
  std::vector<double> bad;                             // besides NaN and +-inf
  std::vector<double> good;                            // accepted (with the rest default)
};

std::vector<FieldCase> field_cases() {
  using C = ControllerConfig;
  return {
      {"period_s", [](C& c, double v) { c.period_s = v; }, {0.0, -1e-3, 9e-6, 0.11}, {1e-3, 2e-3}},
      {"motor_counts_per_rev",
       [](C& c, double v) { c.motor_counts_per_rev = v; },
       {0.0, 3.9, -16384, 1.1e9},
       {4.0, 4096, 16384}},
      {"link_counts_per_rev",
       [](C& c, double v) { c.link_counts_per_rev = v; },
       {0.0, 3.0, -1.0, 2e10},
       {4.0, 524288, 1e10}},
      {"max_motor_velocity_rad_s",
       [](C& c, double v) { c.max_motor_velocity_rad_s = v; },
       {0.0, 0.5, -900, 2e5},
       {1.0, 900}},
      {"motor_velocity_filter_s",
       [](C& c, double v) { c.motor_velocity_filter_s = v; },
       {-1e-3, 1.5},
       {0.0, 0.002, 1.0}},
      {"link_velocity_filter_s",
       [](C& c, double v) { c.link_velocity_filter_s = v; },
       {-1e-9, 2.0},
       {0.0, 0.005}},
      {"torque_ref_limit_nm",
       [](C& c, double v) { c.torque_ref_limit_nm = v; },
       {0.0, 5e-4, -40, 2e4},
       {1e-3, 40}},
      {"pi.kp", [](C& c, double v) { c.pi.kp = v; }, {-1e-3, 101}, {0.0, 0.0109, 100}},
      {"pi.ki", [](C& c, double v) { c.pi.ki = v; }, {-1.0, 1.1e4}, {0.0, 1.04}},
      {"pi.output_min_nm",
       [](C& c, double v) { c.pi.output_min_nm = v; },
       {0.1, -101},
       {-0.3, -100}},
      {"pi.output_max_nm", [](C& c, double v) { c.pi.output_max_nm = v; }, {-0.1, 101}, {0.3, 100}},
      {"dob.nominal_inertia_kg_m2",
       [](C& c, double v) { c.dob.nominal_inertia_kg_m2 = v; },
       {0.0, -33.3e-7, 1e-11, 1.5},
       {33.3e-7, 1e-10}},
      {"dob.nominal_damping_nm_s_per_rad",
       [](C& c, double v) { c.dob.nominal_damping_nm_s_per_rad = v; },
       {-1e-6, 1.1},
       {0.0, 1.14e-5}},
      {"dob.filter_time_constant_s",
       [](C& c, double v) { c.dob.filter_time_constant_s = v; },
       {0.0, -3e-3, 9.9e-4, 1.1},
       {1e-3, 3e-3, 1.0}},
      {"dob.q_order",
       [](C& c, double v) { c.dob.q_shape.order = static_cast<int>(v); },
       {1, 7, 0, -3},
       {3, 6}},
      {"dob.q_numerator_order",
       [](C& c, double v) { c.dob.q_shape.numerator_order = static_cast<int>(v); },
       {2, 3, -1},
       {0, 1}},
      {"dob.estimate_limit_nm",
       [](C& c, double v) { c.dob.estimate_limit_nm = v; },
       {0.0, 1e-7, -0.3, 101},
       {0.3, 1e-6}},
      {"pd.kp_nm_per_rad",
       [](C& c, double v) { c.pd.kp_nm_per_rad = v; },
       {-1.0, 1.1e4},
       {0.0, 8.0}},
      {"pd.kd_nm_s_per_rad",
       [](C& c, double v) { c.pd.kd_nm_s_per_rad = v; },
       {-0.1, 1.1e3},
       {0.4}},
      {"pd.gravity_torque_nm",
       [](C& c, double v) { c.pd.gravity_torque_nm = v; },
       {-1.0, 2e3},
       {0.0, 11.47}},
      {"friction.coulomb_nm",
       [](C& c, double v) { c.friction.coulomb_nm = v; },
       {-1e-3, 11},
       {0.0, 4e-3}},
      {"friction.viscous_nm_s_per_rad",
       [](C& c, double v) { c.friction.viscous_nm_s_per_rad = v; },
       {-1e-6, 1.5},
       {0.0, 3.1e-5}},
      {"friction.tanh_sharpness_s_per_rad",
       [](C& c, double v) { c.friction.tanh_sharpness_s_per_rad = v; },
       {0.0, 1e-4, -70, 2e4},
       {70, 1e-3, 1e4}},
      {"friction_ff.velocity_band_rad_s",
       [](C& c, double v) { c.friction_ff.velocity_band_rad_s = v; },
       {0.0, 1e-4, -5, 2e4},
       {5, 1e-3, 1e4}},
  };
}

TEST(Config, DefaultAndPaperConfigurationsAreValid) {
  const ConfigError e = validate(ControllerConfig{});
  EXPECT_FALSE(e) << (e.field ? e.field : "");
  for (Compensation c : {Compensation::none, Compensation::dob, Compensation::friction}) {
    EXPECT_FALSE(validate(test::paper_config(c))) << static_cast<int>(c);
  }
  EXPECT_FALSE(validate(PiConfig{}, 1e-3));
  EXPECT_FALSE(validate(DobConfig{}, 1e-3));
  EXPECT_FALSE(validate(PdConfig{}));
  EXPECT_FALSE(validate(FrictionCompensatorConfig{}));
}

TEST(Config, EveryFieldRejectsNonFiniteAndOutOfRangeValuesByName) {
  for (const FieldCase& fc : field_cases()) {
    std::vector<double> bad = fc.bad;
    const bool integer_field = std::string(fc.field).find("q_") != std::string::npos;
    if (!integer_field) {  // the Q shape is two ints: no NaN to give
      bad.insert(bad.end(), {kNan, kInf, -kInf});
    }
    for (double v : bad) {
      ControllerConfig cfg;
      fc.set(cfg, v);
      const ConfigError e = validate(cfg);
      ASSERT_TRUE(e) << fc.field << " = " << v;
      EXPECT_STREQ(e.field, fc.field) << "value " << v;
      ASSERT_NE(e.allowed, nullptr);
      EXPECT_GT(std::string(e.allowed).size(), 0u);
      if (std::isnan(v)) {
        EXPECT_TRUE(std::isnan(e.value)) << fc.field;
      } else {
        EXPECT_EQ(e.value, v) << fc.field;
      }
      // The controller refuses it too, naming the same field, and stays unconfigured.
      JointController<float> c;
      const ConfigError ce = c.configure(cfg);
      ASSERT_TRUE(ce);
      EXPECT_STREQ(ce.field, fc.field);
      EXPECT_FALSE(c.configured());
    }
    for (double v : fc.good) {
      ControllerConfig cfg;
      fc.set(cfg, v);
      const ConfigError e = validate(cfg);
      EXPECT_FALSE(e) << fc.field << " = " << v << " rejected as " << (e.field ? e.field : "");
    }
  }
}

TEST(Config, CompensationOutsideTheEnumIsRejected) {
  ControllerConfig cfg;
  cfg.compensation = static_cast<Compensation>(3);
  const ConfigError e = validate(cfg);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "compensation");
  EXPECT_EQ(e.value, 3.0);
}

TEST(Config, InvertedOrEmptyPiLimitsAreRejected) {
  ControllerConfig cfg;
  cfg.pi.output_min_nm = 0.3;  // swapped
  cfg.pi.output_max_nm = -0.3;
  ConfigError e = validate(cfg);
  ASSERT_TRUE(e);
  EXPECT_EQ(std::string(e.field).rfind("pi.output_", 0), 0u) << e.field;
  cfg.pi.output_min_nm = 0.0;  // each in its own range, but an empty interval
  cfg.pi.output_max_nm = 0.0;
  e = validate(cfg);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "pi.output_max_nm");
}

TEST(Config, FilterTimeConstantBelowThePeriodIsRejected) {
  ControllerConfig cfg;
  cfg.period_s = 2e-3;
  cfg.dob.filter_time_constant_s = 1.9e-3;
  ConfigError e = validate(cfg);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "dob.filter_time_constant_s");
  cfg.dob.filter_time_constant_s = 2e-3;  // equal is the accepted edge
  EXPECT_FALSE(validate(cfg));
}

TEST(Config, EncoderIncrementsMustFitTheFixedPointRange) {
  // 900 rad/s at 1 kHz with 16384 counts/rev is 2347 counts per period: fine. 131072 counts/rev
  // makes it 18775 > 16384: rejected, naming the speed to lower.
  ControllerConfig cfg;
  EXPECT_FALSE(validate(cfg));
  cfg.motor_counts_per_rev = 131072;
  const ConfigError e = validate(cfg);
  ASSERT_TRUE(e);
  EXPECT_STREQ(e.field, "max_motor_velocity_rad_s");
  cfg.max_motor_velocity_rad_s = 780;  // 16273 counts per period
  EXPECT_FALSE(validate(cfg));
}

}  // namespace
}  // namespace tjc::control
