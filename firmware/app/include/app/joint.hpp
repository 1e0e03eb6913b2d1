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
#include "app/spsc_queue.hpp"
#include "control/joint_controller.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"
#include "hal/joint_hal.hpp"

namespace tjc::app {

enum class Mode : uint8_t { disabled = 0, torque = 1, position = 2 };

// Latched fault bits; any fault disables the drive until clear_faults.
enum FaultBit : uint16_t {
  kFaultOverTorque = 1u << 0,
  kFaultOverSpeed = 1u << 1,
  kFaultPositionLimit = 1u << 2,
  kFaultInvalidInput = 1u << 3,
  kFaultTorqueSensorRange = 1u << 4,
};

// Status bits of one tick (not latched).
enum StatusBit : uint8_t {
  kStatusOutputSaturated = 1u << 0,
  kStatusTorqueRefLimited = 1u << 1,
  kStatusDobSaturated = 1u << 2,
};

struct Command {
  enum class Kind : uint8_t { set_mode, torque_setpoint, position_setpoint, clear_faults };
  Kind kind = Kind::set_mode;
  Mode mode = Mode::disabled;
  float torque_nm = 0;  // torque_setpoint; feed-forward is not used by the paper's controller
  float angle_rad = 0;  // position_setpoint
  float velocity_rad_s = 0;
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
  Mode mode = Mode::disabled;
  uint16_t faults = 0;
  uint8_t status = 0;
};

struct CommandCounters {
  uint32_t accepted = 0;
  uint32_t rejected = 0;  // out of range, non-finite, wrong mode
  uint32_t dropped = 0;   // queue full
};

template <hal::JointHal Hal, typename S>
class Joint {
 public:
  using Ops = control::ScalarOps<S>;
  static constexpr std::size_t kCommandQueueDepth = 16;

  explicit Joint(Hal& hal) noexcept : hal_(hal) {}

  // Validates and applies a configuration; the joint is disabled afterwards. On error nothing
  // changes and the joint stays as it was.
  control::ConfigError configure(const JointConfig& config) noexcept {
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
    configured_ = true;
    first_tick_ = true;
    enter_mode(Mode::disabled);
    return {};
  }

  // Producer side (another context). Returns false if the queue is full.
  bool submit(const Command& command) noexcept {
    if (queue_.push(command)) return true;
    ++counters_.dropped;
    return false;
  }

  void tick() noexcept {
    if (!configured_) return;
    // 1. Read sensors.
    const int32_t motor_counts = hal_.motor_encoder.read_counts();
    const uint32_t link_code = hal_.link_encoder.read_code();
    const int32_t torque_code = hal_.torque_sensor.read_code();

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

    // 3. Reference: apply queued commands, then the mode's setpoint.
    drain_commands(in.link_angle_rad);
    in.torque_ref_nm = torque_ref_;
    in.angle_ref_rad = angle_ref_;
    in.velocity_ref_rad_s = velocity_ref_;

    // 4. Torque loop. Disabled still runs the estimators so enabling is bumpless.
    const control::LoopMode loop =
        mode_ == Mode::position ? control::LoopMode::position : control::LoopMode::torque;
    if (mode_ == Mode::disabled) in.torque_ref_nm = in.joint_torque_nm;
    control::ControlOutput<S> out = controller_.step(loop, in);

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
    if (new_faults != 0) {
      faults_ |= new_faults;
      if (mode_ != Mode::disabled) enter_mode(Mode::disabled);
    }

    // 6. Actuate.
    S command{};
    if (mode_ == Mode::disabled) {
      hal_.drive.disable();
      applied_ = S{};
      controller_.reset(S{});
    } else {
      command = out.motor_torque_nm;
      applied_ = Ops::from_double(hal_.drive.apply(Ops::to_float(command)));
    }

    // 7. Telemetry snapshot.
    Telemetry& t = telemetry_;
    t.tick = tick_count_++;
    t.link_angle_rad = Ops::to_float(in.link_angle_rad);
    t.link_velocity_rad_s = Ops::to_float(out.link_velocity_rad_s);
    t.motor_angle_rad = static_cast<float>(motor_counts_total_) * motor_rad_per_count_f_;
    t.joint_torque_nm = Ops::to_float(in.joint_torque_nm);
    t.torque_ref_nm = mode_ == Mode::disabled ? 0.0f : Ops::to_float(out.torque_ref_nm);
    t.motor_torque_nm = Ops::to_float(command);
    t.applied_motor_torque_nm = Ops::to_float(applied_);
    t.compensation_nm = Ops::to_float(out.compensation_nm);
    t.dob_estimate_nm = Ops::to_float(controller_.dob_estimate());
    t.angle_ref_rad = Ops::to_float(angle_ref_);
    t.mode = mode_;
    t.faults = faults_;
    t.status = static_cast<uint8_t>((out.output_saturated ? kStatusOutputSaturated : 0) |
                                    (out.torque_ref_limited ? kStatusTorqueRefLimited : 0) |
                                    (out.dob_saturated ? kStatusDobSaturated : 0));
  }

