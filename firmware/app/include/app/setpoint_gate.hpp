// The setpoint gate: a setpoint is converted to the control scalar and checked against the
// configured limits where it is submitted (the producer's context, off the tick), and the check
// is stamped with the version of the limits it used. The tick compares the stamp with the key of
// what it takes now (one compare), and checks again only when they differ.
#pragma once

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>

#include "app/context_order.hpp"
#include "app/joint_tuning.hpp"
#include "app/joint_types.hpp"
#include "control/scalar.hpp"

namespace tjc::app {

namespace gate_detail {
// Not NaN or infinite: the exponent is not all ones (integer operations: no soft float).
inline bool finite(float v) noexcept {
  return (std::bit_cast<uint32_t>(v) & 0x7F80'0000u) != 0x7F80'0000u;
}
}  // namespace gate_detail

// A command as the queue holds it: the setpoint values in S, their finiteness checked.
template <typename S>
struct alignas(32) QueuedCommand {  // a power of two: the slot index is one shift
  Command::Kind kind = Command::Kind::disable;
  ControlMode mode = ControlMode::torque;
  uint8_t sequence = 0;
  bool finite = true;         // every float value of the command is finite
  S torque_or_angle{};        // torque_setpoint: torque; position_setpoint: angle
  S velocity{}, torque_ff{};  // position_setpoint
  uint16_t param_id = 0;
  protocol::ParamType param_type = protocol::ParamType::boolean;
  uint8_t frame_length = 0;
  uint32_t param_bits = 0;
  // A setpoint found finite and within the limits: SetpointGate::key_of() the version of those
  // limits; else kNotChecked. One compare in the tick says "valid, current and taken now".
  uint32_t valid_under = 1;  // SetpointGate::kNotChecked
  uint16_t frame_id = Command::kNotFromBus;
};
static_assert(sizeof(QueuedCommand<float>) == 32);

template <typename S>
class SetpointGate {
 public:
  using Ops = control::ScalarOps<S>;
  // Stamps that no key equals: not checked (or invalid), and the key while no setpoint is taken.
  static constexpr uint32_t kNotChecked = 1, kAcceptNothing = 3;

  // The version of the limits in force (the tick's context reads it for its key).
  uint32_t version() const noexcept { return version_.load(std::memory_order_relaxed); }

  // In submit()'s context: converted, and checked against the limits of version().
  QueuedCommand<S> queued(const Command& c) const noexcept {
    QueuedCommand<S> q;
    const uint32_t version = load_acquire(version_);  // then the limits it stands for
    q.kind = c.kind;
    q.mode = c.mode;
    q.sequence = c.sequence;
    q.param_id = c.param_id;
    q.param_type = c.param_type;
    q.param_bits = c.param_bits;
    q.frame_id = c.frame_id;
    q.frame_length = c.frame_length;
    if (c.kind == Command::Kind::torque_setpoint) {
      q.finite = gate_detail::finite(c.torque_nm);
      q.torque_or_angle = Ops::from_float(c.torque_nm);
      if (within_limits(q)) q.valid_under = key_of(version, c.kind);
    } else if (c.kind == Command::Kind::position_setpoint) {
      q.finite = gate_detail::finite(c.angle_rad) && gate_detail::finite(c.velocity_rad_s) &&
                 gate_detail::finite(c.torque_ff_nm);
      q.torque_or_angle = Ops::from_float(c.angle_rad);
      q.velocity = Ops::from_float(c.velocity_rad_s);
      q.torque_ff = Ops::from_float(c.torque_ff_nm);
      if (within_limits(q)) q.valid_under = key_of(version, c.kind);
    }
    return q;
  }

  // The key a setpoint valid under the current limits and taken now carries (valid_under).
  static constexpr uint32_t key_of(uint32_t version, Command::Kind kind) noexcept {
    return version + (kind == Command::Kind::position_setpoint ? 2u : 0u);
  }
  // A torque setpoint within the torque reference limit; a position setpoint with its torque
  // feed-forward within it, the angle within the limits, the velocity feed-forward within the
  // over-speed limit (refused, not clipped: a velocity the joint may not reach). Checked in S
  // after the conversion (saturating: a huge value stays out of range).
  [[gnu::noinline]] bool within_limits(const QueuedCommand<S>& c) const noexcept {
    const auto get = [](const std::atomic<S>& v) { return v.load(std::memory_order_relaxed); };
    const S torque_limit = get(limits_.torque);
    if (!c.finite) return false;
    if (c.kind == Command::Kind::torque_setpoint) {
      return !(torque_limit < magnitude(c.torque_or_angle));
    }
    return !(torque_limit < magnitude(c.torque_ff)) &&
           !(c.torque_or_angle < get(limits_.min_angle)) &&
           !(get(limits_.max_angle) < c.torque_or_angle) &&
           !(get(limits_.velocity) < magnitude(c.velocity));
  }

  // Written in the tick's context (or before the first tick), read by submit() in another: the
  // values first, then the version that stands for them.
  void publish(const JointTuning<S>& tuning) noexcept {
    const auto set = [](std::atomic<S>& v, S x) { v.store(x, std::memory_order_relaxed); };
    set(limits_.torque, tuning.setpoint_torque);
    set(limits_.min_angle, tuning.setpoint_min_angle);
    set(limits_.max_angle, tuning.setpoint_max_angle);
    set(limits_.velocity, tuning.setpoint_velocity);
    // Multiples of 4: key_of() adds 2 for position setpoints; kNotChecked and kAcceptNothing odd.
    store_release(version_, version_.load(std::memory_order_relaxed) + 4u);
  }

 private:
  static S magnitude(S v) noexcept {
    if constexpr (Ops::kIsFloatingPoint) {
      return std::fabs(v);
    } else {
      return v < S{} ? -v : v;
    }
  }

  struct SetpointLimits {
    std::atomic<S> torque{}, min_angle{}, max_angle{}, velocity{};
  };
  SetpointLimits limits_{};
  std::atomic<uint32_t> version_{0};
};

}  // namespace tjc::app
