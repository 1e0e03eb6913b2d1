// The joint application: one instance per joint, a template over the HAL bundle and the scalar.
// tick() is the 1 kHz interrupt's body, in the order ARCHITECTURE.md gives:
//   read sensors -> estimate -> reference -> torque PI + compensation -> limits and faults
//   -> actuate -> telemetry snapshot.
// Commands arrive from another context (CAN receive interrupt, host thread) through a lock-free
// SPSC queue and are applied at the start of the reference stage. Nothing here allocates, blocks,
// throws or calls through a vtable.
#pragma once

#include <cstdint>

#include "app/joint_config.hpp"
#include "app/joint_parameters.hpp"
#include "app/spsc_queue.hpp"
#include "control/joint_controller.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"
#include "hal/joint_hal.hpp"

namespace tjc::app {

// The drive state machine (CiA 402 vocabulary, simplified for a torque joint):
//   disabled --ready--> ready --enable--> enabled --quick_stop--> quick_stop
//   any --disable--> disabled (except fault);  any --fault--> fault --clear_faults--> disabled
// `enable` from disabled passes through ready. quick_stop damps the link, then holds it; enable
// resumes from there. A fault applies its reaction and stays latched until clear_faults.
enum class DriveState : uint8_t { disabled = 0, ready = 1, enabled = 2, quick_stop = 3, fault = 4 };
enum class ControlMode : uint8_t { torque = 0, position = 1 };

// Latched fault bits; the joint is in the fault state while any is set.
enum FaultBit : uint16_t {
  kFaultOverTorque = 1u << 0,
  kFaultOverSpeed = 1u << 1,
  kFaultPositionLimit = 1u << 2,
  kFaultInvalidInput = 1u << 3,
  kFaultTorqueSensorRange = 1u << 4,
  kFaultCommandTimeout = 1u << 5,
  kFaultHeartbeatLoss = 1u << 6,
};
inline constexpr uint16_t kSensorFaults = kFaultInvalidInput | kFaultTorqueSensorRange;

// Status bits of one tick (not latched).
enum StatusBit : uint8_t {
  kStatusOutputSaturated = 1u << 0,
  kStatusTorqueRefLimited = 1u << 1,
  kStatusDobSaturated = 1u << 2,
};

struct Command {
  enum class Kind : uint8_t {
    ready,              // disabled -> ready (CiA 402 "shutdown")
    enable,             // -> enabled (from disabled, ready or quick_stop)
    disable,            // -> disabled (from anything but fault)
    quick_stop,         // enabled -> quick_stop
    clear_faults,       // fault -> disabled
    select_mode,        // torque or position; allowed in any state but fault
    torque_setpoint,    // joint torque reference
    position_setpoint,  // angle + velocity feed-forward
    heartbeat,          // host alive
    read_parameter,     // a joint parameter by id: answered through take_param_result()
    write_parameter,    // checked (id, access, type, range, consistency, drive off) then applied
  };
  Kind kind = Kind::disable;
  ControlMode mode = ControlMode::torque;  // select_mode
  uint8_t sequence = 0;  // setpoints: a repeat of the last accepted value is stale
  float torque_nm = 0;   // torque_setpoint
  float angle_rad = 0;   // position_setpoint
  float velocity_rad_s = 0;
  float torque_ff_nm = 0;  // position_setpoint: added to the PD output (e.g. a dynamics model)
  uint16_t param_id = 0;   // read_parameter, write_parameter
  protocol::ParamType param_type = protocol::ParamType::boolean;  // write_parameter
  uint32_t param_bits = 0;                                        // write_parameter
};

// The answer to a read_parameter or write_parameter command.
struct ParamResult {
  uint16_t id = 0;
  protocol::ParamType type = protocol::ParamType::boolean;
  uint32_t bits = 0;  // the parameter's value now
  protocol::ParamStatus status = protocol::ParamStatus::unknown_param;
};

// One tick's snapshot, in float SI units whatever the control scalar.
struct Telemetry {
  uint32_t tick = 0;
  float link_angle_rad = 0;
  float link_velocity_rad_s = 0;
  float motor_angle_rad = 0;  // motor side, multi-turn
  float joint_torque_nm = 0;  // torque sensor
  float torque_ref_nm = 0;
  float motor_torque_nm = 0;  // command sent to the drive
  float applied_motor_torque_nm = 0;
  float compensation_nm = 0;  // tau_e or tau_F^
  float dob_estimate_nm = 0;  // tau_e, also while another compensation is active
  float angle_ref_rad = 0;
  DriveState state = DriveState::disabled;
  ControlMode mode = ControlMode::torque;
  uint16_t faults = 0;
  uint8_t status = 0;
  uint8_t last_sequence = 0;       // of the last accepted setpoint
  uint32_t command_age_ticks = 0;  // since the last fresh setpoint
};

struct CommandCounters {
  uint32_t accepted = 0;
  uint32_t rejected = 0;  // out of range, non-finite, not allowed in this state
  uint32_t stale = 0;     // setpoints repeating the last sequence number
  uint32_t dropped = 0;   // queue full
  uint32_t taken() const noexcept { return accepted + rejected + stale; }  // off the queue
};

template <hal::JointHal Hal, typename S>
class Joint {
 public:
  using Ops = control::ScalarOps<S>;
  static constexpr std::size_t kCommandQueueDepth = 16;

