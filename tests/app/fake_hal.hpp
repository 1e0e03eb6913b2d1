// A HAL bundle for application tests: devices return what the test sets and record what the
// firmware does.
#pragma once

#include <cstdint>
#include <limits>

#include "app/joint_config.hpp"
#include "hal/joint_hal.hpp"

namespace tjc::test {

// Devices that return what the test sets and record what the firmware does.
struct FakeHal {
  struct MotorEncoder {
    int32_t counts = 0;
    int reads = 0;
    int32_t read_counts() {
      ++reads;
      return counts;
    }
  } motor_encoder;
  struct LinkEncoder {
    uint32_t code = 0;
    uint32_t cpr = 1u << 19;
    uint32_t read_code() { return code; }
    uint32_t counts_per_rev() const { return cpr; }
  } link_encoder;
  struct TorqueSensor {
    int32_t code = 0;
    int32_t read_code() { return code; }
    int32_t full_scale_code() const { return 32767; }
  } torque_sensor;
  struct Drive {
    float last = 0;
    int applies = 0, disables = 0;
    float max = 0.3f;
    bool broken_reply = false;  // answers NaN (a driver bug the joint must not feed back)
    float apply(float nm) {
      ++applies;
      last = nm;
      if (broken_reply) return std::numeric_limits<float>::quiet_NaN();
      return nm > max ? max : (nm < -max ? -max : nm);
    }
    void disable() {
      ++disables;
      last = 0;
    }
  } drive;
  struct Clock {
    uint64_t us = 0;
    uint64_t now_us() { return us; }
  } clock;
};
static_assert(hal::JointHal<FakeHal>);

// The fake's encoders, torque sensor and drive are set independently, with no spring between them
// and no motor that moves: the checks that compare them with a model of the elastic joint (and
// the DOB bound, which sees a blocked motor) are off. tests/safety runs them against the plant.
inline app::JointConfig without_model_checks(app::JointConfig c) {
  c.detection.deflection_mismatch_nm = 0;
  c.detection.torque_stuck_change_nm = 0;
  c.detection.torque_noise_limit_nm = 0;
  c.detection.encoder_deflection_limit_nm = 0;
  c.detection.dob_fault_limit_nm = 0;
  return c;
}

}  // namespace tjc::test
