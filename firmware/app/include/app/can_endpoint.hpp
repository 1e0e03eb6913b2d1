// The joint on the CAN bus: decodes host frames into Commands for the control tick (through the
// joint's SPSC queue) and publishes its telemetry, all through the generated protocol codec.
// service_rx() runs in the CAN receive context (interrupt or main loop), publish() after each
// tick. A rejected frame changes nothing but counters, and is answered with one error_report
// per service_rx() call where the protocol says so (docs/PROTOCOL.md).
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "app/joint.hpp"
#include "hal/can_port.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

struct CanEndpointConfig {
  uint8_t node = 1;                      // 1..63
  bool fd = false;                       // send the FD layouts
  uint16_t telemetry_slow_divider = 10;  // telemetry_slow every N ticks (100 Hz at 1 kHz)
  uint16_t heartbeat_divider = 100;      // heartbeat every N ticks (10 Hz)
};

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

constexpr Command::Kind to_kind(protocol::Command c) {
  switch (c) {
    case protocol::Command::ready:
      return Command::Kind::ready;
    case protocol::Command::enable:
      return Command::Kind::enable;
    case protocol::Command::quick_stop:
      return Command::Kind::quick_stop;
    case protocol::Command::clear_faults:
      return Command::Kind::clear_faults;
    case protocol::Command::select_mode:
      return Command::Kind::select_mode;
    case protocol::Command::disable:
      break;
  }
  return Command::Kind::disable;
}

}  // namespace endpoint_detail

template <hal::CanPort Port, class JointT>
class CanEndpoint {
 public:
  CanEndpoint(Port& port, JointT& joint, const CanEndpointConfig& config) noexcept
      : port_(port), joint_(joint), config_(config) {}

  // Drains the receive queue. `now_us` is the joint's clock (for the timestamp echo).
  void service_rx(uint64_t now_us) noexcept {
    now_us_ = now_us;
    bool answered = false;
    hal::CanFrame frame;
    while (port_.receive(frame) == hal::CanStatus::ok) {
      if (frame.extended || frame.remote) {  // not part of the protocol
        ++counters_.ignored;
        continue;
      }
      const uint8_t node = protocol::node_of(frame.id);
      if (node != config_.node && node != protocol::kBroadcastNode) {
        ++counters_.ignored;
        continue;
      }
      Visitor v{this};
      const protocol::DecodeStatus s = protocol::decode_frame(frame.id, frame.payload(), v);
      counters_.count(s);
      const bool rejected = s != protocol::DecodeStatus::ok && s != protocol::DecodeStatus::ignored;
      if (rejected && !answered && protocol::should_answer_error(frame.id, config_.node)) {
        answered = true;
        send(protocol::make_error_report(frame.id, protocol::to_error_reason(s), frame.length,
                                         static_cast<uint16_t>(counters_.rejected())));
      }
      if (v.queue_full) ++queue_full_;
    }
  }

  // Publishes one tick's telemetry: telemetry_fast every tick, the slower ones by divider.
  void publish(const Telemetry& t) noexcept {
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
    send(fast);
    if (config_.telemetry_slow_divider > 0 && t.tick % config_.telemetry_slow_divider == 0) {
      protocol::TelemetrySlow slow;
      slow.motor_angle_rad = clamp_to(t.motor_angle_rad, kMotorAngle);
      slow.motor_torque_nm = fast.motor_torque_nm;
      slow.dob_estimate_nm = fast.dob_estimate_nm;
      slow.faults = static_cast<uint8_t>(t.faults & 0xFF);
      slow.torque_ref_nm = clamp_to(t.torque_ref_nm, kTorqueRef);
      slow.status = t.status;
      slow.last_sequence = t.last_sequence;
      send(slow);
    }
    if (t.faults != last_faults_) {  // a fault report on every change of the latched bits
      protocol::FaultReport report;
      report.faults = t.faults;
      report.new_faults = static_cast<uint16_t>(t.faults & ~last_faults_);
      report.tick = t.tick;
      send(report);
      last_faults_ = t.faults;
    }
    if (config_.heartbeat_divider > 0 && t.tick % config_.heartbeat_divider == 0) {
      protocol::Heartbeat hb;
      hb.state = fast.state;
      hb.mode = fast.mode;
      hb.counter = heartbeat_counter_++;
      hb.rx_rejected_count = static_cast<uint16_t>(counters_.rejected());
      send(hb);
    }
  }