  explicit Joint(Hal& hal) noexcept : hal_(hal) {}

  // Validates and applies a configuration; the joint is disabled afterwards with its faults
  // cleared. On error nothing changes and the joint stays as it was.
  control::ConfigError configure(const JointConfig& config) noexcept {
    if (const control::ConfigError e = apply_config(config)) return e;
    configured_ = true;
    first_tick_ = true;
    faults_ = 0;
    enter_state(DriveState::disabled);
    return {};
  }

  // Producer side (another context). Returns false if the queue is full.
  bool submit(const Command& command) noexcept {
    if (queue_.push(command)) return true;
    ++counters_.dropped;
    return false;
  }

  // Consumer side of the parameter answers (the context that publishes telemetry).
  bool take_param_result(ParamResult& result) noexcept { return results_.pop(result); }

  void tick() noexcept {
    if (!configured_) return;
    // 1. Read sensors.
    const int32_t motor_counts = hal_.motor_encoder.read_counts();
    const uint32_t link_code = hal_.link_encoder.read_code();
    const int32_t torque_code = hal_.torque_sensor.read_code();
    inputs_.motor_counts = motor_counts;
    inputs_.link_code = link_code;
    inputs_.torque_code = torque_code;
    tick_body(motor_counts, link_code, torque_code);
  }

  const Telemetry& telemetry() const noexcept { return telemetry_; }
  // The last tick's HAL inputs as read and what the drive answered (the raw-tick stream).
  struct RawInputs {
    int32_t motor_counts = 0;
    uint32_t link_code = 0;
    int32_t torque_code = 0;
    float applied_motor_torque_nm = 0;  // the drive's reply to the tick's command
  };
  const RawInputs& raw_inputs() const noexcept { return inputs_; }
  DriveState state() const noexcept { return state_; }
  ControlMode mode() const noexcept { return mode_; }
  uint16_t faults() const noexcept { return faults_; }
  const CommandCounters& command_counters() const noexcept { return counters_; }
  const JointConfig& config() const noexcept { return config_; }

 private:
  // Coefficients and controller from a validated configuration; state, faults and estimator
  // history stay (used by configure() and by parameter writes with the drive off).
  control::ConfigError apply_config(const JointConfig& config) noexcept {
    if (const control::ConfigError e = validate(config)) return e;
    if (const control::ConfigError e = controller_.configure(config.control)) return e;
    config_ = config;
    const double two_pi = 2.0 * control::kPi;
    link_rad_per_count_ = Ops::coef(two_pi / config.control.link_counts_per_rev);
    motor_rad_per_count_f_ = static_cast<float>(two_pi / config.control.motor_counts_per_rev);
    nm_per_code_ = Ops::coef(config.torque_sensor.nm_per_code);
    max_torque_ = Ops::from_double(config.limits.max_joint_torque_nm);
    max_velocity_ = Ops::from_double(config.limits.max_link_velocity_rad_s);
    min_angle_ = Ops::from_double(config.limits.min_angle_rad);
    max_angle_ = Ops::from_double(config.limits.max_angle_rad);
    margin_ = Ops::from_double(config.limits.angle_margin_rad);
    torque_ref_limit_ = static_cast<float>(config.control.torque_ref_limit_nm);
    damping_ = Ops::coef(config.safety.damping_nm_s_per_rad);
    hold_velocity_ = Ops::from_double(config.safety.quick_stop_hold_velocity_rad_s);
    const double period = config.control.period_s;
    command_timeout_ticks_ = ticks_for(config.safety.command_timeout_s, period);
    heartbeat_timeout_ticks_ = ticks_for(config.safety.heartbeat_timeout_s, period);
    return {};
  }

