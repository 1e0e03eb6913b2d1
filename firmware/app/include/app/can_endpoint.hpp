// The joint on the CAN bus: decodes host frames into Commands for the control tick (through the
// joint's SPSC queue) and publishes its telemetry, all through the generated protocol codec.
// service_rx() runs in the CAN receive context (interrupt or main loop), publish() after each
// tick. A rejected frame changes nothing but counters, and is answered with one error_report
// per tick where the protocol says so (docs/PROTOCOL.md): a frame the decoder rejects by
// service_rx(), else a command the joint refused in the tick (or found stale) by publish().
// Parameters: the endpoint answers the ones it owns (node id, CAN FD, telemetry rates, raw stream,
// storage, counters) at once; the joint's configuration parameters go through the joint's command
// queue, so they change between ticks (and a replayed log applies them at the same tick), and
// publish() sends their answers. store_parameters is slow work: the main loop takes the request
// (take_store_request) and reports the outcome (complete_store), which answers the host.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

#include "app/joint.hpp"
#include "hal/can_port.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

// Firmware version as the firmware_version parameter reports it: major << 16 | minor << 8 | patch.
#ifndef TJC_FIRMWARE_VERSION
#define TJC_FIRMWARE_VERSION 0u
#endif
inline constexpr uint32_t kFirmwareVersion = TJC_FIRMWARE_VERSION;

struct CanEndpointConfig {
  uint8_t node = 1;                      // 1..63
  bool fd = false;                       // send the FD layouts
  uint16_t telemetry_fast_divider = 1;   // telemetry_fast every N ticks; 0 = off
  uint16_t telemetry_slow_divider = 10;  // telemetry_slow every N ticks (100 Hz at 1 kHz)
  uint16_t heartbeat_divider = 100;      // heartbeat every N ticks (10 Hz); 0 = off
  bool raw_stream = false;               // raw_tick (+ raw_tick_torque/_output on classic CAN)
  bool storage_available = false;        // store_parameters is refused without storage
  // Bus-off: the joint latches can_bus_off (its reaction stops the link: nobody can command it);
  // a port the application restarts (hal::RecoverableCanPort) is restarted after this long, so
  // the fault report reaches the host. 0: never (the controller recovers on its own).
  uint16_t bus_off_recovery_ms = 100;
};

// What the param_load_status parameter reports (app/param_persistence.hpp sets it at boot).
enum class ParamLoadStatus : uint8_t {
  loaded = 0,          // the stored parameters are in effect
  no_record = 1,       // nothing stored yet: defaults
  no_valid_record = 2, // no usable record (corrupt, or written by a newer firmware): defaults
  bad_config = 3,      // the store's bank configuration is wrong: defaults
  rejected = 4,        // a record whose values this firmware refuses: defaults
  no_storage = 5,      // the board has no parameter storage
};

