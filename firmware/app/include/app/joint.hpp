// The joint application: one instance per joint, a template over the HAL bundle and the scalar.
// tick() is the 1 kHz interrupt's body, in the order ARCHITECTURE.md gives:
//   read sensors -> estimate -> reference -> torque PI + compensation -> limits and faults
//   -> actuate -> telemetry snapshot.
// Commands arrive from another context (CAN receive interrupt, host thread) through a lock-free
// SPSC queue: the tick takes the streamed setpoints and heartbeats at the head of the queue before
// its control step, and every other command after the actuation, in order. A parameter write is
// prepared off the interrupt by background() and installed by the tick after. Nothing here
// allocates, blocks, throws or calls through a vtable. The command path's members are defined in
// joint_commands.hpp, the parameters' in joint_param_write.hpp (both included at the end).
#pragma once

#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app/fault_table.hpp"
#include "app/joint_behaviour.hpp"
#include "app/joint_config.hpp"
#include "app/joint_fault_checks.hpp"
#include "app/joint_parameters.hpp"
#include "app/joint_tuning.hpp"
#include "app/joint_types.hpp"
#include "app/param_write_mailbox.hpp"
#include "app/seqlock.hpp"
#include "app/setpoint_gate.hpp"
#include "app/spsc_queue.hpp"
#include "control/joint_controller.hpp"
#include "control/math.hpp"
#include "control/scalar.hpp"
#include "hal/joint_hal.hpp"

namespace tjc::app {

template <hal::JointHal Hal, typename S>
class Joint {
 public:
  using Ops = control::ScalarOps<S>;
  static constexpr std::size_t kCommandQueueDepth = 16;

  explicit Joint(Hal& hal) noexcept : hal_(hal) {}

  // Validates and applies a configuration; the joint is disabled afterwards with its faults
  // cleared. On error nothing changes and the joint stays as it was.
  control::ConfigError configure(const JointConfig& config) noexcept {
    if (const control::ConfigError e = prepare(config, nullptr, writes_.prepared())) return e;
    install(writes_.prepared());
    writes_.clear();  // a write waiting is prepared again
    run_.store(Run::first_tick, std::memory_order_relaxed);
    checks_.restart(tick_count_);
    faults_ = 0;
    enter_state(DriveState::disabled);
    return {};
  }

  // Producer side (another context). Returns false if the queue is full.
  // The setpoint values are converted to S here, and their finiteness noted, so that the tick
  // only compares.
  bool submit(const Command& command) noexcept {
    if (queue_.push(gate_.queued(command))) return true;
    ++counters_.dropped;
    return false;
  }

  // The work of a parameter write that does not belong in the interrupt: a write the tick handed
  // over (it waits at the head of the command queue, and what is queued behind it with it) is
  // checked and its configuration prepared here; the next tick installs it, answers it and goes
  // on with the queue. Call it between ticks from the context that submits (the main loop); it
  // returns at once when nothing waits. A runner that never calls it never finishes a write.
  void background() noexcept;

  // Consumer side of the parameter answers (the context that publishes telemetry).
  bool take_param_result(ParamResult& result) noexcept { return results_.pop(result); }

  // The board reports why it reset, once at boot before the control interrupt starts (the same
  // context as submit()). A watchdog reset latches the watchdog_reset fault at the first tick:
  // the joint comes up in fault with the drive off until the host clears it.
  void report_reset_cause(ResetCause cause) noexcept {
    if (cause != ResetCause::watchdog) return;
    Command c{Command::Kind::raise_fault};
    c.param_bits = kFaultWatchdogReset;
    submit(c);
  }

