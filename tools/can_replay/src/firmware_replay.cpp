// `can_replay firmware`: app::Joint<ReplayHal, float> + app::CanEndpoint on a log's raw ticks.
//
// Two readers walk the same file: one assembles the node's raw ticks (raw_tick, on classic CAN
// with raw_tick_torque and raw_tick_output, paired by seq) with the tick's telemetry_fast; the
// other hands out the host->joint frames in log order. Before each tick the replay feeds host
// frames into the replayed endpoint's receive queue until the commands submitted to the joint
// (taken + queued) match the tick's recorded command_count (mod 256). The tick then reads the
// recorded sensor values, and the drive answers with the recorded applied torque.
#include "can_replay/firmware_replay.hpp"
#include "can_replay/signal_decode.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "protocol/protocol.hpp"

namespace tjc::can_log {

namespace {

// ---- the replay HAL: recorded inputs, the recorded drive reply, a virtual clock ----

struct TickInputs {
  int32_t motor_counts = 0;
  uint32_t link_code = 0;
  int32_t torque_code = 0;
  float applied_nm = 0.0f;
  uint64_t now_us = 0;
};

struct ReplayHal {
  struct MotorEncoder {
    const TickInputs* in;
    int32_t read_counts() { return in->motor_counts; }
  };
  struct LinkEncoder {
    const TickInputs* in;
    uint32_t cpr;
    uint32_t read_code() { return in->link_code; }
    uint32_t counts_per_rev() const { return cpr; }
  };
  struct TorqueSensor {
    const TickInputs* in;
    int32_t full_scale;
    int32_t read_code() { return in->torque_code; }
    int32_t full_scale_code() const { return full_scale; }
  };
  struct Drive {
    const TickInputs* in;
    float apply(float) { return in->applied_nm; }  // what the real drive answered
    void disable() {}
  };
  struct Clock {
    const TickInputs* in;
    uint64_t now_us() { return in->now_us; }
  };
  MotorEncoder motor_encoder;
  LinkEncoder link_encoder;
  TorqueSensor torque_sensor;
  Drive drive;
  Clock clock;
};
static_assert(hal::JointHal<ReplayHal>);

// The endpoint's CAN port: one fed frame at a time in, everything sent is counted and dropped.
class ReplayPort {
 public:
  void feed(const hal::CanFrame& f) {
    pending_ = f;
    has_pending_ = true;
  }
  hal::CanStatus send(const hal::CanFrame& f) {
    if (hal::validate_frame(f, true) != hal::CanStatus::ok) return hal::CanStatus::invalid_frame;
    ++stats_.tx_frames;
    return hal::CanStatus::ok;
  }
  hal::CanStatus receive(hal::CanFrame& f) {
    if (!has_pending_) return hal::CanStatus::would_block;
    f = pending_;
    has_pending_ = false;
    ++stats_.rx_frames;
    return hal::CanStatus::ok;
  }
  bool set_filters(std::span<const hal::CanFilter>) { return true; }
  hal::CanBusState state() const { return hal::CanBusState::error_active; }
  hal::CanErrorCounters error_counters() const { return {}; }
  bool poll_event(hal::CanEvent&) { return false; }
  hal::CanPortStats stats() const { return stats_; }
  bool fd_enabled() const { return true; }

 private:
  hal::CanFrame pending_{};
  bool has_pending_ = false;
  hal::CanPortStats stats_{};
};
static_assert(hal::CanPort<ReplayPort>);

using ReplayJoint = app::Joint<ReplayHal, float>;
using ReplayEndpoint = app::CanEndpoint<ReplayPort, ReplayJoint>;

app::CanEndpointConfig endpoint_config(uint8_t node, bool fd) {
  app::CanEndpointConfig c;
  c.node = node;
  c.fd = fd;
  c.raw_stream = true;
  return c;
}

// One replayed joint board. Not movable (the joint holds the HAL by reference).
struct Engine {
  Engine(const FirmwareReplayOptions& o, uint8_t node, bool fd)
      : hal{{&in}, {&in, o.link_counts_per_rev}, {&in, o.torque_full_scale_code}, {&in}, {&in}},
        joint(hal),
        endpoint(port, joint, endpoint_config(node, fd)) {
    error = joint.configure(o.joint);
  }
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  uint32_t submitted() const {
    return joint.command_counters().taken() + static_cast<uint32_t>(joint.queued_commands());
  }
  void receive(const hal::CanFrame& f) {
    port.feed(f);
    endpoint.service_rx(in.now_us);
  }

