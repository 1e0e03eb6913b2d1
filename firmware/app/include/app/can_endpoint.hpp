// The joint on the CAN bus: decodes host frames into Commands for the control tick (through the
// joint's SPSC queue) and publishes its telemetry, all through the generated protocol codec.
// service_rx() runs in the CAN receive context (interrupt or main loop), publish() after each
// tick. A rejected frame changes nothing but counters, and is answered with one error_report
// per tick where the protocol says so (docs/PROTOCOL.md): a frame the decoder rejects by
// service_rx(), else a command the joint refused in the tick (or found stale) by publish().
// Parameters: the endpoint answers the ones it owns (node id, CAN FD, telemetry rates, raw stream,
// storage, counters) at once; the joint's configuration parameters go through the joint's command
// queue, so they change between ticks (and a replayed log applies them at the same tick), and
// publish() sends their answers; the configuration ones are bound once in endpoint_parameters.hpp.
// store_parameters is slow work: the main loop's app::ParamStoreFlow takes the request
// (take_store_request) and reports the outcome (complete_store), which answers the host; in
// between, enables are refused (store_pending). Bus-off recovery: watch_bus_state(). Restarts:
// update_command reset / enter_bootloader with the drive off is accepted and answered here, and
// the main loop restarts (take_restart_request); the bootloader does the rest of an update
// (firmware/boot, docs/FIRMWARE.md).
#pragma once

#include <algorithm>
#include <cstdint>
#include <span>

#include "app/endpoint_parameters.hpp"
#include "app/joint.hpp"
#include "app/telemetry_frames.hpp"
#include "hal/can_port.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

// Firmware version as the firmware_version parameter reports it: major << 16 | minor << 8 | patch.
#ifndef TJC_FIRMWARE_VERSION
#define TJC_FIRMWARE_VERSION 0u
#endif
inline constexpr uint32_t kFirmwareVersion = TJC_FIRMWARE_VERSION;