  // One control period. The path from the sensor reads to the actuation and the snapshot takes
  // the streamed setpoints and heartbeats at the head of the command queue; the first other
  // command (a state, mode or parameter change) and everything queued behind it are applied after
  // that, at the end of the tick, and take effect from the next one (a drive that goes off goes
  // off at once). So the time to the actuation does not depend on what the host sends.
  // A bundle's tick_probe (hal::HasTickProbe) sees the moment in between.
  void tick() noexcept {
    const Run run = run_.load(std::memory_order_relaxed);  // one load for both tests
    if (run != Run::running) [[unlikely]] {
      if (run == Run::unconfigured) return;
    }
    // Readers in another context (telemetry()) retry while the count is odd or has moved.
    const uint32_t sequence = sequence_.load(std::memory_order_relaxed);
    sequence_.store(sequence + 1, std::memory_order_relaxed);
    std::atomic_signal_fence(std::memory_order_seq_cst);
    // 0. Timing: the interval since the last tick, by the HAL clock (a late interrupt is a fault
    // raised in step 5). The low 32 bits of the microseconds: only differences are used.
    const uint32_t now_us = low_word_us(hal_.clock);
    // 1. Read sensors.
    const int32_t motor_counts = hal_.motor_encoder.read_counts();
    const uint32_t link_code = hal_.link_encoder.read_code();
    const int32_t torque_code = hal_.torque_sensor.read_code();
    if (run != Run::running) [[unlikely]]
      start(run, now_us, motor_counts, link_code);
    const uint32_t dt = now_us - last_tick_us_;
    // |dt - period|.
    const uint32_t period = tuning_.period_us;
    const uint32_t dev = dt > period ? dt - period : period - dt;
    timing_.jitter_last_us = dev;
    if (dev > timing_.jitter_max_us) timing_.jitter_max_us = dev;
    // The overrun as its fault bit, the first of the tick's faults (no flag to test later).
    uint32_t timing_faults = 0;
    if (dt > tuning_.overrun_us) {
      ++timing_.overruns;
      timing_faults = kFaultControlOverrun;
    }
    last_tick_us_ = now_us;
    tick_body(motor_counts, link_code, torque_code, timing_faults);
    if constexpr (hal::HasTickProbe<Hal>) hal_.tick_probe.actuated();
    if (commands_waiting_) [[unlikely]]
      apply_waiting_commands();
    // A fault raised in this tick takes no more setpoints (update_accept_key(), out of the path
    // to the actuation).
    if (state_ == DriveState::fault) [[unlikely]]
      accept_key_ = Gate::kAcceptNothing;
    std::atomic_signal_fence(std::memory_order_seq_cst);
    store_release(sequence_, sequence + 2);
  }

  // The last tick's snapshot, converted to float here rather than in the tick. Safe from a context
  // that the tick interrupts (the board's main loop): a read that a tick overlapped is repeated.
  Telemetry telemetry() const noexcept {
    return read_consistent(sequence_, [this] { return make_telemetry(); });
  }
  // The last tick's HAL inputs as read and what the drive answered (the raw-tick stream).
  struct RawInputs {
    int32_t motor_counts = 0;
    uint32_t link_code = 0;
    int32_t torque_code = 0;
    float applied_motor_torque_nm = 0;  // the drive's reply to the tick's command
  };
  // Under the sequence count, as telemetry(): the tick keeps these as its references.
  RawInputs raw_inputs() const noexcept {
    return read_consistent(sequence_, [this] {
      return RawInputs{last_motor_counts_, last_link_code_, checks_.last_torque_code(),
                       applied_reply_};
    });
  }
  DriveState state() const noexcept { return state_; }
  ControlMode mode() const noexcept { return mode_; }
  uint16_t faults() const noexcept { return faults_; }
  Reaction fault_reaction() const noexcept { return fault_reaction_; }  // while in fault
  const TickTiming& timing() const noexcept { return timing_; }