  TickInputs in;
  ReplayHal hal;
  ReplayJoint joint;
  ReplayPort port;
  ReplayEndpoint endpoint;
  control::ConfigError error{};
};

// ---- the recorded ticks ----

struct RecordedTick {
  uint8_t seq = 0;
  int32_t motor_counts = 0;
  uint32_t link_code = 0;
  int32_t torque_code = 0;
  float applied_nm = 0;
  float motor_nm = 0;
  uint8_t command_count = 0;
  bool fd = false;
  bool have_torque = false;
  bool have_output = false;
  int state = -1;  // from the tick's telemetry_fast
  int mode = -1;
  uint64_t line = 0;
  uint64_t time_ns = 0;
  bool complete() const { return have_torque && have_output; }
};

// Assembles the node's ticks from reader A; next() gives them in order.
class TickSource {
 public:
  TickSource(LogReader& reader, std::optional<uint8_t> node, bool strict,
             FirmwareReplaySummary& sum, const FirmwareReplayCallbacks& cb)
      : reader_(reader), node_(node), strict_(strict), sum_(sum), cb_(cb) {}

  // The next tick (complete or not); false at the end of the log (or a strict stop).
  bool next(RecordedTick& out) {
    while (!done_) {
      if (!read_one()) {
        done_ = true;
        break;
      }
      if (ready_) {
        ready_ = false;
        out = emitted_;
        return true;
      }
    }
    if (have_pending_) {
      have_pending_ = false;
      out = pending_;
      return true;
    }
    return false;
  }
  std::optional<uint8_t> node() const { return node_; }
  uint64_t first_time_ns() const { return t0_; }

  // The codec's visitor: the messages of a raw tick and the tick's telemetry.
  struct Visitor {
    TickSource* s;
    void on(const protocol::RawTick& m, uint8_t node) { s->on_raw(m, node); }
    void on(const protocol::RawTickTorque& m, uint8_t) {
      if (!s->have_pending_ || s->pending_.fd || s->pending_.seq != m.seq) return;
      s->pending_.torque_code = m.torque_code;
      s->pending_.applied_nm = m.applied_torque_nm;
      s->pending_.have_torque = true;
    }
    void on(const protocol::RawTickOutput& m, uint8_t) {
      if (!s->have_pending_ || s->pending_.fd || s->pending_.seq != m.seq) return;
      s->pending_.motor_nm = m.motor_torque_nm;
      s->pending_.command_count = m.command_count;
      s->pending_.have_output = true;
    }
    void on(const protocol::TelemetryFast& m, uint8_t) {
      // The tick's own telemetry follows its raw frames (CanEndpoint::publish); seq is tick mod 16.
      if (!s->have_pending_ || s->pending_.state >= 0 || (s->pending_.seq & 0x0F) != m.seq) return;
      s->pending_.state = static_cast<int>(m.state);
      s->pending_.mode = static_cast<int>(m.mode);
    }
  };

 private:
  void on_raw(const protocol::RawTick& m, uint8_t node) {
    if (!node_) node_ = node;
    if (have_pending_) {
      emitted_ = pending_;
      ready_ = true;
    }
    pending_ = RecordedTick{};
    have_pending_ = true;
    pending_.seq = m.seq;
    pending_.motor_counts = m.motor_counts;
    pending_.link_code = m.link_code;
    pending_.fd = m.fd;
    pending_.line = reader_.line_number();
    pending_.time_ns = frame_.timestamp_ns;
    if (m.fd) {
      pending_.torque_code = m.torque_code;
      pending_.applied_nm = m.applied_torque_nm;
      pending_.motor_nm = m.motor_torque_nm;
      pending_.command_count = m.command_count;
      pending_.have_torque = pending_.have_output = true;
    }
  }

