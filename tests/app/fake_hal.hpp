// A HAL bundle for application tests: devices return what the test sets and record what the
// firmware does.
#pragma once

#include <cstdint>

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
    float apply(float nm) {
      ++applies;
      last = nm;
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

}  // namespace tjc::test