  // For a context that is about to stop the CPU for longer than a period on purpose (the board's
  // flash erase, which stalls the tick with everything else): until resume_timing_checks(), every
  // tick counts its interval as on time, so the stall is no overrun, no late tick and no jitter.
  // What the sensors moved meanwhile still shows up, as one tick's increment. Only a running
  // joint is switched: before its first tick there is nothing to suspend (that tick takes its
  // interval as on time anyway), so a stall right after configure() is covered only if the tick
  // has not started yet (the board stores before it starts the control timer, or long after).
  void suspend_timing_checks() noexcept {
    Run expected = Run::running;
    run_.compare_exchange_strong(expected, Run::timing_suspended, std::memory_order_relaxed);
  }
  void resume_timing_checks() noexcept {
    Run expected = Run::timing_suspended;
    run_.compare_exchange_strong(expected, Run::running, std::memory_order_relaxed);
  }
  // The fault checks' signals of the last tick (read in the ticking context, or see telemetry()).
  FaultMonitor monitor() const noexcept { return checks_.monitor(); }
  const CommandCounters& command_counters() const noexcept { return counters_; }
  // Commands submitted and not yet taken by a tick (tools/can_replay aligns a log's commands).
  std::size_t queued_commands() const noexcept { return queue_.size(); }
  const JointConfig& config() const noexcept { return config_; }

 private:
  using Behaviour = behaviour::Behaviour;
  using Tuning = JointTuning<S>;
  using Gate = SetpointGate<S>;
  using Checks = FaultChecks<S>;
  using QueuedCommand = app::QueuedCommand<S>;
  struct Prepared;

  // `current`: the configuration in force (a parameter write), or nullptr (configure()).
  control::ConfigError prepare(const JointConfig& config, const JointConfig* current,
                               Prepared& p) noexcept {
    if (const control::ConfigError e = validate(config)) return e;
    if (const control::ConfigError e = p.controller.configure(
            config.control, {config.model.gear_ratio, config.model.stiffness_nm_per_rad,
                             config.model.damping_nm_s_per_rad})) {
      return e;
    }
    p.keep_observer = current != nullptr && control::JointController<S>::observer_unchanged(
                                                config.control, current->control);
    p.config = config;
    compute_tuning(config, static_cast<int32_t>(hal_.link_encoder.counts_per_rev()),
                   hal_.torque_sensor.full_scale_code(), p.tuning);
    return {};
  }

  // Copies only: the tick's share of a parameter write. State, faults and estimator history stay;
  // the spring model is zeroed against the sensor at the next tick.
  void install(const Prepared& p) noexcept {
    config_ = p.config;
    controller_.install(p.controller, p.keep_observer);
    link_counts_ += tuning_.link_zero_counts - p.tuning.link_zero_counts;  // a new link zero
    tuning_ = p.tuning;
    gate_.publish(tuning_);
    update_accept_key();
    checks_.rezero();
  }

  // 32 bits: an atomic byte's load is followed by a zero extension the compiler cannot drop.
  enum class Run : uint32_t { unconfigured, first_tick, running, timing_suspended };

  // A clock that has them reads the low 32 bits itself (hal::LowWordClock).
  template <class Clock>
  static uint32_t low_word_us(Clock& clock) noexcept {
    if constexpr (hal::LowWordClock<Clock>) {
      return clock.now_us32();
    } else {
      return static_cast<uint32_t>(clock.now_us());
    }
  }

  // The first tick after configure(): the encoders' references (zero increments) and an on-time
  // previous tick (no jitter). A tick while the timing checks are suspended: on time.
  [[gnu::noinline]] void start(Run run, uint32_t now_us, int32_t motor_counts,
                               uint32_t link_code) noexcept {
    last_tick_us_ = now_us - tuning_.period_us;
    if (run != Run::first_tick) return;
    last_motor_counts_ = motor_counts;
    last_link_code_ = link_code;
    link_counts_ = static_cast<int32_t>(link_code);
    if (link_counts_ > tuning_.link_half_cpr) link_counts_ -= tuning_.link_cpr;
    link_counts_ -= tuning_.link_zero_counts;
    run_.store(Run::running, std::memory_order_relaxed);
  }

