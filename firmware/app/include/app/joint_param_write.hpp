// Joint's parameters, the definitions of the members joint.hpp declares there (included by
// joint.hpp at its end; include joint.hpp): reads answered in the tick; a write handed by the tick
// through the mailbox (param_write_mailbox.hpp) to background(), which checks it and prepares the
// configuration off the interrupt, then answered and installed by the tick.
#pragma once

#include "app/joint.hpp"

namespace tjc::app {

// The work of a parameter write that does not belong in the interrupt: a write the tick handed
// over (it waits at the head of the command queue, and what is queued behind it with it) is
// checked and its configuration prepared here; the next tick installs it, answers it and goes
// on with the queue. Call it between ticks from the context that submits (the main loop); it
// returns at once when nothing waits. A runner that never calls it never finishes a write.
template <hal::JointHal Hal, typename S>
inline void Joint<Hal, S>::background() noexcept {
  check_calibration_drift();
  writes_.serve([this](const QueuedCommand& c, Prepared& p) { return prepare_write(c, p); });
}

template <hal::JointHal Hal, typename S>
inline auto Joint<Hal, S>::read_parameter(uint16_t id) const noexcept -> ParamResult {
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
    case protocol::ParamId::control_jitter_max_us:
      r.bits = timing_.jitter_max_us;
      return r;
    case protocol::ParamId::control_jitter_last_us:
      r.bits = timing_.jitter_last_us;
      return r;
    case protocol::ParamId::control_overrun_count:
      r.bits = timing_.overruns;
      return r;
    case protocol::ParamId::command_age_ms: {
      const uint64_t us = uint64_t{command_age_ticks()} * tuning_.period_us;
      r.bits = us / 1000u > 0xFFFF'FFFFu ? 0xFFFF'FFFFu : static_cast<uint32_t>(us / 1000u);
      return r;
    }
    default:
      break;
  }
  r.status = protocol::ParamStatus::unknown_param;  // not the joint's (the endpoint's)
  return r;
}

// A parameter write, checked in the spec's order (id, access, type, range), then for consistency
// with the rest of the configuration (here, off the tick: background()), then for the drive
// state at the tick that installs it (finish_write): gains change only with the drive off, so a
// write never bumps a running loop. Nothing changes unless the answer is ok. Fills `p` when ok.
template <hal::JointHal Hal, typename S>
inline protocol::ParamStatus Joint<Hal, S>::prepare_write(const QueuedCommand& c,
                                                          Prepared& p) noexcept {
  protocol::ParamWrite w;
  w.param_id = c.param_id;
  w.type = c.param_type;
  w.value = c.param_bits;
  const protocol::ParamStatus status = protocol::check_param_write(w);
  if (status != protocol::ParamStatus::ok) return status;
  JointConfig next = config_;  // the tick changes config_ only in finish_write()
  if (!write_joint_parameter(next, c.param_id, c.param_bits)) {
    return protocol::ParamStatus::unknown_param;
  }
  if (prepare(next, &config_, p)) return protocol::ParamStatus::refused;
  return protocol::ParamStatus::ok;
}

// The write at the head of the queue, in the tick: handed to background() (it stays queued, and
// the commands behind it wait: their order is kept), then, once prepared, answered and
// installed. True when it is done (off the queue).
template <hal::JointHal Hal, typename S>
inline bool Joint<Hal, S>::take_write(const QueuedCommand& c) noexcept {
  using State = typename decltype(writes_)::State;
  switch (writes_.state()) {
    case State::idle:
      writes_.request(c);
      return false;
    case State::requested:
      return false;  // background() has not run yet
    case State::prepared:
      break;
  }
  count(finish_write(c));
  writes_.clear();
  return true;
}

template <hal::JointHal Hal, typename S>
auto Joint<Hal, S>::finish_write(const QueuedCommand& c) noexcept -> Outcome {
  ParamResult r = read_parameter(c.param_id);  // its type, and its value unless it changes
  r.status = writes_.status();
  if (r.status == protocol::ParamStatus::ok && behaviour_.active()) {
    r.status = protocol::ParamStatus::refused;
  }
  if (r.status == protocol::ParamStatus::ok) {
    install(writes_.prepared());
    read_joint_parameter(config_, c.param_id, r.bits);
  }
  results_.push(r);  // lost only if the publisher stopped draining (the host times out)
  return r.status == protocol::ParamStatus::ok ? Outcome::accepted : Outcome::rejected;
}

}  // namespace tjc::app
