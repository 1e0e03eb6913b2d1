// Joint's command path, the definitions of the members joint.hpp declares there (included by
// joint.hpp at its end; include joint.hpp). The tick takes the streamed setpoints and heartbeats at
// the head of the command queue before its control step (take_streamed_commands) and every other
// command, with what is queued behind it, after the actuation (apply_waiting_commands).
#pragma once

#include "app/joint.hpp"

namespace tjc::app {

// A command from the bus refused or stale: counted, and the last one kept for the endpoint's
// error_report (telemetry() hands both over). Parameter commands have their own answer.
template <hal::JointHal Hal, typename S>
auto Joint<Hal, S>::refuse(const QueuedCommand& c, Outcome o) noexcept -> Outcome {
  if (c.frame_id == Command::kNotFromBus) return o;
  ++refusals_.count;
  refusals_.id = c.frame_id;
  refusals_.length = c.frame_length;
  refusals_.reason =
      o == Outcome::stale ? protocol::ErrorReason::stale : protocol::ErrorReason::refused;
  return o;
}
template <hal::JointHal Hal, typename S>
inline void Joint<Hal, S>::count(Outcome o) noexcept {
  switch (o) {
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

// Before the control step: the setpoints and heartbeats at the head of the queue. Another
// command stops it: that one waits, with what follows, for the end of the tick.
template <hal::JointHal Hal, typename S>
inline void Joint<Hal, S>::take_streamed_commands() noexcept {
  const bool stopped = queue_.consume_while([this](const QueuedCommand& c) {
    if (!streamed(c.kind)) return false;
    count(apply_streamed(c));
    return true;
  });
  if (stopped) [[unlikely]]
    commands_waiting_ = true;
}

// After the actuation: everything queued, in order. A drive that this turns off (a disable, a
// fault's zero-torque reaction) goes off now rather than at the next tick's actuation.
template <hal::JointHal Hal, typename S>
void Joint<Hal, S>::apply_waiting_commands() noexcept {
  commands_waiting_ = false;
  const bool was_active = behaviour_.active();
  queue_.consume_while([this](const QueuedCommand& c) {
    if (c.kind == Command::Kind::write_parameter) [[unlikely]]
      return take_write(c);
    count(apply_command(c));
    return true;
  });
  if (was_active && !behaviour_.active()) {
    hal_.drive.disable();
    applied_ = S{};  // the next tick's observer input: nothing is applied from now on
  }
}

template <hal::JointHal Hal, typename S>
constexpr bool Joint<Hal, S>::streamed(Command::Kind k) noexcept {
  using K = Command::Kind;
  return k == K::torque_setpoint || k == K::position_setpoint || k == K::heartbeat;
}

// The commands a host streams: they change references and ages, never the state.
template <hal::JointHal Hal, typename S>
inline auto Joint<Hal, S>::apply_streamed(const QueuedCommand& c) noexcept -> Outcome {
  using K = Command::Kind;
  switch (c.kind) {
    case K::heartbeat:
      heartbeat_age_from_ = tick_count_;
      return Outcome::accepted;
    // Checked in S after the conversion (saturating: a huge value stays out of range).
    case K::torque_setpoint: {
      if (!setpoint_valid(c)) return refuse(c, Outcome::rejected);
      if (stale(c.sequence)) return refuse(c, Outcome::stale);
      torque_ref_ = c.torque_or_angle;
      fresh_setpoint(c.sequence);
      return Outcome::accepted;
    }
    default: {  // position_setpoint (the only other streamed kind: no range check here)
      if (!setpoint_valid(c)) return refuse(c, Outcome::rejected);
      if (stale(c.sequence)) return refuse(c, Outcome::stale);
      angle_ref_ = c.torque_or_angle;
      velocity_ref_ = c.velocity;
      torque_ff_ = c.torque_ff;
      fresh_setpoint(c.sequence);
      return Outcome::accepted;
    }
  }
}

template <hal::JointHal Hal, typename S>
inline auto Joint<Hal, S>::apply_command(const QueuedCommand& c) noexcept -> Outcome {
  using K = Command::Kind;
  const bool faulted = state_ == DriveState::fault;
  switch (c.kind) {
    case K::heartbeat:
    case K::torque_setpoint:
    case K::position_setpoint:
      return apply_streamed(c);  // queued behind a command that waited for the tick's end
    case K::raise_fault: {
      const auto bits = static_cast<uint16_t>(c.param_bits & kExternalFaults);
      if (bits == 0) return Outcome::rejected;  // never from the bus
      raise_fault(bits);
      update_accept_key();  // for the setpoints queued behind it
      return Outcome::accepted;
    }
    case K::read_parameter: {
      const ParamResult r = read_parameter(c.param_id);
      results_.push(r);  // lost only if the publisher stopped draining (the host times out)
      return r.status == protocol::ParamStatus::ok ? Outcome::accepted : Outcome::rejected;
    }
    case K::write_parameter:
      return Outcome::rejected;  // take_write() takes them
    case K::clear_faults:
      if (!faulted) return Outcome::accepted;  // nothing latched: harmless
      faults_ = 0;
      enter_state(DriveState::disabled);
      return Outcome::accepted;
    case K::ready:
      if (state_ != DriveState::disabled && state_ != DriveState::ready)
        return refuse(c, Outcome::rejected);
      enter_state(DriveState::ready);
      return Outcome::accepted;
    case K::enable:
      if (faulted) return refuse(c, Outcome::rejected);
      if (state_ != DriveState::enabled) enter_state(DriveState::enabled);
      return Outcome::accepted;
    case K::disable:
      if (faulted) return refuse(c, Outcome::rejected);  // only clear_faults leaves the fault state
      enter_state(DriveState::disabled);
      return Outcome::accepted;
    case K::quick_stop:
      if (state_ != DriveState::enabled) return refuse(c, Outcome::rejected);
      enter_state(DriveState::quick_stop);
      return Outcome::accepted;
    case K::select_mode:
      if (faulted) return refuse(c, Outcome::rejected);
      if (c.mode != ControlMode::torque && c.mode != ControlMode::position) {
        return refuse(c, Outcome::rejected);
      }
      if (c.mode != mode_) change_mode(c.mode);
      return Outcome::accepted;
  }
  return refuse(c, Outcome::rejected);
}

// Setpoints are checked where they are submitted (the producer's context, off the tick). The
// limits can change in between, by a parameter write the tick applies: the gate's version counts
// those changes. A setpoint found valid under the current version, of the kind the state and
// mode take (accept_key_), is valid; any other (checked under an older version, found invalid,
// or not taken now) is checked again here (the rare case).
template <hal::JointHal Hal, typename S>
inline bool Joint<Hal, S>::setpoint_valid(const QueuedCommand& c) const noexcept {
  if (c.valid_under == accept_key_) [[likely]]
    return true;
  return setpoint_taken_now(c.kind) && gate_.within_limits(c);
}
// Setpoints drive the enabled state's loop: torque setpoints in torque mode, position setpoints
// in position mode. Anywhere else they would be dropped unseen (an enable starts from a hold).
template <hal::JointHal Hal, typename S>
inline bool Joint<Hal, S>::setpoint_taken_now(Command::Kind kind) const noexcept {
  if (state_ != DriveState::enabled) return false;
  return (kind == Command::Kind::position_setpoint) == (mode_ == ControlMode::position);
}
template <hal::JointHal Hal, typename S>
inline void Joint<Hal, S>::update_accept_key() noexcept {
  const uint32_t version = gate_.version();
  accept_key_ = state_ != DriveState::enabled ? Gate::kAcceptNothing
                : mode_ == ControlMode::position
                    ? Gate::key_of(version, Command::Kind::position_setpoint)
                    : Gate::key_of(version, Command::Kind::torque_setpoint);
}

template <hal::JointHal Hal, typename S>
inline void Joint<Hal, S>::check_calibration_drift() noexcept {
  const CalibrationDrift::Sample s = read_consistent(sequence_, [this] {
    return CalibrationDrift::Sample{
        tick_count_,      checks_.zero_count(), checks_.residual_f(), checks_.spring_f(),
        tuning_.drift_nm, tuning_.gain_drift,   tuning_.drift_alpha,  tuning_.drift_filter_alpha};
  });
  if (drift_.update(s) == 0 || (faults_ & kFaultDeflectionMismatch) != 0) return;
  Command c{Command::Kind::raise_fault};
  c.param_bits = kFaultDeflectionMismatch;
  submit(c);
}

}  // namespace tjc::app