  // Reads one line; false at the end.
  bool read_one() {
    const ReadStatus st = reader_.next(frame_);
    if (st == ReadStatus::end) return false;
    if (cb_.on_progress && reader_.line_number() >= next_progress_) {
      next_progress_ = reader_.line_number() + (1u << 16);
      cb_.on_progress(reader_);
    }
    if (st == ReadStatus::error) {
      if (cb_.on_error) cb_.on_error(reader_.error());
      if (strict_) {
        sum_.stopped = true;
        return false;
      }
      if (!reader_.error().frame_valid) return true;
    }
    if (!have_t0_) {
      have_t0_ = true;
      t0_ = frame_.timestamp_ns;
    }
    if (frame_.error || frame_.extended || frame_.remote) return true;
    const uint8_t fn = protocol::function_of(frame_.id);
    const uint8_t node = protocol::node_of(frame_.id);
    const bool raw = fn == protocol::RawTick::kFunction;
    const bool part = fn == protocol::RawTickTorque::kFunction ||
                      fn == protocol::RawTickOutput::kFunction ||
                      fn == protocol::TelemetryFast::kFunction;
    if (!raw && !part) return true;
    if (node_ ? node != *node_ : !raw) return true;
    Visitor v{this};
    const protocol::DecodeStatus ds = protocol::decode_frame(
        frame_.id, std::span<const uint8_t>(frame_.data.data(), frame_.length), v);
    if (ds == protocol::DecodeStatus::ok || ds == protocol::DecodeStatus::ignored) return true;
    const DecodeRejection r = decode_rejection(ds, "not a message of this node");
    const ErrorKind kind = r.kind;
    const char* why = r.why;
    std::snprintf(message_, sizeof message_, "id 0x%03X, %u bytes: %s",
                  static_cast<unsigned>(frame_.id), static_cast<unsigned>(frame_.length), why);
    sum_.errors.add(kind);
    if (cb_.on_error) cb_.on_error(LogError{reader_.line_number(), kind, message_, 0, true});
    if (strict_) {
      sum_.stopped = true;
      return false;
    }
    return true;
  }

  LogReader& reader_;
  std::optional<uint8_t> node_;
  bool strict_;
  FirmwareReplaySummary& sum_;
  const FirmwareReplayCallbacks& cb_;
  LogFrame frame_{};
  RecordedTick pending_{};
  RecordedTick emitted_{};
  bool have_pending_ = false;
  bool ready_ = false;
  bool done_ = false;
  bool have_t0_ = false;
  uint64_t t0_ = 0;
  uint64_t next_progress_ = 1u << 16;
  char message_[128] = {};
};

// The host->joint frames of the log in order (reader B; its errors are reader A's too).
class HostFrames {
 public:
  explicit HostFrames(LogReader& reader) : reader_(reader) {}
  void set_node(uint8_t node) { node_ = node; }

  // The next host->joint frame for this node (or broadcast); false at the end.
  bool peek(hal::CanFrame& out, uint64_t& line) {
    if (!have_) have_ = read();
    if (!have_) return false;
    out = frame_;
    line = line_;
    return true;
  }
  void pop() { have_ = false; }

 private:
  bool read() {
    LogFrame f;
    for (;;) {
      const ReadStatus st = reader_.next(f);
      if (st == ReadStatus::end) return false;
      if (st == ReadStatus::error && !reader_.error().frame_valid) continue;
      if (f.error || f.extended || f.remote) continue;
      const protocol::MessageInfo* m = message_of(protocol::function_of(f.id));
      if (m == nullptr || m->direction != protocol::Direction::host_to_joint) continue;
      const uint8_t node = protocol::node_of(f.id);
      if (node != node_ && node != protocol::kBroadcastNode) continue;
      frame_ = to_can_frame(f);
      line_ = reader_.line_number();
      return true;
    }
  }
  static const protocol::MessageInfo* message_of(uint8_t function) {
    for (const protocol::MessageInfo& m : protocol::kMessages) {
      if (m.function == function) return &m;
    }
    return nullptr;
  }