  void tick_body(int32_t motor_counts, uint32_t link_code, int32_t torque_code) noexcept {
    // 2. Estimate: increments (wrap-safe), multi-turn angles, calibrated torque.
    if (first_tick_) {
      last_motor_counts_ = motor_counts;
      last_link_code_ = link_code;
      link_counts_ = static_cast<int32_t>(link_code);
      if (link_counts_ > static_cast<int32_t>(hal_.link_encoder.counts_per_rev() / 2)) {
        link_counts_ -= static_cast<int32_t>(hal_.link_encoder.counts_per_rev());
      }
      first_tick_ = false;
    }
    const auto motor_delta = static_cast<int32_t>(static_cast<uint32_t>(motor_counts) -
                                                  static_cast<uint32_t>(last_motor_counts_));
    last_motor_counts_ = motor_counts;
    motor_counts_total_ += motor_delta;
    const int32_t link_delta = wrap_link_delta(link_code);
    last_link_code_ = link_code;
    link_counts_ += link_delta;

    control::ControlInput<S> in;
    in.motor_counts_delta = motor_delta;
    in.link_counts_delta = link_delta;
    in.link_angle_rad = Ops::scale_int(link_counts_, link_rad_per_count_);
    in.joint_torque_nm =
        Ops::scale_int(torque_code - config_.torque_sensor.offset_code, nm_per_code_);
    in.applied_motor_torque_nm = applied_;

    // 3. Reference: queued commands and timeouts first, then what the state asks for.
    link_angle_ = in.link_angle_rad;
    drain_commands();
    check_timeouts();
    const Behaviour b = behaviour();
    in.torque_ref_nm = torque_ref_;
    in.angle_ref_rad =
        b.loop == control::LoopMode::position && b.holding ? hold_angle_ : angle_ref_;
    in.velocity_ref_rad_s = b.holding ? S{} : velocity_ref_;
    in.torque_ff_nm = b.holding ? S{} : torque_ff_;
    if (b.damping) in.torque_ref_nm = -(link_velocity_ * damping_);
    if (!b.active) in.torque_ref_nm = in.joint_torque_nm;  // keep the estimators running

    // 4. Torque loop.
    control::ControlOutput<S> out = controller_.step(b.loop, in);
    link_velocity_ = out.link_velocity_rad_s;

    // 5. Limits and faults.
    uint16_t new_faults = 0;
    if (out.invalid_input) new_faults |= kFaultInvalidInput;
    if (abs(in.joint_torque_nm) > max_torque_) new_faults |= kFaultOverTorque;
    if (torque_code >= hal_.torque_sensor.full_scale_code() ||
        torque_code <= -hal_.torque_sensor.full_scale_code()) {
      new_faults |= kFaultTorqueSensorRange;
    }
    if (abs(out.link_velocity_rad_s) > max_velocity_) new_faults |= kFaultOverSpeed;
    if (in.link_angle_rad < min_angle_ - margin_ || max_angle_ + margin_ < in.link_angle_rad) {
      new_faults |= kFaultPositionLimit;
    }
    if (new_faults != 0) raise_fault(new_faults, config_.safety.limit_fault_reaction);
    if (state_ == DriveState::quick_stop && !quick_stop_holding_ &&
        abs(out.link_velocity_rad_s) < hold_velocity_) {
      quick_stop_holding_ = true;  // slow enough: hold where it is
      hold_angle_ = in.link_angle_rad;
    }

    // 6. Actuate (a fault raised this tick already changed the behaviour).
    S command{};
    if (!behaviour().active) {
      hal_.drive.disable();
      applied_ = S{};
      inputs_.applied_motor_torque_nm = 0.0f;
      controller_.reset(S{});
    } else {
      command = out.motor_torque_nm;
      inputs_.applied_motor_torque_nm = hal_.drive.apply(Ops::to_float(command));
      applied_ = Ops::from_float(inputs_.applied_motor_torque_nm);
    }
    ++command_age_ticks_;
    ++heartbeat_age_ticks_;

    // 7. Telemetry snapshot.
    Telemetry& t = telemetry_;
    t.tick = tick_count_++;
    t.link_angle_rad = Ops::to_float(in.link_angle_rad);
    t.link_velocity_rad_s = Ops::to_float(out.link_velocity_rad_s);
    t.motor_angle_rad = static_cast<float>(motor_counts_total_) * motor_rad_per_count_f_;
    t.joint_torque_nm = Ops::to_float(in.joint_torque_nm);
    t.torque_ref_nm = behaviour().active ? Ops::to_float(out.torque_ref_nm) : 0.0f;
    t.motor_torque_nm = Ops::to_float(command);
    t.applied_motor_torque_nm = Ops::to_float(applied_);
    t.compensation_nm = Ops::to_float(out.compensation_nm);
    t.dob_estimate_nm = Ops::to_float(controller_.dob_estimate());
    t.angle_ref_rad = Ops::to_float(in.angle_ref_rad);
    t.state = state_;
    t.mode = mode_;
    t.faults = faults_;
    t.status = static_cast<uint8_t>((out.output_saturated ? kStatusOutputSaturated : 0) |
                                    (out.torque_ref_limited ? kStatusTorqueRefLimited : 0) |
                                    (out.dob_saturated ? kStatusDobSaturated : 0));
    t.last_sequence = last_sequence_;
    t.command_age_ticks = command_age_ticks_;
  }