  const Telemetry& telemetry() const noexcept { return telemetry_; }
  Mode mode() const noexcept { return mode_; }
  uint16_t faults() const noexcept { return faults_; }
  const CommandCounters& command_counters() const noexcept { return counters_; }
  const JointConfig& config() const noexcept { return config_; }

 private:
  static S abs(S v) noexcept { return v < S{} ? -v : v; }

  int32_t wrap_link_delta(uint32_t code) const noexcept {
    const auto cpr = static_cast<int32_t>(hal_.link_encoder.counts_per_rev());
    int32_t d = static_cast<int32_t>(code) - static_cast<int32_t>(last_link_code_);
    if (d > cpr / 2) d -= cpr;
    if (d < -cpr / 2) d += cpr;
    return d;
  }

  static bool finite(float v) noexcept { return v == v && v - v == 0.0f; }

  void drain_commands(S link_angle) noexcept {
    Command c;
    while (queue_.pop(c)) {
      if (apply_command(c, link_angle)) {
        ++counters_.accepted;
      } else {
        ++counters_.rejected;
      }
    }
  }

  bool apply_command(const Command& c, S link_angle) noexcept {
    switch (c.kind) {
      case Command::Kind::clear_faults:
        faults_ = 0;
        return true;
      case Command::Kind::set_mode:
        if (c.mode != Mode::disabled && faults_ != 0) return false;  // latched until cleared
        if (c.mode != Mode::disabled && c.mode != Mode::torque && c.mode != Mode::position) {
          return false;
        }
        if (c.mode != mode_) {
          // Bumpless: position mode starts holding where the link is, torque mode at zero.
          angle_ref_ = link_angle;
          velocity_ref_ = S{};
          torque_ref_ = S{};
          enter_mode(c.mode);
        }
        return true;
      case Command::Kind::torque_setpoint:
        if (!finite(c.torque_nm) || c.torque_nm > torque_ref_limit_ ||
            c.torque_nm < -torque_ref_limit_) {
          return false;
        }
        torque_ref_ = Ops::from_double(c.torque_nm);
        return true;
      case Command::Kind::position_setpoint: {
        if (!finite(c.angle_rad) || !finite(c.velocity_rad_s)) return false;
        const S angle = Ops::from_double(c.angle_rad);
        if (angle < min_angle_ || max_angle_ < angle) return false;
        // A velocity feed-forward the joint may not reach is refused, not clipped.
        const S velocity = Ops::from_double(c.velocity_rad_s);
        if (max_velocity_ < abs(velocity)) return false;
        angle_ref_ = angle;
        velocity_ref_ = velocity;
        return true;
      }
    }
    return false;
  }

  void enter_mode(Mode m) noexcept {
    if (mode_ == Mode::disabled && m != Mode::disabled) controller_.reset(applied_);
    mode_ = m;
  }

  Hal& hal_;
  JointConfig config_{};
  control::JointController<S> controller_{};
  SpscQueue<Command, kCommandQueueDepth> queue_{};
  CommandCounters counters_{};
  Telemetry telemetry_{};

  control::CoefOf<S> link_rad_per_count_{};
  control::CoefOf<S> nm_per_code_{};
  float motor_rad_per_count_f_ = 0;
  float torque_ref_limit_ = 0;
  S max_torque_{}, max_velocity_{}, min_angle_{}, max_angle_{}, margin_{};

  S applied_{};
  S torque_ref_{}, angle_ref_{}, velocity_ref_{};
  int32_t last_motor_counts_ = 0;
  uint32_t last_link_code_ = 0;
  int32_t link_counts_ = 0;
  int64_t motor_counts_total_ = 0;
  uint32_t tick_count_ = 0;
  uint16_t faults_ = 0;
  Mode mode_ = Mode::disabled;
  bool configured_ = false;
  bool first_tick_ = true;
};

}  // namespace tjc::app