  LogReader& reader_;
  uint8_t node_ = 0;
  hal::CanFrame frame_{};
  uint64_t line_ = 0;
  bool have_ = false;
};

bool is_inactive(int state) {
  return state == static_cast<int>(app::DriveState::disabled) ||
         state == static_cast<int>(app::DriveState::ready);
}

}  // namespace

FirmwareReplaySummary run_firmware_replay(const std::string& path,
                                          const FirmwareReplayOptions& options,
                                          const FirmwareReplayCallbacks& cb) {
  FirmwareReplaySummary sum;
  if (options.node) sum.node = *options.node;
  LogReader ticks_reader;
  LogReader host_reader;
  if (!ticks_reader.open_file(path)) {
    sum.problem = ticks_reader.open_error();
    return sum;
  }
  if (!host_reader.open_file(path)) {
    sum.problem = host_reader.open_error();
    return sum;
  }
  {  // the configuration must be one the joint accepts
    Engine probe(options, 1, false);
    if (probe.error) {
      char text[256];
      std::snprintf(text, sizeof text, "the joint refuses the configuration: %s = %g (allowed %s)",
                    probe.error.field, probe.error.value,
                    probe.error.allowed != nullptr ? probe.error.allowed : "");
      sum.problem = text;
      return sum;
    }
  }
  auto note = [&](uint64_t line, const char* fmt, auto... args) {
    if (!cb.on_note) return;
    char text[256];
    std::snprintf(text, sizeof text, fmt, args...);
    cb.on_note(line, text);
  };

  TickSource source(ticks_reader, options.node, options.strict, sum, cb);
  HostFrames host(host_reader);
  std::unique_ptr<Engine> engine;
  const double period_s = options.joint.control.period_s;
  const auto period_us = static_cast<uint64_t>(period_s * 1e6 + 0.5);
  constexpr uint32_t kQueueDepth = ReplayJoint::kCommandQueueDepth;

  uint32_t offset = 0;     // recorded command_count - replayed submitted(), mod 256
  bool comparing = false;  // inside a segment that started at a start point
  bool have_prev = false;
  RecordedTick prev{};
  uint64_t index = 0;
  double sum_sq = 0.0;
  RecordedTick t;

  while (source.next(t)) {
    const uint64_t this_index = index++;
    if (!t.complete()) {
      ++sum.gaps;
      note(t.line,
           "tick seq %u incomplete (raw_tick_torque or raw_tick_output missing): replay restarts "
           "at the next start point",
           static_cast<unsigned>(t.seq));
      comparing = false;
      have_prev = false;
      continue;
    }
    ++sum.raw_ticks;
    const bool consecutive = have_prev && static_cast<uint8_t>(prev.seq + 1) == t.seq;
    if (have_prev && !consecutive) {
      ++sum.gaps;
      note(t.line, "ticks missing (seq %u after %u): replay restarts at the next start point",
           static_cast<unsigned>(t.seq), static_cast<unsigned>(prev.seq));
      comparing = false;
    }
    if (!engine) {  // the first tick of the log
      sum.node = *source.node();
      sum.fd = t.fd;
      host.set_node(sum.node);
      engine = std::make_unique<Engine>(options, sum.node, t.fd);
      const uint32_t needed = (t.command_count - engine->submitted()) & 0xFFu;
      if (needed > kQueueDepth) {
        // The log holds only part of the commands since the joint's reset: the ones logged before
        // the first raw tick count as taken before it.
        hal::CanFrame f;
        uint64_t line = 0;
        while (host.peek(f, line) && line < t.line) host.pop();
        offset = needed;
        note(t.line,
             "the log starts mid-run (command_count %u at the first raw tick): commands logged "
             "before "
             "line %llu are taken as consumed before it",
             static_cast<unsigned>(t.command_count), static_cast<unsigned long long>(t.line));
      } else if (t.seq == 0) {
        sum.from_reset = true;
        comparing = true;
        ++sum.starts;
        note(t.line, "%s", "starts from the joint's reset (tick 0): compared from the first tick");
      }
    } else if (!comparing && consecutive && t.command_count == prev.command_count &&
               is_inactive(t.state) && t.mode >= 0) {
      // A start point: the joint was disabled or ready before and after a tick without commands,
      // so a freshly configured joint in that state and mode is the recorded one's equal.
      engine = std::make_unique<Engine>(options, sum.node, t.fd);
      uint32_t injected = 0;
      if (t.mode == static_cast<int>(app::ControlMode::position)) {
        app::Command c{app::Command::Kind::select_mode};
        c.mode = app::ControlMode::position;
        injected += engine->joint.submit(c) ? 1u : 0u;
      }
      if (t.state == static_cast<int>(app::DriveState::ready)) {
        injected += engine->joint.submit(app::Command{app::Command::Kind::ready}) ? 1u : 0u;
      }
      offset = (t.command_count - injected) & 0xFFu;
      comparing = true;
      ++sum.starts;
      note(t.line, "start point at raw tick %llu (seq %u, %s): compared from here",
           static_cast<unsigned long long>(this_index), static_cast<unsigned>(t.seq),
           t.state == static_cast<int>(app::DriveState::ready) ? "ready" : "disabled");
    }
    Engine& e = *engine;
    e.in.now_us = this_index * period_us;

    // Feed the host frames this tick took.
    uint32_t needed = (t.command_count - e.submitted() - offset) & 0xFFu;
    if (needed > kQueueDepth) {
      ++sum.command_mismatches;
      note(t.line,
           "tick seq %u: the replay has %u commands more than the recorded command_count %u: "
           "realigned",
           static_cast<unsigned>(t.seq), static_cast<unsigned>(256u - needed),
           static_cast<unsigned>(t.command_count));
      offset = (offset + needed) & 0xFFu;
      needed = 0;
      comparing = false;
    }
    while (needed > 0) {
      if (e.joint.queued_commands() >= kQueueDepth) {
        ++sum.command_mismatches;
        note(t.line, "tick seq %u: more commands than the joint's queue holds",
             static_cast<unsigned>(t.seq));
        break;
      }
      hal::CanFrame f;
      uint64_t line = 0;
      if (!host.peek(f, line)) {
        ++sum.command_mismatches;
        note(t.line, "tick seq %u took %u more commands than the log has host frames for",
             static_cast<unsigned>(t.seq), static_cast<unsigned>(needed));
        break;
      }
      host.pop();
      e.receive(f);
      ++sum.host_frames;
      needed = (t.command_count - e.submitted() - offset) & 0xFFu;
      if (needed > kQueueDepth) {  // a frame the recorded joint dropped (queue full)
        ++sum.command_mismatches;
        note(line,
             "tick seq %u: command frame at line %llu did not count on the recorded joint: "
             "realigned",
             static_cast<unsigned>(t.seq), static_cast<unsigned long long>(line));
        offset = (offset + needed) & 0xFFu;
        needed = 0;
      }
    }

    // The tick, as the board runs it.
    e.in.motor_counts = t.motor_counts;
    e.in.link_code = t.link_code;
    e.in.torque_code = t.torque_code;
    e.in.applied_nm = t.applied_nm;
    e.joint.tick();
    e.endpoint.publish(e.joint.telemetry());
    e.joint.background();  // as the board's main loop, after each tick
    ++sum.ticks_replayed;
    prev = t;
    have_prev = true;

    if (!comparing) {
      ++sum.ticks_warmup;
      continue;
    }
    ReplayTick r;
    r.index = this_index;
    r.seq = t.seq;
    r.line = t.line;
    r.time_s = static_cast<double>(t.time_ns - source.first_time_ns()) * 1e-9;
    r.recorded_nm = t.motor_nm;
    r.replayed_nm = e.joint.telemetry().motor_torque_nm;
    r.recorded_state = t.state;
    r.replayed_state = static_cast<int>(e.joint.state());
    uint32_t a = 0;
    uint32_t b = 0;
    std::memcpy(&a, &r.recorded_nm, sizeof a);
    std::memcpy(&b, &r.replayed_nm, sizeof b);
    if (a == b) {
      r.diff_nm = 0.0;
    } else {
      const double d =
          std::fabs(static_cast<double>(r.recorded_nm) - static_cast<double>(r.replayed_nm));
      r.diff_nm = std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
    }
    const bool state_differs = (t.state >= 0 && t.state != r.replayed_state) ||
                               (t.mode >= 0 && t.mode != static_cast<int>(e.joint.mode()));
    if (state_differs) ++sum.state_mismatches;
    r.diverged = state_differs ||
                 (options.tolerance_nm <= 0.0 ? a != b : !(r.diff_nm <= options.tolerance_nm));
    ++sum.ticks_compared;
    if (std::isfinite(r.diff_nm)) {
      sum_sq += r.diff_nm * r.diff_nm;
    }
    if (r.diff_nm > sum.max_abs_diff_nm) sum.max_abs_diff_nm = r.diff_nm;
    if (r.diverged) {
      ++sum.ticks_diverged;
      if (!sum.first_divergence) sum.first_divergence = r;
    }
    if (cb.on_tick) cb.on_tick(r);
  }
  if (cb.on_progress) cb.on_progress(ticks_reader);
  sum.lines = ticks_reader.line_number();
  sum.frames = ticks_reader.frames();
  for (std::size_t k = 0; k < kErrorKindCount; ++k)
    sum.errors.by_kind[k] += ticks_reader.error_counts().by_kind[k];
  if (sum.ticks_compared > 0)
    sum.rms_diff_nm = std::sqrt(sum_sq / static_cast<double>(sum.ticks_compared));
  if (sum.problem.empty()) {
    if (!source.node()) {
      sum.problem =
          "no raw_tick frames in the log: record with the joint's parameter raw_stream = 1";
    } else if (sum.raw_ticks == 0) {
      char text[160];
      std::snprintf(text, sizeof text,
                    "no complete raw tick for node %u (record with raw_stream = 1)",
                    static_cast<unsigned>(*source.node()));
      sum.problem = text;
    } else if (sum.ticks_compared == 0) {
      sum.problem =
          "no start point: the log never starts from the joint's reset, nor shows it disabled or "
          "ready on a "
          "tick without commands";
    }
  }
  return sum;
}

}  // namespace tjc::can_log