  // Inlined into tick(): one function, one prologue.
  [[gnu::always_inline]] void tick_body(int32_t motor_counts, uint32_t link_code,
                                        int32_t torque_code, uint32_t timing_faults) noexcept {
    // 2. Estimate: increments (wrap-safe), multi-turn angles, calibrated torque.
    const auto motor_delta = static_cast<int32_t>(static_cast<uint32_t>(motor_counts) -
                                                  static_cast<uint32_t>(last_motor_counts_));
    last_motor_counts_ = motor_counts;
    motor_counts_rel_ = static_cast<int32_t>(static_cast<uint32_t>(motor_counts_rel_) +
                                             static_cast<uint32_t>(motor_delta));
    const int32_t link_delta = wrap_link_delta(link_code);
    last_link_code_ = link_code;
    link_counts_ += link_delta;

    control::ControlInput<S> in;
    in.motor_counts_delta = motor_delta;
    in.link_counts_delta = link_delta;
    in.link_angle_rad = link_angle();
    in.joint_torque_nm = joint_torque(torque_code);
    in.applied_motor_torque_nm = applied_;

    // 3. Reference: the setpoints and heartbeats queued, and the timeouts; then what the state
    // asks for.
    take_streamed_commands();
    check_timeouts();
    const Behaviour b = behaviour_;
    in.torque_ref_nm = torque_ref_;
    in.angle_ref_rad = b.holding() ? hold_angle_ : angle_ref_;  // holding is a position loop
    in.velocity_ref_rad_s = b.holding() ? S{} : velocity_ref_;
    in.torque_ff_nm = b.holding() ? S{} : torque_ff_;
    if (b.damping()) in.torque_ref_nm = -(link_velocity_ * tuning_.damping);

    // 4. Torque loop (drive off: the estimators alone).
    const control::ControlOutput<S> out =
        b.active() ? controller_.step(b.loop(), in) : controller_.estimate(in);
    link_velocity_ = out.link_velocity_rad_s;

    // 5. Limits and faults.
    uint32_t new_faults = timing_faults;  // 32 bits while collecting: no narrowing after each bit
    if (Checks::abs(in.joint_torque_nm) > tuning_.max_torque) new_faults |= kFaultOverTorque;
    // Range checks on integers as one unsigned compare: x outside [lo, hi] <=> x - lo > hi - lo.
    if (static_cast<uint32_t>(torque_code) + tuning_.torque_code_bias > tuning_.torque_code_span) {
      new_faults |= kFaultTorqueSensorRange;  // at or beyond full scale, either sign
    }
    // Over-speed on the filtered velocity, or at once on one raw increment beyond 1.1 x the limit
    // (the filter's lag alone would take ~5 ms). An increment beyond twice the limit is one no
    // motion makes in a tick: the link encoder slipped or glitched (check_sensors' encoder
    // mismatch; tested only here, as tuning_.link_jump_counts >= tuning_.overspeed_counts).
    if (Checks::abs(out.link_velocity_rad_s) > tuning_.max_velocity) new_faults |= kFaultOverSpeed;
    if (Checks::beyond(link_delta, tuning_.overspeed_counts)) [[unlikely]] {
      new_faults |= kFaultOverSpeed;
      if (Checks::beyond(link_delta, tuning_.link_jump_counts)) new_faults |= kFaultEncoderMismatch;
    }
    // The angle limits plus margin, in link counts (the angle is counts times a constant).
    if (static_cast<uint32_t>(link_counts_) - tuning_.min_link_counts > tuning_.link_counts_span) {
      new_faults |= kFaultPositionLimit;
    }
    new_faults |= checks_.check_sensors(tuning_, tick_count_, in, motor_counts_rel_, link_counts_,
                                        torque_code, motor_delta, link_delta);
    new_faults |= checks_.check_control(
        tuning_, tick_count_, state_ == DriveState::enabled && mode_ == ControlMode::position,
        b.active(), in, controller_);
    // Counted here, not with the snapshot: nothing below reads it, and the count need not live
    // across the calls below (a spill and a reload in a fault's tick).
    ++tick_count_;
    if ((new_faults & ~uint32_t{faults_}) != 0)
      raise_fault(static_cast<uint16_t>(new_faults),
                  in.link_angle_rad);  // latched ones change nothing
    if (behaviour_.ramping() && Checks::abs(out.link_velocity_rad_s) < tuning_.hold_velocity)
        [[unlikely]] {
      end_ramp(in.link_angle_rad);  // slow enough: hold where it is
    }

    // 6. Actuate (a fault raised this tick already changed the behaviour).
    const bool active = behaviour_.active();
    S command{};
    if (!active) {
      hal_.drive.disable();
      applied_ = S{};
      applied_reply_ = 0.0f;
    } else {
      command = out.motor_torque_nm;
      const float reply = hal_.drive.apply(Ops::to_float(command));
      applied_reply_ = reply;
      applied_ = Ops::from_float(reply);
      // The one float from outside that reaches the control core (the next tick's input).
      if constexpr (!hal::FiniteReplyDrive<decltype(hal_.drive)>) {
        if (!gate_detail::finite(reply)) [[unlikely]]
          drive_reply_invalid();
      }
    }
    // 7. Telemetry snapshot: what exists only in this tick; telemetry() reads the rest from the
    // members and converts.
    snapshot_.torque_ref = out.torque_ref_nm;  // telemetry() shows 0 while the drive is off
    snapshot_.motor_torque = command;
    snapshot_.angle_ref = in.angle_ref_rad;  // the status bits: status(), from these values
  }