  const protocol::RxCounters& rx_counters() const noexcept { return counters_; }
  uint32_t tx_failures() const noexcept { return tx_failures_; }
  uint32_t queue_full() const noexcept { return queue_full_; }

 private:
  struct Visitor {
    CanEndpoint* self;
    bool queue_full = false;

    void submit(const Command& c) {
      if (!self->joint_.submit(c)) queue_full = true;
    }
    void on(const protocol::StateCommand& m, uint8_t) {
      Command c{endpoint_detail::to_kind(m.command)};
      c.mode = m.mode == protocol::Mode::position ? ControlMode::position : ControlMode::torque;
      submit(c);
    }
    void on(const protocol::TorqueSetpoint& m, uint8_t) {
      Command c{Command::Kind::torque_setpoint};
      c.torque_nm = m.torque_nm;
      c.sequence = m.sequence;
      submit(c);
    }
    void on(const protocol::PositionSetpoint& m, uint8_t) {
      Command c{Command::Kind::position_setpoint};
      c.angle_rad = m.angle_rad;
      c.velocity_rad_s = m.velocity_rad_s;
      c.torque_ff_nm = m.torque_ff_nm;
      c.sequence = m.sequence;
      submit(c);
    }
    void on(const protocol::TorqueGroup& m, uint8_t) {
      const int slot = static_cast<int>(self->config_.node) - (4 * m.group + 1);
      const int slots = m.fd ? 8 : 4;
      if (slot < 0 || slot >= slots) return;  // this group commands other joints
      Command c{Command::Kind::torque_setpoint};
      c.torque_nm = m.torque_nm[static_cast<size_t>(slot)];
      c.sequence = m.sequence;
      submit(c);
    }
    void on(const protocol::HostHeartbeat&, uint8_t) { submit(Command{Command::Kind::heartbeat}); }
    void on(const protocol::EchoRequest& m, uint8_t) {
      protocol::EchoReply r;
      r.host_time_us = m.host_time_us;
      r.joint_time_us = static_cast<uint32_t>(self->now_us_);
      self->send(r);
    }
    void on(const protocol::VersionRequest&, uint8_t) {
      protocol::VersionResponse r;
      r.protocol_major = protocol::kProtocolVersionMajor;
      r.protocol_minor = protocol::kProtocolVersionMinor;
      r.spec_hash = protocol::kSpecHash;
      r.fd_capable = self->port_.fd_enabled();
      r.raw_capable = false;  // the raw-input stream is not wired yet
      self->send(r);
    }
  };

  template <class Msg>
  void send(const Msg& m) noexcept {
    protocol::Frame f;
    const bool fd = config_.fd && port_.fd_enabled();
    if (protocol::encode_frame(m, config_.node, fd, f) != protocol::EncodeStatus::ok) {
      ++tx_failures_;
      return;
    }
    hal::CanFrame out{};
    out.id = f.id;
    out.fd = f.fd;
    out.brs = f.fd;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    if (port_.send(out) != hal::CanStatus::ok) ++tx_failures_;
  }

  Port& port_;
  JointT& joint_;
  CanEndpointConfig config_;
  protocol::RxCounters counters_{};
  uint64_t now_us_ = 0;
  uint32_t tx_failures_ = 0;
  uint32_t queue_full_ = 0;
  uint16_t last_faults_ = 0;
  uint8_t heartbeat_counter_ = 0;
};

}  // namespace tjc::app