  // What the tick does in the current state.
  struct Behaviour {
    bool active;  // drive on
    control::LoopMode loop;
    bool damping;  // tau_r = -d q'
    bool holding;  // position loop on hold_angle_
  };

  Behaviour behaviour() const noexcept {
    using control::LoopMode;
    switch (state_) {
      case DriveState::enabled:
        return {true, mode_ == ControlMode::position ? LoopMode::position : LoopMode::torque, false,
                false};
      case DriveState::quick_stop:
        return quick_stop_holding_ ? Behaviour{true, LoopMode::position, false, true}
                                   : Behaviour{true, LoopMode::torque, true, false};
      case DriveState::fault:
        return reaction_behaviour(fault_reaction_);
      case DriveState::disabled:
      case DriveState::ready:
        break;
    }
    return {false, LoopMode::torque, false, false};
  }

  static Behaviour reaction_behaviour(Reaction r) noexcept {
    switch (r) {
      case Reaction::damp:
        return {true, control::LoopMode::torque, true, false};
      case Reaction::hold_position:
        return {true, control::LoopMode::position, false, true};
      case Reaction::zero_torque:
        break;
    }
    return {false, control::LoopMode::torque, false, false};
  }

  static uint32_t ticks_for(double seconds, double period_s) noexcept {
    return seconds > 0.0 ? static_cast<uint32_t>(seconds / period_s + 0.5) : 0u;
  }

  static S abs(S v) noexcept { return v < S{} ? -v : v; }

  int32_t wrap_link_delta(uint32_t code) const noexcept {
    const auto cpr = static_cast<int32_t>(hal_.link_encoder.counts_per_rev());
    int32_t d = static_cast<int32_t>(code) - static_cast<int32_t>(last_link_code_);
    if (d > cpr / 2) d -= cpr;
    if (d < -cpr / 2) d += cpr;
    return d;
  }

  static bool finite(float v) noexcept { return v == v && v - v == 0.0f; }

  void drain_commands() noexcept {
    Command c;
    while (queue_.pop(c)) {
      switch (apply_command(c)) {
        case Outcome::accepted:
          ++counters_.accepted;
          break;
        case Outcome::rejected:
          ++counters_.rejected;
          break;
        case Outcome::stale:
          ++counters_.stale;
          break;
      }
    }
  }

  enum class Outcome : uint8_t { accepted, rejected, stale };