  Telemetry make_telemetry() const noexcept {
    Telemetry t;
    t.tick = tick_count_ > 0 ? tick_count_ - 1 : 0;  // the last tick's number, from 0
    t.link_angle_rad = Ops::to_float(link_angle());
    t.link_velocity_rad_s = Ops::to_float(link_velocity_);
    t.motor_angle_rad = static_cast<float>(motor_counts_rel_) * tuning_.motor_rad_per_count_f;
    t.joint_torque_nm = Ops::to_float(joint_torque(checks_.last_torque_code()));
    t.torque_ref_nm = behaviour_.active() ? Ops::to_float(snapshot_.torque_ref) : 0.0f;
    t.motor_torque_nm = Ops::to_float(snapshot_.motor_torque);
    t.applied_motor_torque_nm = Ops::to_float(applied_);
    t.compensation_nm = behaviour_.active() ? Ops::to_float(controller_.compensation_nm()) : 0.0f;
    t.dob_estimate_nm = behaviour_.active() ? Ops::to_float(controller_.dob_estimate()) : 0.0f;
    t.angle_ref_rad = Ops::to_float(snapshot_.angle_ref);
    t.state = state_;
    t.mode = mode_;
    t.faults = faults_;
    t.status = status();
    t.last_sequence = static_cast<uint8_t>(last_sequence_);
    t.command_age_ticks = command_age_ticks();
    t.refused_commands = refusals_.count;
    t.last_refused_id = refusals_.id;
    t.last_refused_length = refusals_.length;
    t.last_refused_reason = refusals_.reason;
    return t;
  }

  // The last tick's status bits (StatusBit), from the values it kept: the limited values are the
  // limits themselves (JointController::at_output_limit). Nothing while the drive is off.
  uint8_t status() const noexcept {
    if (!behaviour_.active()) return 0;
    return static_cast<uint8_t>(
        (controller_.at_output_limit(snapshot_.motor_torque) ? kStatusOutputSaturated : 0) |
        (controller_.at_torque_ref_limit(snapshot_.torque_ref) ? kStatusTorqueRefLimited : 0) |
        (controller_.dob_saturated() ? kStatusDobSaturated : 0));
  }