namespace endpoint_detail {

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

// Every FD layout of the spec has a length an FD frame carries (the DLC steps: hal/can_port.hpp).
static_assert(std::ranges::all_of(protocol::kMessages, [](const protocol::MessageInfo& m) {
  return hal::valid_fd_length(m.fd_length);
}));
// What a host asked the board to restart into (update_command reset / enter_bootloader).
enum class RestartRequest : uint8_t { none, reset, bootloader };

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
      if (v.refused) {
        ++refused_;  // decoded, not accepted
      } else {
        counters_.count(s);
      }
      const bool rejected =
          v.refused || (s != protocol::DecodeStatus::ok && s != protocol::DecodeStatus::ignored);
      if (rejected && !answered && protocol::should_answer_error(frame.id, config_.node)) {
        answered = true;
        const protocol::ErrorReason reason =
            v.refused ? protocol::ErrorReason::refused : protocol::to_error_reason(s);
        send(protocol::make_error_report(frame.id, reason, frame.length,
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
  // From an accepted store_parameters write until complete_store(), every enable is refused
  // (error_report refused): the store runs with the drive off (app/param_store_flow.hpp).
  bool store_pending() const noexcept { return store_pending_; }
  // Answers the host's store_parameters write with the outcome (`refused` when the board cannot
  // store now, ok or storage_error after trying) and lets enables through again.
  void complete_store(protocol::ParamStatus status) noexcept {
    store_pending_ = false;
    send_param_response(static_cast<uint16_t>(protocol::ParamId::store_parameters),
                        protocol::ParamType::boolean, 0, status);
  }

  // The main loop's side of update_command reset / enter_bootloader: once per accepted request,
  // after its answer was queued (the board restarts once it is on the bus).
  RestartRequest take_restart_request() noexcept {
    const RestartRequest r = restart_;
    restart_ = RestartRequest::none;
    return r;
  }
  // The running image's version (firmware_version, update_status): the build's by default; a
  // target whose image header says otherwise (joint_sil's simulated slot) sets it at boot.
  void set_firmware_version(uint32_t version) noexcept { firmware_version_ = version; }
  uint32_t firmware_version() const noexcept { return firmware_version_; }
  // update_status.value answering op status: the board id the bootloader checks images against.
  void set_board_id(uint32_t id) noexcept { board_id_ = id; }
  // Heartbeats the port took: a board confirms its update image after the first (its CAN works).
  uint32_t heartbeats_sent() const noexcept { return heartbeats_sent_; }
  // A target whose main loop acts on take_restart_request() says so; until then reset and
  // enter_bootloader are answered wrong_state (no restart, no bootloader on this target).
  void enable_restart() noexcept { restart_supported_ = true; }

  const CanEndpointConfig& config() const noexcept { return config_; }
  // The value of a parameter the endpoint owns (what param_read answers); false for the joint's.
  bool read_parameter(uint16_t id, uint32_t& bits) const noexcept {
    return read_own_parameter(id, bits);
  }
  // The configuration as its parameters read (what a store saves): the node id as written.
  CanEndpointConfig parameters() const noexcept { return parameter_view(); }
  // Set once at boot by the parameter persistence (the param_load_status parameter).
  void set_param_load_status(ParamLoadStatus s) noexcept { load_status_ = s; }
  uint32_t bus_off_count() const noexcept { return bus_off_count_; }
  // The node id a host wrote, in effect after the parameters are stored and the joint resets.
  uint8_t pending_node() const noexcept { return pending_node_; }

  const protocol::RxCounters& rx_counters() const noexcept { return counters_; }
  // Valid frames the endpoint refused in this state (counted in rx_rejected_count too).
  uint32_t refused() const noexcept { return refused_; }
  // Bus-off recovery: requests made (one per episode, plus retries) and retries after a request
  // that did not get the controller off bus-off within bus_off_recovery_timeout_ms.
  uint32_t recovery_requests() const noexcept { return recovery_requests_; }
  uint32_t recovery_retries() const noexcept { return recovery_retries_; }
  // Frames rejected: by the decoder (rx_counters()), by the endpoint (refused()) and by the joint
  // (refused or stale commands).
  uint32_t rejected_count() const noexcept {
    return counters_.rejected() + refused_ + joint_rejected_;
  }
  uint32_t tx_failures() const noexcept { return tx_failures_; }
  uint32_t queue_full() const noexcept { return queue_full_; }

 private:
  // Bus-off: counted on the transition and passed to the joint (retried while its queue is full).
  // A port the application restarts is asked to recover once per episode, bus_off_recovery_ms
  // after it went bus-off; then the controller is left to run its recovery sequence, which a
  // second request would start over (bxCAN: INRQ, RM0090 32.7.6). Only if it is still bus-off
  // bus_off_recovery_timeout_ms after the request is the request repeated (counted).
  void watch_bus_state() noexcept {
    const hal::CanBusState state = port_.state();
    if (state == hal::CanBusState::bus_off && bus_state_ != hal::CanBusState::bus_off) {
      ++bus_off_count_;
      bus_off_pending_ = true;
      bus_off_since_us_ = now_us_;
      recovery_requested_ = false;
    }
    bus_state_ = state;
    if (bus_off_pending_) {
      Command c{Command::Kind::raise_fault};
      c.param_bits = kFaultCanBusOff;
      if (joint_.submit(c)) bus_off_pending_ = false;
    }
    if constexpr (hal::RecoverableCanPort<Port>) {
      if (state != hal::CanBusState::bus_off || config_.bus_off_recovery_ms == 0) return;
      const uint64_t since_us = now_us_ - bus_off_since_us_;
      if (!recovery_requested_) {
        if (since_us < uint64_t{config_.bus_off_recovery_ms} * 1000u) return;
      } else if (config_.bus_off_recovery_timeout_ms == 0 ||
                 since_us < uint64_t{config_.bus_off_recovery_timeout_ms} * 1000u) {
        return;  // the controller is running the sequence: leave it alone (0: for good)
      } else {
        ++recovery_retries_;
      }
      (void)port_.recover();  // false (the controller did not take it): retried after the timeout
      ++recovery_requests_;
      recovery_requested_ = true;
      bus_off_since_us_ = now_us_;  // from here: the wait for the controller
    }
  }

  // The commands the joint refused since the last publish(): counted, and the last answered with
  // an error_report unless service_rx() answered a frame this tick (one per tick,
  // docs/PROTOCOL.md).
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
    const protocol::TelemetryFast fast = telemetry_fast_of(t);
    if (divides(config_.telemetry_fast_divider, t.tick)) send(fast);
    if (divides(config_.telemetry_slow_divider, t.tick)) send(telemetry_slow_of(t, fast));
    protocol::FaultReport report;
    if (fault_reports_.due(t, report) && send(report)) fault_reports_.sent();
    if (divides(config_.heartbeat_divider, t.tick)) {
      protocol::Heartbeat hb;
      hb.state = fast.state;
      hb.mode = fast.mode;
      hb.counter = heartbeat_counter_++;
      hb.rx_rejected_count = static_cast<uint16_t>(rejected_count());
      if (send(hb)) ++heartbeats_sent_;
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

  // The endpoint's configuration as its parameters say: the node id as written (in effect after
  // a store and a reset), the rest as in effect now.
  CanEndpointConfig parameter_view() const noexcept {
    CanEndpointConfig c = config_;
    c.node = pending_node_;
    return c;
  }

  // Parameters the endpoint owns; false for the joint's.
  bool read_own_parameter(uint16_t id, uint32_t& bits) const noexcept {
    if (read_endpoint_parameter(parameter_view(), tick_period_us(), id, bits)) return true;
    using protocol::ParamId;
    switch (static_cast<ParamId>(id)) {
      case ParamId::store_parameters:
        bits = 0;
        return true;
      case ParamId::firmware_version:
        bits = firmware_version_;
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
    if (static_cast<protocol::ParamId>(id) == protocol::ParamId::store_parameters) {
      if (bits == 0) return protocol::ParamStatus::ok;  // nothing to do
      if (!config_.storage_available) return protocol::ParamStatus::refused;
      store_requested_ = true;
      store_pending_ = true;             // enables refused from here until complete_store()
      return protocol::ParamStatus::ok;  // answered by complete_store()
    }
    CanEndpointConfig next = parameter_view();
    switch (write_endpoint_parameter(next, tick_period_us(), id, bits)) {
      case EndpointWrite::not_endpoint:
        return protocol::ParamStatus::unknown_param;
      case EndpointWrite::refused:
        return protocol::ParamStatus::refused;
      case EndpointWrite::ok:
        break;
    }
    if (static_cast<protocol::ParamId>(id) == protocol::ParamId::can_fd && next.fd &&
        !port_.fd_enabled()) {
      return protocol::ParamStatus::refused;  // the FD layouts need an FD port
    }
    pending_node_ = next.node;
    next.node = config_.node;  // the node id changes at the next boot
    config_ = next;
    return protocol::ParamStatus::ok;
  }

  uint32_t tick_period_us() const noexcept {
    return period_us_of(joint_.config().control.period_s);
  }

  struct Visitor {
    CanEndpoint* self;
    bool queue_full = false;
    bool refused = false;  // valid, but not allowed now (answered with error_report refused)
    uint16_t frame_id = Command::kNotFromBus;  // the frame being decoded
    uint8_t frame_length = 0;

    void submit(Command c) {
      c.frame_id = frame_id;
      c.frame_length = frame_length;
      if (!self->joint_.submit(c)) queue_full = true;
    }
    void on(const protocol::StateCommand& m, uint8_t) {
      Command c{endpoint_detail::to_kind(m.command)};
      if (c.kind == Command::Kind::enable && self->store_pending_) {
        refused = true;  // the drive stays off until the store is over (ParamStoreFlow)
        return;
      }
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
    // The application takes status, reset and enter_bootloader (drive off only: a restart stops
    // the drive wherever it is); the rest of an update is the bootloader's. update_data has no
    // handler here: the application ignores it (decoding its 61 bytes would cost the real image
    // ~1.3 KiB of flash).
    void on(const protocol::UpdateCommand& m, uint8_t) {
      protocol::UpdateStatus r;
      r.state = protocol::BootState::application;
      r.result = protocol::UpdateResult::ok;
      r.value = self->board_id_;
      switch (m.op) {
        case protocol::UpdateOp::status:
          break;
        case protocol::UpdateOp::reset:
        case protocol::UpdateOp::enter_bootloader: {
          const DriveState s = self->joint_.state();
          if (!self->restart_supported_) {
            r.result = protocol::UpdateResult::wrong_state;
            break;
          }
          if (s != DriveState::disabled && s != DriveState::ready) {
            r.result = protocol::UpdateResult::drive_enabled;
            break;
          }
          self->restart_ = m.op == protocol::UpdateOp::reset ? RestartRequest::reset
                                                             : RestartRequest::bootloader;
          break;
        }
        default:
          r.result = protocol::UpdateResult::not_bootloader;
          break;
      }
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
  FaultReports fault_reports_{};
  uint32_t bus_off_count_ = 0;
  uint64_t bus_off_since_us_ = 0;  // the episode's start, then the last recovery request
  hal::CanBusState bus_state_ = hal::CanBusState::error_active;
  bool bus_off_pending_ = false;
  bool recovery_requested_ = false;  // in this bus-off episode
  uint32_t recovery_requests_ = 0;
  uint32_t recovery_retries_ = 0;
  ParamLoadStatus load_status_ = ParamLoadStatus::no_storage;
  uint8_t heartbeat_counter_ = 0;
  uint32_t heartbeats_sent_ = 0;
  uint8_t pending_node_ = config_.node;
  bool store_requested_ = false;
  bool store_pending_ = false;
  RestartRequest restart_ = RestartRequest::none;
  bool restart_supported_ = false;
  uint32_t firmware_version_ = kFirmwareVersion;
  uint32_t board_id_ = 0;
  uint32_t refused_ = 0;  // valid frames refused (an enable during a store)
};

}  // namespace tjc::app