  Outcome apply_command(const Command& c) noexcept {
    using K = Command::Kind;
    const bool faulted = state_ == DriveState::fault;
    switch (c.kind) {
      case K::heartbeat:
        heartbeat_age_ticks_ = 0;
        return Outcome::accepted;
      case K::read_parameter:
      case K::write_parameter: {
        const ParamResult r = c.kind == K::read_parameter ? read_parameter(c.param_id)
                                                          : write_parameter(c);
        results_.push(r);  // lost only if the publisher stopped draining (the host times out)
        return r.status == protocol::ParamStatus::ok ? Outcome::accepted : Outcome::rejected;
      }
      case K::clear_faults:
        if (!faulted) return Outcome::accepted;  // nothing latched: harmless
        faults_ = 0;
        enter_state(DriveState::disabled);
        return Outcome::accepted;
      case K::ready:
        if (state_ != DriveState::disabled && state_ != DriveState::ready) return Outcome::rejected;
        enter_state(DriveState::ready);
        return Outcome::accepted;
      case K::enable:
        if (faulted) return Outcome::rejected;
        if (state_ != DriveState::enabled) enter_state(DriveState::enabled);
        return Outcome::accepted;
      case K::disable:
        if (faulted) return Outcome::rejected;  // only clear_faults leaves the fault state
        enter_state(DriveState::disabled);
        return Outcome::accepted;
      case K::quick_stop:
        if (state_ != DriveState::enabled) return Outcome::rejected;
        enter_state(DriveState::quick_stop);
        return Outcome::accepted;
      case K::select_mode:
        if (faulted) return Outcome::rejected;
        if (c.mode != ControlMode::torque && c.mode != ControlMode::position) {
          return Outcome::rejected;
        }
        if (c.mode != mode_) {
          mode_ = c.mode;
          hold_here();  // position mode starts holding where the link is, torque mode at zero
        }
        return Outcome::accepted;
      case K::torque_setpoint:
        if (!finite(c.torque_nm) || c.torque_nm > torque_ref_limit_ ||
            c.torque_nm < -torque_ref_limit_) {
          return Outcome::rejected;
        }
        if (stale(c.sequence)) return Outcome::stale;
        torque_ref_ = Ops::from_float(c.torque_nm);
        fresh_setpoint(c.sequence);
        return Outcome::accepted;
      case K::position_setpoint: {
        if (!finite(c.angle_rad) || !finite(c.velocity_rad_s) || !finite(c.torque_ff_nm) ||
            c.torque_ff_nm > torque_ref_limit_ || c.torque_ff_nm < -torque_ref_limit_) {
          return Outcome::rejected;
        }
        const S angle = Ops::from_float(c.angle_rad);
        if (angle < min_angle_ || max_angle_ < angle) return Outcome::rejected;
        // A velocity feed-forward the joint may not reach is refused, not clipped.
        const S velocity = Ops::from_float(c.velocity_rad_s);
        if (max_velocity_ < abs(velocity)) return Outcome::rejected;
        if (stale(c.sequence)) return Outcome::stale;
        angle_ref_ = angle;
        velocity_ref_ = velocity;
        torque_ff_ = Ops::from_float(c.torque_ff_nm);
        fresh_setpoint(c.sequence);
        return Outcome::accepted;
      }
    }
    return Outcome::rejected;
  }

  ParamResult read_parameter(uint16_t id) const noexcept {
    ParamResult r{id};
    const protocol::ParamInfo* info = protocol::find_parameter(id);
    if (info == nullptr) return r;
    r.type = info->type;
    r.status = protocol::ParamStatus::ok;
    if (read_joint_parameter(config_, id, r.bits)) return r;
    switch (static_cast<protocol::ParamId>(id)) {
      case protocol::ParamId::commands_stale_count:
        r.bits = counters_.stale;
        return r;
      case protocol::ParamId::commands_dropped_count:
        r.bits = counters_.dropped;
        return r;
      default:
        break;
    }
    r.status = protocol::ParamStatus::unknown_param;  // not the joint's (the endpoint's)
    return r;
  }

  // Checked in the spec's order (id, access, type, range), then consistency with the rest of
  // the configuration, then the drive state: gains change only with the drive off, so a write
  // never bumps a running loop. Nothing changes unless the answer is ok.
  ParamResult write_parameter(const Command& c) noexcept {
    ParamResult r = read_parameter(c.param_id);
    protocol::ParamWrite w;
    w.param_id = c.param_id;
    w.type = c.param_type;
    w.value = c.param_bits;
    r.status = protocol::check_param_write(w);
    if (r.status != protocol::ParamStatus::ok) return r;
    JointConfig next = config_;
    if (!write_joint_parameter(next, c.param_id, c.param_bits)) {
      r.status = protocol::ParamStatus::unknown_param;
      return r;
    }
    if (behaviour().active || apply_config(next)) {
      r.status = protocol::ParamStatus::refused;
      return r;
    }
    read_joint_parameter(config_, c.param_id, r.bits);
    return r;
  }