  // behaviour_ from the rules: after every change of state_, mode_, fault_reaction_ or
  // quick_stop_holding_. The drive coming on restarts the torque loop bumplessly from what was
  // applied: 0, as the drive was off (the tick holds applied_ at 0 then); the estimators, the
  // observer included, kept running. Going off needs nothing: the loops run only with the drive
  // on, and telemetry shows no observer estimate while it is off.
  void update_behaviour() noexcept {
    set_behaviour(behaviour::kRules[behaviour::rule_index(state_, mode_, quick_stop_holding_,
                                                          fault_reaction_)]);
  }
  void set_behaviour(Behaviour next) noexcept {
    if (!behaviour_.active() && next.active()) controller_.resume();
    behaviour_ = next;
  }

  int32_t wrap_link_delta(uint32_t code) const noexcept {
    const auto d = static_cast<int32_t>(code - last_link_code_);  // codes < 2^31: no overflow
    // Beyond half a turn either way: the code wrapped (one compare for both sides).
    if (Checks::beyond(d, static_cast<uint32_t>(tuning_.link_half_cpr))) [[unlikely]] {
      return d > 0 ? d - tuning_.link_cpr : d + tuning_.link_cpr;
    }
    return d;
  }

  // The calibrated torque and the link angle from the integers the tick keeps (the same values the
  // tick computed: telemetry and transitions recompute them instead of the tick storing them).
  S joint_torque(int32_t torque_code) const noexcept {
    return Ops::scale_int(torque_code - config_.torque_sensor.offset_code, tuning_.nm_per_code);
  }
  S link_angle() const noexcept { return Ops::scale_int(link_counts_, tuning_.link_rad_per_count); }

  enum class Outcome : uint8_t { accepted, rejected, stale };
  // The command path (app/joint_commands.hpp): the setpoints and heartbeats before the control
  // step, everything else after the actuation; refusals counted and kept for the error_report.
  [[gnu::noinline, gnu::cold]] Outcome refuse(const QueuedCommand& c, Outcome o) noexcept;
  void count(Outcome o) noexcept;
  void take_streamed_commands() noexcept;
  [[gnu::noinline]] void apply_waiting_commands() noexcept;
  static constexpr bool streamed(Command::Kind k) noexcept;
  Outcome apply_streamed(const QueuedCommand& c) noexcept;
  Outcome apply_command(const QueuedCommand& c) noexcept;
  bool setpoint_valid(const QueuedCommand& c) const noexcept;
  bool setpoint_taken_now(Command::Kind kind) const noexcept;
  void update_accept_key() noexcept;

  // Parameters (app/joint_param_write.hpp): reads answered in the tick, writes prepared by
  // background() and installed by the tick.
  ParamResult read_parameter(uint16_t id) const noexcept;
  protocol::ParamStatus prepare_write(const QueuedCommand& c, Prepared& p) noexcept;
  bool take_write(const QueuedCommand& c) noexcept;
  [[gnu::noinline]] Outcome finish_write(const QueuedCommand& c) noexcept;

  // A setpoint repeating the last accepted sequence number is a stale repeat (a host stuck
  // resending): it neither changes the reference nor feeds the command timeout.
  bool stale(uint8_t sequence) const noexcept { return sequence == last_sequence_; }
  void fresh_setpoint(uint8_t sequence) noexcept {
    last_sequence_ = sequence;
    command_age_from_ = tick_count_;
  }
  // The ticks since the last fresh setpoint / heartbeat (or the session's start): the tick count
  // then kept instead of counting each tick (two increments fewer per tick).
  uint32_t command_age_ticks() const noexcept { return tick_count_ - command_age_from_; }
  uint32_t heartbeat_age_ticks() const noexcept { return tick_count_ - heartbeat_age_from_; }