// heartbeat_period_ms <-> the heartbeat divider at a tick period (rounded to whole ticks).
constexpr uint32_t heartbeat_ticks_for_ms(uint32_t ms, uint32_t period_us) noexcept {
  return (ms * 1000u + period_us / 2) / period_us;
}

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
    watch_bus_state();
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
      v.frame_id = static_cast<uint16_t>(frame.id);
      v.frame_length = frame.length;
      const protocol::DecodeStatus s = protocol::decode_frame(frame.id, frame.payload(), v);
      counters_.count(s);
      const bool rejected = s != protocol::DecodeStatus::ok && s != protocol::DecodeStatus::ignored;
      if (rejected && !answered && protocol::should_answer_error(frame.id, config_.node)) {
        answered = true;
        send(protocol::make_error_report(frame.id, protocol::to_error_reason(s), frame.length,
                                         static_cast<uint16_t>(rejected_count())));
      }
      if (v.queue_full) ++queue_full_;
    }
    answered_ = answered;
  }

  // Publishes one tick's telemetry (telemetry_fast, the slower ones by divider, the raw tick) and
  // the answers to the joint parameters the tick handled. Runs right after the tick.
  void publish(const Telemetry& t) noexcept {
    ParamResult r;
    while (joint_.take_param_result(r)) send_param_response(r.id, r.type, r.bits, r.status);
    answer_refusals(t);
    if (config_.raw_stream) publish_raw(t);
    publish_telemetry(t);
  }

  // The main loop's side of store_parameters: true once per host request.
  bool take_store_request() noexcept {
    if (!store_requested_) return false;
    store_requested_ = false;
    return true;
  }
  // Answers the host's store_parameters write with the outcome.
  void complete_store(bool ok) noexcept {
    complete_store(ok ? protocol::ParamStatus::ok : protocol::ParamStatus::storage_error);
  }
  // The same with any status: `refused` when the board cannot store now (drive on, see
  // docs/FIRMWARE.md), ok or storage_error after trying.
  void complete_store(protocol::ParamStatus status) noexcept {
    send_param_response(static_cast<uint16_t>(protocol::ParamId::store_parameters),
                        protocol::ParamType::boolean, 0, status);
  }

  const CanEndpointConfig& config() const noexcept { return config_; }
  // The value of a parameter the endpoint owns (what param_read answers); false for the joint's.
  bool read_parameter(uint16_t id, uint32_t& bits) const noexcept {
    return read_own_parameter(id, bits);
  }
  // Set once at boot by the parameter persistence (the param_load_status parameter).
  void set_param_load_status(ParamLoadStatus s) noexcept { load_status_ = s; }
  uint32_t bus_off_count() const noexcept { return bus_off_count_; }
  // The node id a host wrote, in effect after the parameters are stored and the joint resets.
  uint8_t pending_node() const noexcept { return pending_node_; }

  const protocol::RxCounters& rx_counters() const noexcept { return counters_; }
  // Frames rejected: by the decoder (rx_counters()) and by the joint (refused or stale commands).
  uint32_t rejected_count() const noexcept { return counters_.rejected() + joint_rejected_; }
  uint32_t tx_failures() const noexcept { return tx_failures_; }
  uint32_t queue_full() const noexcept { return queue_full_; }

 private:
  // Bus-off: counted on the transition and passed to the joint (retried while its queue is full);
  // a port the application restarts is restarted after bus_off_recovery_ms.
  void watch_bus_state() noexcept {
    const hal::CanBusState state = port_.state();
    if (state == hal::CanBusState::bus_off && bus_state_ != hal::CanBusState::bus_off) {
      ++bus_off_count_;
      bus_off_pending_ = true;
      bus_off_since_us_ = now_us_;
    }
    bus_state_ = state;
    if (bus_off_pending_) {
      Command c{Command::Kind::raise_fault};
      c.param_bits = kFaultCanBusOff;
      if (joint_.submit(c)) bus_off_pending_ = false;
    }
    if constexpr (hal::RecoverableCanPort<Port>) {
      if (state == hal::CanBusState::bus_off && config_.bus_off_recovery_ms > 0 &&
          now_us_ - bus_off_since_us_ >= uint64_t{config_.bus_off_recovery_ms} * 1000u) {
        port_.recover();
        bus_off_since_us_ = now_us_;  // one attempt per recovery time
      }
    }
  }

  // The commands the joint refused since the last publish(): counted, and the last answered with
  // an error_report unless service_rx() answered a frame this tick (one per tick, docs/PROTOCOL.md).
  void answer_refusals(const Telemetry& t) noexcept {
    const bool answered = answered_;
    answered_ = false;
    if (t.refused_commands == seen_refusals_) return;
    joint_rejected_ += t.refused_commands - seen_refusals_;
    seen_refusals_ = t.refused_commands;
    if (answered || !protocol::should_answer_error(t.last_refused_id, config_.node)) return;
    send(protocol::make_error_report(t.last_refused_id, t.last_refused_reason,
                                     t.last_refused_length,
                                     static_cast<uint16_t>(rejected_count())));
  }

  void publish_raw(const Telemetry& t) noexcept {
    const auto& in = joint_.raw_inputs();
    const auto seq = static_cast<uint8_t>(t.tick & 0xFF);
    const auto commands = static_cast<uint8_t>(joint_.command_counters().taken() & 0xFF);
    protocol::RawTick raw;
    raw.seq = seq;
    raw.motor_counts = in.motor_counts;
    raw.link_code = in.link_code & 0xFFFFFFu;
    raw.torque_code = in.torque_code;
    raw.applied_torque_nm = in.applied_motor_torque_nm;
    raw.motor_torque_nm = t.motor_torque_nm;
    raw.command_count = commands;
    send(raw);
    if (fd_active()) return;  // the FD layout carries the whole tick
    protocol::RawTickTorque torque;
    torque.seq = seq;
    torque.torque_code = in.torque_code;
    torque.applied_torque_nm = in.applied_motor_torque_nm;
    send(torque);
    protocol::RawTickOutput output;
    output.seq = seq;
    output.motor_torque_nm = t.motor_torque_nm;
    output.command_count = commands;
    send(output);
  }

  void publish_telemetry(const Telemetry& t) noexcept {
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
    if (divides(config_.telemetry_fast_divider, t.tick)) send(fast);
    if (divides(config_.telemetry_slow_divider, t.tick)) {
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
    if (t.faults != seen_faults_) {  // a fault report on every change of the latched bits
      seen_faults_ = t.faults;
      fault_change_tick_ = t.tick;
    }
    if (seen_faults_ != last_faults_) {
      protocol::FaultReport report;
      report.faults = seen_faults_;
      report.new_faults = static_cast<uint16_t>(seen_faults_ & ~last_faults_);
      report.tick = fault_change_tick_;
      // Not sent (bus-off, queue full): tried again next tick, with the tick of the change and
      // the bits new since the last report that went out.
      if (send(report)) last_faults_ = seen_faults_;
    }
    if (divides(config_.heartbeat_divider, t.tick)) {
      protocol::Heartbeat hb;
      hb.state = fast.state;
      hb.mode = fast.mode;
      hb.counter = heartbeat_counter_++;
      hb.rx_rejected_count = static_cast<uint16_t>(rejected_count());
      send(hb);
    }
  }

  static bool divides(uint16_t divider, uint32_t tick) noexcept {
    return divider > 0 && tick % divider == 0;
  }
  bool fd_active() const noexcept { return config_.fd && port_.fd_enabled(); }

  void send_param_response(uint16_t id, protocol::ParamType type, uint32_t bits,
                           protocol::ParamStatus status) noexcept {
    protocol::ParamResponse r;
    r.param_id = id;
    r.type = type;
    r.value = status == protocol::ParamStatus::unknown_param ? 0u : bits;
    r.status = status;
    send(r);
  }

  // Parameters the endpoint owns; false for the joint's.
  bool read_own_parameter(uint16_t id, uint32_t& bits) const noexcept {
    using protocol::ParamId;
    const uint32_t period_us = tick_period_us();
    switch (static_cast<ParamId>(id)) {
      case ParamId::node_id:
        bits = pending_node_;
        return true;
      case ParamId::can_fd:
        bits = config_.fd ? 1u : 0u;
        return true;
      case ParamId::telemetry_fast_divider:
        bits = config_.telemetry_fast_divider;
        return true;
      case ParamId::telemetry_slow_divider:
        bits = config_.telemetry_slow_divider;
        return true;
      case ParamId::heartbeat_period_ms:
        bits = config_.heartbeat_divider * period_us / 1000u;
        return true;
      case ParamId::raw_stream:
        bits = config_.raw_stream ? 1u : 0u;
        return true;
      case ParamId::store_parameters:
        bits = 0;
        return true;
      case ParamId::firmware_version:
        bits = kFirmwareVersion;
        return true;
      case ParamId::uptime_ms:
        bits = static_cast<uint32_t>(now_us_ / 1000u);
        return true;
      case ParamId::rx_accepted_count:
        bits = counters_.accepted;
        return true;
      case ParamId::rx_rejected_count:
        bits = rejected_count();
        return true;
      case ParamId::can_tx_error_count:
        bits = port_.error_counters().tx;
        return true;
      case ParamId::can_rx_error_count:
        bits = port_.error_counters().rx;
        return true;
      case ParamId::can_bus_state:
        bits = static_cast<uint32_t>(port_.state());
        return true;
      case ParamId::can_bus_off_count:
        bits = bus_off_count_;
        return true;
      case ParamId::param_load_status:
        bits = static_cast<uint32_t>(load_status_);
        return true;
      default:
        break;
    }
    return false;
  }

  // Applies a checked write to a parameter the endpoint owns.
  protocol::ParamStatus write_own_parameter(uint16_t id, uint32_t bits) noexcept {
    using protocol::ParamId;
    switch (static_cast<ParamId>(id)) {
      case ParamId::node_id:
        pending_node_ = static_cast<uint8_t>(bits);
        break;
      case ParamId::can_fd:
        if (bits != 0 && !port_.fd_enabled()) return protocol::ParamStatus::refused;
        config_.fd = bits != 0;
        break;
      case ParamId::telemetry_fast_divider:
        config_.telemetry_fast_divider = static_cast<uint16_t>(bits);
        break;
      case ParamId::telemetry_slow_divider:
        config_.telemetry_slow_divider = static_cast<uint16_t>(bits);
        break;
      case ParamId::heartbeat_period_ms: {
        const uint32_t period_us = tick_period_us();
        const uint32_t ticks = heartbeat_ticks_for_ms(bits, period_us);
        if (bits != 0 && ticks == 0) return protocol::ParamStatus::refused;
        config_.heartbeat_divider = static_cast<uint16_t>(ticks > 0xFFFF ? 0xFFFF : ticks);
        break;
      }
      case ParamId::raw_stream:
        config_.raw_stream = bits != 0;
        break;
      case ParamId::store_parameters:
        if (bits == 0) break;  // nothing to do
        if (!config_.storage_available) return protocol::ParamStatus::refused;
        store_requested_ = true;
        return protocol::ParamStatus::ok;  // answered by complete_store()
      default:
        return protocol::ParamStatus::unknown_param;
    }
    return protocol::ParamStatus::ok;
  }

  uint32_t tick_period_us() const noexcept {
    const double us = joint_.config().control.period_s * 1e6;
    return us >= 1.0 ? static_cast<uint32_t>(us + 0.5) : 1u;
  }

  struct Visitor {
    CanEndpoint* self;
    bool queue_full = false;
    uint16_t frame_id = Command::kNotFromBus;  // the frame being decoded
    uint8_t frame_length = 0;

    void submit(Command c) {
      c.frame_id = frame_id;
      c.frame_length = frame_length;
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
    void on(const protocol::ParamRead& m, uint8_t) {
      const protocol::ParamInfo* info = protocol::find_parameter(m.param_id);
      if (info == nullptr) {
        self->send_param_response(m.param_id, protocol::ParamType::boolean, 0,
                                  protocol::ParamStatus::unknown_param);
        return;
      }
      uint32_t bits = 0;
      if (self->read_own_parameter(m.param_id, bits)) {
        self->send_param_response(m.param_id, info->type, bits, protocol::ParamStatus::ok);
        return;
      }
      Command c{Command::Kind::read_parameter};
      c.param_id = m.param_id;
      submit(c);
    }
    void on(const protocol::ParamWrite& m, uint8_t) {
      const protocol::ParamInfo* info = protocol::find_parameter(m.param_id);
      if (info == nullptr) {
        self->send_param_response(m.param_id, m.type, 0, protocol::ParamStatus::unknown_param);
        return;
      }
      uint32_t now = 0;
      if (!self->read_own_parameter(m.param_id, now)) {
        Command c{Command::Kind::write_parameter};  // the joint's: it checks everything itself
        c.param_id = m.param_id;
        c.param_type = m.type;
        c.param_bits = m.value;
        submit(c);
        return;
      }
      protocol::ParamStatus s = protocol::check_param_write(m);
      if (s == protocol::ParamStatus::ok) s = self->write_own_parameter(m.param_id, m.value);
      if (s == protocol::ParamStatus::ok &&
          static_cast<protocol::ParamId>(m.param_id) == protocol::ParamId::store_parameters &&
          m.value != 0) {
        return;  // answered when the main loop has stored (complete_store)
      }
      self->read_own_parameter(m.param_id, now);
      self->send_param_response(m.param_id, info->type, now, s);
    }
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
      r.raw_capable = true;
      self->send(r);
    }
  };

  template <class Msg>
  bool send(const Msg& m) noexcept {
    protocol::Frame f;
    const bool fd = fd_active();
    if (protocol::encode_frame(m, config_.node, fd, f) != protocol::EncodeStatus::ok) {
      ++tx_failures_;
      return false;
    }
    hal::CanFrame out{};
    out.id = f.id;
    out.fd = f.fd;
    out.brs = f.fd;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    if (port_.send(out) == hal::CanStatus::ok) return true;
    ++tx_failures_;
    return false;
  }

  Port& port_;
  JointT& joint_;
  CanEndpointConfig config_;
  protocol::RxCounters counters_{};
  uint64_t now_us_ = 0;
  uint32_t tx_failures_ = 0;
  uint32_t queue_full_ = 0;
  uint32_t joint_rejected_ = 0;  // commands the joint refused (answer_refusals)
  uint32_t seen_refusals_ = 0;   // Telemetry::refused_commands as last published
  bool answered_ = false;        // service_rx() sent an error_report since the last publish()
  uint16_t last_faults_ = 0;  // as last reported
  uint16_t seen_faults_ = 0;  // as the last telemetry had them
  uint32_t fault_change_tick_ = 0;
  uint32_t bus_off_count_ = 0;
  uint64_t bus_off_since_us_ = 0;
  hal::CanBusState bus_state_ = hal::CanBusState::error_active;
  bool bus_off_pending_ = false;
  ParamLoadStatus load_status_ = ParamLoadStatus::no_storage;
  uint8_t heartbeat_counter_ = 0;
  uint8_t pending_node_ = config_.node;
  bool store_requested_ = false;
};

}  // namespace tjc::app
