// The telemetry messages of one tick, from the joint's Telemetry: the values clamped into the
// spec's signal ranges, and the fault report sent on every change of the latched bits. What goes
// out when (dividers, the raw stream, the bus) stays with the CAN endpoint (can_endpoint.hpp).
#pragma once

#include <cstdint>
#include <string_view>

#include "app/fault_table.hpp"
#include "app/joint_types.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

namespace endpoint_detail {

// The physical range of a signal, from the spec's signal table (telemetry is clamped into it:
// the codec refuses, never clips, and a saturated reading is better than a missing frame).
struct Range {
  float min, max;
};
constexpr Range signal_range(std::string_view message, std::string_view signal) {
  for (const protocol::SignalInfo& s : protocol::kSignals) {
    if (s.message == message && s.name == signal) {
      return {static_cast<float>(s.min), static_cast<float>(s.max)};
    }
  }
  return {0.0f, 0.0f};  // a name the spec does not have: caught by the static_asserts below
}
constexpr float clamp_to(float v, Range r) {
  return v < r.min ? r.min : (v > r.max ? r.max : v);
}

inline constexpr Range kTorque = signal_range("telemetry_fast", "joint_torque_nm");
inline constexpr Range kAngle = signal_range("telemetry_fast", "link_angle_rad");
inline constexpr Range kVelocity = signal_range("telemetry_fast", "link_velocity_rad_s");
inline constexpr Range kMotorTorque = signal_range("telemetry_fast", "motor_torque_nm");
inline constexpr Range kDob = signal_range("telemetry_fast", "dob_estimate_nm");
inline constexpr Range kMotorAngle = signal_range("telemetry_slow", "motor_angle_rad");
inline constexpr Range kTorqueRef = signal_range("telemetry_slow", "torque_ref_nm");
static_assert(kTorque.max > 0 && kAngle.max > 0 && kVelocity.max > 0 && kMotorTorque.max > 0 &&
                  kDob.max > 0 && kMotorAngle.max > 0 && kTorqueRef.max > 0,
              "telemetry signal names must match the protocol spec");

}  // namespace endpoint_detail

inline protocol::TelemetryFast telemetry_fast_of(const Telemetry& t) noexcept {
  using namespace endpoint_detail;
  protocol::TelemetryFast fast;
  fast.joint_torque_nm = clamp_to(t.joint_torque_nm, kTorque);
  fast.link_angle_rad = clamp_to(t.link_angle_rad, kAngle);
  fast.link_velocity_rad_s = clamp_to(t.link_velocity_rad_s, kVelocity);
  fast.state = static_cast<protocol::State>(t.state);
  fast.mode = static_cast<protocol::Mode>(t.mode);
  fast.seq = static_cast<uint8_t>(t.tick & 0x0F);
  fast.motor_torque_nm = clamp_to(t.motor_torque_nm, kMotorTorque);
  fast.dob_estimate_nm = clamp_to(t.dob_estimate_nm, kDob);
  fast.output_saturated = t.status & kStatusOutputSaturated;
  fast.torque_ref_limited = t.status & kStatusTorqueRefLimited;
  fast.dob_saturated = t.status & kStatusDobSaturated;
  return fast;
}

// `fast`: the same tick's telemetry_fast (the signals both carry, clamped once).
inline protocol::TelemetrySlow telemetry_slow_of(const Telemetry& t,
                                                 const protocol::TelemetryFast& fast) noexcept {
  using namespace endpoint_detail;
  protocol::TelemetrySlow slow;
  slow.motor_angle_rad = clamp_to(t.motor_angle_rad, kMotorAngle);
  slow.motor_torque_nm = fast.motor_torque_nm;
  slow.dob_estimate_nm = fast.dob_estimate_nm;
  slow.faults = static_cast<uint8_t>(t.faults & 0xFF);
  slow.torque_ref_nm = clamp_to(t.torque_ref_nm, kTorqueRef);
  slow.status = t.status;
  slow.last_sequence = t.last_sequence;
  return slow;
}

// A fault report on every change of the latched bits. One that was not sent (bus-off, queue
// full) is due again next tick, with the tick of the change and the bits new since the last
// report that went out.
class FaultReports {
 public:
  // True when a report is due: `report` is it; sent() after it went out.
  bool due(const Telemetry& t, protocol::FaultReport& report) noexcept {
    if (t.faults != seen_faults_) {
      seen_faults_ = t.faults;
      change_tick_ = t.tick;
    }
    if (seen_faults_ == last_faults_) return false;
    report.faults = seen_faults_;
    report.new_faults = static_cast<uint16_t>(seen_faults_ & ~last_faults_);
    report.tick = change_tick_;
    return true;
  }
  void sent() noexcept { last_faults_ = seen_faults_; }

 private:
  uint16_t last_faults_ = 0;  // as last reported
  uint16_t seen_faults_ = 0;  // as the last telemetry had them
  uint32_t change_tick_ = 0;
};

}  // namespace tjc::app