  void hold_here() noexcept {
    angle_ref_ = link_angle();
    hold_angle_ = angle_ref_;
    velocity_ref_ = S{};
    torque_ref_ = S{};
    torque_ff_ = S{};
  }

  // Setpoints while enabled, heartbeats while enabled or stopping (a disabled timeout is one no
  // age exceeds).
  void check_timeouts() noexcept {
    if (state_ == DriveState::enabled) {
      if (command_age_ticks() > tuning_.command_timeout_ticks) raise_fault(kFaultCommandTimeout);
    } else if (state_ != DriveState::quick_stop) {
      return;
    }
    if (heartbeat_age_ticks() > tuning_.heartbeat_timeout_ticks) raise_fault(kFaultHeartbeatLoss);
  }

  // Latches the bits. The fault that takes the joint into the fault state chooses the reaction
  // (of several at once, the lowest code); faults with a fixed reaction (kZeroTorqueFaults: a
  // torque or position loop on a sensor or a timing that cannot be trusted is no reaction at all)
  // force zero torque whenever they latch.
  // A non-finite drive reply: no input to the observer, and invalid_input latched (zero torque).
  [[gnu::noinline, gnu::cold]] void drive_reply_invalid() noexcept {
    applied_ = S{};
    raise_fault(kFaultInvalidInput);
  }

  // The reaction is settled before the state changes: one behaviour update per fault.
  [[gnu::noinline, gnu::cold]] void raise_fault(uint16_t bits) noexcept {
    raise_fault(bits, link_angle());
  }
  // `link_angle`: where a hold reaction holds (the tick passes the angle it has computed).
  // `bits` is not 0 (every caller raises something): the lowest bit indexes the reaction tables.
  [[gnu::noinline, gnu::cold]] void raise_fault(uint16_t bits, S link_angle) noexcept {
    faults_ |= bits;
    const bool zero = (bits & kZeroTorqueFaults) != 0;
    if (state_ == DriveState::fault && !zero) return;  // in fault, only zero torque changes it
    Reaction reaction = Reaction::zero_torque;
    Behaviour next = behaviour::fault_rule(Reaction::zero_torque);
    if (state_ != DriveState::fault) {
      if (!zero) {
        const auto first = static_cast<std::size_t>(__builtin_ctz(bits));  // < 16: uint16_t bits
        reaction = tuning_.reaction_of[first];
        next = tuning_.fault_start[first];
      }
      hold_angle_ = link_angle;
      quick_stop_holding_ = false;
      state_ = DriveState::fault;  // enter_state() has nothing to do for the fault state
    }
    fault_reaction_ = reaction;
    set_behaviour(next);
  }

  // The quick stop's ramp (in the state or as a fault's reaction) ends in the hold at `angle`.
  [[gnu::noinline, gnu::cold]] void end_ramp(S angle) noexcept {
    quick_stop_holding_ = true;
    hold_angle_ = angle;
    update_behaviour();
  }

  [[gnu::noinline]] void change_mode(ControlMode mode) noexcept {
    mode_ = mode;
    update_behaviour();
    update_accept_key();
    hold_here();  // position mode starts holding where the link is, torque mode at zero
  }

  [[gnu::noinline]] void enter_state(DriveState next) noexcept {
    if (next == DriveState::enabled && state_ != DriveState::quick_stop) {
      hold_here();
      // A new session: the first setpoint is fresh whatever its number (telemetry keeps the last).
      last_sequence_ = static_cast<uint16_t>(kNoSequence | (last_sequence_ & 0xFFu));
      command_age_from_ = tick_count_;
      heartbeat_age_from_ = tick_count_;
    }
    if (next == DriveState::enabled && state_ == DriveState::quick_stop) {
      hold_here();
      command_age_from_ = tick_count_;
    }
    if (next == DriveState::quick_stop) quick_stop_holding_ = false;
    state_ = next;
    update_accept_key();
    update_behaviour();
  }