  // A setpoint repeating the last accepted sequence number is a stale repeat (a host stuck
  // resending): it neither changes the reference nor feeds the command timeout.
  bool stale(uint8_t sequence) const noexcept {
    return have_sequence_ && sequence == last_sequence_;
  }
  void fresh_setpoint(uint8_t sequence) noexcept {
    last_sequence_ = sequence;
    have_sequence_ = true;
    command_age_ticks_ = 0;
  }

  void hold_here() noexcept {
    angle_ref_ = link_angle_;
    hold_angle_ = link_angle_;
    velocity_ref_ = S{};
    torque_ref_ = S{};
    torque_ff_ = S{};
  }

  void check_timeouts() noexcept {
    const bool commanded = state_ == DriveState::enabled;
    if (commanded && command_timeout_ticks_ > 0 && command_age_ticks_ > command_timeout_ticks_) {
      raise_fault(kFaultCommandTimeout, config_.safety.command_timeout_reaction);
    }
    const bool live = state_ == DriveState::enabled || state_ == DriveState::quick_stop;
    if (live && heartbeat_timeout_ticks_ > 0 && heartbeat_age_ticks_ > heartbeat_timeout_ticks_) {
      raise_fault(kFaultHeartbeatLoss, config_.safety.heartbeat_reaction);
    }
  }

  // Latches the bits; the first fault chooses the reaction, sensor faults force zero torque (a
  // torque or position loop on a sensor that cannot be trusted is no reaction at all).
  void raise_fault(uint16_t bits, Reaction reaction) noexcept {
    faults_ |= bits;
    if (state_ != DriveState::fault) {
      fault_reaction_ = reaction;
      hold_angle_ = link_angle_;
      enter_state(DriveState::fault);
    }
    if (faults_ & kSensorFaults) fault_reaction_ = Reaction::zero_torque;
  }

  void enter_state(DriveState next) noexcept {
    const bool was_active = behaviour().active;
    if (next == DriveState::enabled && state_ != DriveState::quick_stop) {
      hold_here();
      have_sequence_ = false;  // a new session: the first setpoint is fresh whatever its number
      command_age_ticks_ = 0;
      heartbeat_age_ticks_ = 0;
    }
    if (next == DriveState::enabled && state_ == DriveState::quick_stop) {
      hold_here();
      command_age_ticks_ = 0;
    }
    if (next == DriveState::quick_stop) quick_stop_holding_ = false;
    state_ = next;
    if (!was_active && behaviour().active) controller_.reset(applied_);  // bumpless start
  }

  Hal& hal_;
  JointConfig config_{};
  control::JointController<S> controller_{};
  SpscQueue<Command, kCommandQueueDepth> queue_{};
  SpscQueue<ParamResult, kCommandQueueDepth> results_{};
  RawInputs inputs_{};
  CommandCounters counters_{};
  Telemetry telemetry_{};

  control::CoefOf<S> link_rad_per_count_{};
  control::CoefOf<S> nm_per_code_{};
  control::CoefOf<S> damping_{};
  float motor_rad_per_count_f_ = 0;
  float torque_ref_limit_ = 0;
  S max_torque_{}, max_velocity_{}, min_angle_{}, max_angle_{}, margin_{}, hold_velocity_{};
  uint32_t command_timeout_ticks_ = 0;
  uint32_t heartbeat_timeout_ticks_ = 0;

  S applied_{};
  S torque_ref_{}, angle_ref_{}, velocity_ref_{}, torque_ff_{}, hold_angle_{};
  S link_angle_{}, link_velocity_{};
  int32_t last_motor_counts_ = 0;
  uint32_t last_link_code_ = 0;
  int32_t link_counts_ = 0;
  int64_t motor_counts_total_ = 0;
  uint32_t tick_count_ = 0;
  uint32_t command_age_ticks_ = 0;
  uint32_t heartbeat_age_ticks_ = 0;
  uint16_t faults_ = 0;
  uint8_t last_sequence_ = 0;
  bool have_sequence_ = false;
  DriveState state_ = DriveState::disabled;
  ControlMode mode_ = ControlMode::torque;
  Reaction fault_reaction_ = Reaction::zero_torque;
  bool quick_stop_holding_ = false;
  bool configured_ = false;
  bool first_tick_ = true;
};

}  // namespace tjc::app