  // The tick's state first: within the short load/store offsets of the M4's FPU instructions
  // (1020 bytes), the configuration and the queues after it.
  Hal& hal_;
  control::JointController<S> controller_{};
  float applied_reply_ = 0.0f;  // the drive's reply as it came (RawInputs)
  CommandCounters counters_{};
  // What the tick computes that telemetry() cannot read from the members.
  struct Snapshot {
    S torque_ref{}, motor_torque{}, angle_ref{};
  };
  Snapshot snapshot_{};
  std::atomic<uint32_t> sequence_{0};           // odd while a tick runs
  bool commands_waiting_ = false;               // for the end of the tick (take_streamed_commands)
  uint32_t accept_key_ = Gate::kAcceptNothing;  // see setpoint_valid()

  Tuning tuning_{};
  // A configuration ready to install: validated, its controller designed, the tick's tuning
  // computed. Prepared in the context that asks for it (configure(), or background() for a
  // parameter write), installed by install() at a tick boundary.
  struct Prepared {
    JointConfig config{};
    control::JointController<S> controller{};
    Tuning tuning{};
    bool keep_observer = false;  // the observer's design is unchanged: the running one stays
  };

  // The motor's multi-turn count: the spring model's input and the telemetry's motor angle. int32
  // wraps after 131072 turns at 16384 counts per turn; the float telemetry lost whole counts at
  // 2^24 (a joint within its angle limits stays far from both).
  int32_t motor_counts_rel_ = 0;
  FaultChecks<S> checks_{};
  // Timing.
  uint32_t last_tick_us_ = 0;
  TickTiming timing_{};

  S applied_{};
  S torque_ref_{}, angle_ref_{}, velocity_ref_{}, torque_ff_{}, hold_angle_{};
  S link_velocity_{};
  int32_t last_motor_counts_ = 0;
  uint32_t last_link_code_ = 0;
  int32_t link_counts_ = 0;
  uint32_t tick_count_ = 0;        // ticks run
  uint32_t command_age_from_ = 0;  // tick_count_ when the command age was 0
  uint32_t heartbeat_age_from_ = 0;
  uint16_t faults_ = 0;
  // The last accepted setpoint's sequence number in the low byte, kNoSequence set when none of this
  // session (no uint8_t then equals it: the stale test is one compare).
  static constexpr uint16_t kNoSequence = 0x100;
  uint16_t last_sequence_ = kNoSequence;
  DriveState state_ = DriveState::disabled;
  ControlMode mode_ = ControlMode::torque;
  Reaction fault_reaction_ = Reaction::zero_torque;
  bool quick_stop_holding_ = false;
  Behaviour behaviour_ = behaviour::kOff;
  // configure() has not run / the next tick is the first after it (start()) / ticking.
  std::atomic<Run> run_{Run::unconfigured};  // written by configure() and the timing checks' switch

  // The commands next (their fields within reach of the FPU's load offsets), then the cold rest.
  SpscQueue<QueuedCommand, kCommandQueueDepth> queue_{};
  Gate gate_{};
  struct Refusals {
    uint32_t count = 0;
    uint16_t id = 0;
    uint8_t length = 0;
    protocol::ErrorReason reason = protocol::ErrorReason::refused;
  };
  Refusals refusals_{};
  JointConfig config_{};
  SpscQueue<ParamResult, kCommandQueueDepth> results_{};
  // A parameter write between the tick and background() (take_write).
  ParamWriteMailbox<QueuedCommand, Prepared> writes_{};
  CalibrationDrift drift_{};  // background()'s

  // deflection_mismatch's slow rule (CalibrationDrift), off the tick, from background(): the
  // fault reaches the tick through the command queue, as the endpoint's do.
  void check_calibration_drift() noexcept;
};

}  // namespace tjc::app

#include "app/joint_commands.hpp"
#include "app/joint_param_write.hpp"