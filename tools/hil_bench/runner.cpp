#include "runner.hpp"

#include <cmath>
#include <limits>
#include <optional>

#include <cstdio>

#include "joint_client.hpp"

namespace tjc::bench {

namespace {

namespace p = protocol;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// The frames the bench sends pass through here on their way to the target's bus (for the log).
class RecordingBus : public client::HostBus {
 public:
  RecordingBus(client::HostBus& inner, const RunnerOptions& options)
      : inner_(inner), options_(options) {}
  bool send(const hal::CanFrame& frame) override {
    const bool ok = inner_.send(frame);
    if (ok && options_.on_frame) {
      hal::CanFrame stamped = frame;
      stamped.timestamp_us = inner_.now_us();
      options_.on_frame(stamped, true);
    }
    return ok;
  }
  bool receive(hal::CanFrame& frame) override { return inner_.receive(frame); }
  uint64_t now_us() override { return inner_.now_us(); }
  void wait_until(uint64_t deadline_us) override { inner_.wait_until(deadline_us); }
  bool fd() const override { return inner_.fd(); }
  std::string last_error() const override { return inner_.last_error(); }

 private:
  client::HostBus& inner_;
  const RunnerOptions& options_;
};

// splitmix64: the same drops for the same seed everywhere.
struct Rng {
  uint64_t s;
  double uniform() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

// The setpoint a step asks for `t` seconds after it started.
double torque_at(const Step& s, double t) {
  switch (s.action) {
    case Action::torque_step:
      return s.torque_nm;
    case Action::torque_sine:
      return s.offset + s.amplitude * std::sin(2 * kPi * s.frequency_hz * t);
    case Action::torque_chirp: {
      const double T = s.duration_s;
      double phase = 0;
      if (s.log_sweep && s.f1_hz != s.f0_hz) {
        const double k = std::log(s.f1_hz / s.f0_hz);
        phase = 2 * kPi * s.f0_hz * T * (std::exp(k * t / T) - 1.0) / k;
      } else {
        phase = 2 * kPi * (s.f0_hz * t + (s.f1_hz - s.f0_hz) * t * t / (2 * T));
      }
      return s.offset + s.amplitude * std::sin(phase);
    }
    default:
      return 0;
  }
}
double angle_at(const Step& s, double t) {
  if (s.action == Action::position_sine) {
    return s.offset + s.amplitude * std::sin(2 * kPi * s.frequency_hz * t);
  }
  return s.angle_rad;
}
// The trajectory's velocity, sent as the position setpoint's feed-forward.
double velocity_at(const Step& s, double t) {
  if (s.action == Action::position_sine) {
    const double w = 2 * kPi * s.frequency_hz;
    return s.amplitude * w * std::cos(w * t);
  }
  return 0.0;
}

class Run {
 public:
  Run(const Scenario& sc, Target& target, const RunnerOptions& options)
      : sc_(sc),
        target_(target),
        options_(options),
        bus_(target.bus(), options),
        client_(bus_),
        node_(target.node()),
        rng_{options.seed} {
    record_.target = target.describe();
    record_.spans.resize(sc.steps.size());
    client_.on_frame = [this](const hal::CanFrame& f) { on_frame(f); };
  }

  RunRecord run() {
    t0_us_ = bus_.now_us();
    if (!prepare()) {
      finish();
      return std::move(record_);
    }
    for (size_t i = 0; i < sc_.steps.size() && !record_.aborted; ++i) {
      step_ = static_cast<int>(i);
      if (options_.progress) {
        options_.progress(sc_.name + ": " + sc_.steps[i].label + " (" +
                          to_string(sc_.steps[i].action) + ")");
      }
      StepSpan& span = record_.spans[i];
      span.start_s = now_s();
      span.ran = true;
      run_step(sc_.steps[i], span);
      span.end_s = now_s();
    }
    step_ = -1;
    if (!record_.aborted && sc_.settle_s > 0) keep_commanding(sc_.settle_s);
    finish();
    return std::move(record_);
  }

 private:
  double now_s() { return static_cast<double>(bus_.now_us() - t0_us_) * 1e-6; }

  // The joint must answer, be out of fault and disabled before the first step.
  bool prepare() {
    const auto v = client_.version(node_);
    if (!v) {
      record_.setup_error = v.error().message;
      return false;
    }
    record_.protocol_version =
        std::to_string(v->protocol_major) + "." + std::to_string(v->protocol_minor);
    record_.spec_hash = v->spec_hash;
    if (!v->compatible()) {
      record_.setup_error = "node " + std::to_string(node_) + " speaks another protocol version";
      return false;
    }
    const auto t = client_.next_telemetry(node_);
    if (!t) {
      record_.setup_error = t.error().message;
      return false;
    }
    if (t->state == p::State::fault) {
      if (auto s = client_.clear_faults(node_); !s) {
        record_.setup_error = "cannot clear the joint's faults: " + s.error().message;
        return false;
      }
    }
    if (auto s = client_.disable(node_); !s) {
      record_.setup_error = "cannot disable the joint: " + s.error().message;
      return false;
    }
    return true;
  }

  void finish() {
    // Leave the joint disabled (clearing a fault first), the parameters as they were and the
    // injections removed.
    if (record_.setup_error.empty()) {
      client_.poll();
      const client::JointView& v = client_.view(node_);
      if (v.fast && v.fast->state == p::State::fault) client_.clear_faults(node_);
      client_.disable(node_);
      for (auto it = restore_.rbegin(); it != restore_.rend(); ++it) {
        client_.set_param(node_, it->first, it->second);
      }
    }
    if (target_.can_inject()) target_.inject(Injection::none, 0);
    record_.end_s = now_s();
    if (record_.setup_error.empty()) read_parameters();
  }

  // The joint's firmware version and readable parameters for the report, after the run (the
  // scenario's writes restored): what it ran with. Not recorded as samples.
  void read_parameters() {
    recording_ = false;
    for (const p::ParamInfo& info : p::kParameters) {
      const auto v = client_.get_param(node_, info.id);
      if (!v) continue;  // not readable (write-only commands): not a setting
      if (info.id == static_cast<uint16_t>(p::ParamId::firmware_version)) {
        char hex[16];
        std::snprintf(hex, sizeof hex, "0x%08X", static_cast<unsigned>(v->bits));
        record_.firmware_version = hex;
      }
      record_.parameters.emplace_back(std::string(info.name), v->to_string());
    }
  }

  void on_frame(const hal::CanFrame& f) {
    if (options_.on_frame) options_.on_frame(f, false);
    if (!recording_) return;
    if (f.extended || f.remote || p::node_of(f.id) != node_) return;
    const double t = static_cast<double>(f.timestamp_us - t0_us_) * 1e-6;
    const uint8_t function = p::function_of(f.id);
    if (function == p::TelemetryFast::kFunction) {
      p::TelemetryFast m;
      if (p::decode(f.payload(), &m) != p::DecodeStatus::ok) return;
      record_.fast.push_back({t, m.joint_torque_nm, m.link_angle_rad, m.link_velocity_rad_s,
                              m.motor_torque_nm, m.dob_estimate_nm, static_cast<uint8_t>(m.state),
                              static_cast<uint8_t>(m.mode), torque_cmd_, angle_cmd_, step_});
      check_limits(m, t);
    } else if (function == p::TelemetrySlow::kFunction) {
      p::TelemetrySlow m;
      if (p::decode(f.payload(), &m) != p::DecodeStatus::ok || record_.fast.empty()) return;
      record_.slow.push_back({t, m.torque_ref_nm, record_.fast.back().torque_nm, m.faults, step_});
    } else if (function == p::FaultReport::kFunction) {
      p::FaultReport m;
      if (p::decode(f.payload(), &m) != p::DecodeStatus::ok) return;
      record_.fault_reports.emplace_back(t, m.faults);
      record_.faults_seen = static_cast<uint16_t>(record_.faults_seen | m.faults);
    }
  }

  void check_limits(const p::TelemetryFast& m, double t) {
    if (record_.aborted) return;
    const SafetyLimits& l = sc_.limits;
    char why[160] = {};
    const auto torque = static_cast<double>(m.joint_torque_nm);
    const auto velocity = static_cast<double>(m.link_velocity_rad_s);
    const auto angle = static_cast<double>(m.link_angle_rad);
    if (std::fabs(torque) > l.max_joint_torque_nm) {
      std::snprintf(why, sizeof why, "joint torque %.3g Nm beyond the limit %.3g Nm at %.3f s",
                    static_cast<double>(m.joint_torque_nm), l.max_joint_torque_nm, t);
    } else if (std::fabs(velocity) > l.max_link_velocity_rad_s) {
      std::snprintf(why, sizeof why, "link velocity %.3g rad/s beyond the limit %.3g at %.3f s",
                    static_cast<double>(m.link_velocity_rad_s), l.max_link_velocity_rad_s, t);
    } else if (angle < l.min_angle_rad || angle > l.max_angle_rad) {
      std::snprintf(why, sizeof why, "link angle %.3g rad outside %.3g..%.3g at %.3f s",
                    static_cast<double>(m.link_angle_rad), l.min_angle_rad, l.max_angle_rad, t);
    } else {
      return;
    }
    record_.aborted = true;
    record_.abort_reason = std::string("safety limit: ") + why;
    client_.disable(node_);  // at once; finish() makes sure again
  }

  // Sends setpoints for `duration_s` according to `step` (hold: the last ones; nullptr: keep
  // commanding what was last commanded), with host heartbeats.
  void command_for(double duration_s, const Step* step) {
    const auto interval = static_cast<uint64_t>(1e6 / sc_.setpoint_rate_hz);
    const uint64_t start = bus_.now_us();
    const uint64_t end = start + static_cast<uint64_t>(duration_s * 1e6);
    uint64_t next_heartbeat = start;
    uint64_t next = start;
    while (!record_.aborted) {
      const uint64_t now = bus_.now_us();
      if (now >= end) break;
      if (now >= next) {
        const double t = static_cast<double>(now - start) * 1e-6;
        if (step != nullptr &&
            (step->action == Action::torque_step || step->action == Action::torque_sine ||
             step->action == Action::torque_chirp)) {
          torque_cmd_ = torque_at(*step, t);
          angle_cmd_ = kNaN;
        } else if (step != nullptr && (step->action == Action::position_step ||
                                       step->action == Action::position_sine)) {
          angle_cmd_ = angle_at(*step, t);
          velocity_cmd_ = velocity_at(*step, t);
          torque_cmd_ = kNaN;
        }
        send_setpoint();
        if (now >= next_heartbeat) {
          client_.host_heartbeat(node_);
          next_heartbeat = now + 20'000;
        }
        next += interval;
        if (next < now) next = now + interval;  // fell behind (real bus): no burst
      }
      client_.listen(std::min(next, end) > bus_.now_us() ? std::min(next, end) - bus_.now_us() : 0);
      client_.poll();
    }
  }
  void keep_commanding(double duration_s) { command_for(duration_s, nullptr); }

  void send_setpoint() {
    if (std::isnan(torque_cmd_) && std::isnan(angle_cmd_)) return;  // nothing commanded yet
    if (drop_probability_ > 0 && rng_.uniform() < drop_probability_) {
      ++record_.setpoints_dropped;
      return;
    }
    ++record_.setpoints_sent;
    if (!std::isnan(torque_cmd_)) {
      client_.torque(node_, static_cast<float>(torque_cmd_));
    } else {
      client_.position(node_, static_cast<float>(angle_cmd_), static_cast<float>(velocity_cmd_));
    }
  }

  void run_step(const Step& s, StepSpan& span) {
    const auto expect = [&](const client::Status& st, const char* what) {
      const std::string got = st                                            ? "ok"
                              : st.error().code == client::ErrorCode::fault ? "fault"
                                                                            : "refused";
      if (got == s.expect) return;
      span.error = std::string(what) + ": expected " + s.expect + ", got " +
                   (st ? std::string("ok") : st.error().message);
    };
    switch (s.action) {
      case Action::enable: {
        const client::Status st = client_.enable(node_);
        if (st) {  // a fresh enable holds where the joint is: command that, not a stale value
          torque_cmd_ = kNaN;
          angle_cmd_ = kNaN;
        }
        expect(st, "enable");
        break;
      }
      case Action::disable:
        expect(client_.disable(node_), "disable");
        break;
      case Action::quick_stop:
        expect(client_.quick_stop(node_), "quick_stop");
        torque_cmd_ = kNaN;
        angle_cmd_ = kNaN;
        break;
      case Action::clear_faults:
        expect(client_.clear_faults(node_), "clear_faults");
        break;
      case Action::mode: {
        const client::Status st =
            client_.select_mode(node_, s.mode == "position" ? p::Mode::position : p::Mode::torque);
        if (!st) span.error = "mode " + s.mode + ": " + st.error().message;
        torque_cmd_ = kNaN;
        angle_cmd_ = kNaN;
        break;
      }
      case Action::set_param: {
        const p::ParamInfo* info = client::JointClient::find_param(s.param);
        if (info == nullptr) {
          span.error = "no parameter '" + s.param + "'";
          break;
        }
        char text[64];
        std::snprintf(text, sizeof text, "%.9g", s.value);
        const auto bits = client::JointClient::parse_param_value(*info, text);
        if (!bits) {
          span.error = bits.error().message;
          break;
        }
        const auto before = client_.get_param(node_, info->id);
        const auto r = client_.set_param(node_, info->id, *bits);
        if (!r) {
          span.error = r.error().message;
        } else if (before) {
          restore_.emplace_back(info->id, before->bits);
        }
        break;
      }
      case Action::torque_step:
      case Action::torque_sine:
      case Action::torque_chirp:
      case Action::position_step:
      case Action::position_sine:
        command_for(s.duration_s, &s);
        break;
      case Action::hold:
        command_for(s.duration_s, nullptr);
        break;
      case Action::wait:
        client_.listen(static_cast<uint64_t>(s.duration_s * 1e6));
        break;
      case Action::inject:
        if (s.injection == Injection::lost_commands) {
          drop_probability_ = s.value;
        } else if (s.injection == Injection::none) {
          drop_probability_ = 0;
          if (target_.can_inject()) target_.inject(Injection::none, 0);
        } else if (!target_.inject(s.injection, s.value)) {
          span.skipped = true;
        }
        break;
    }
  }

  const Scenario& sc_;
  Target& target_;
  const RunnerOptions& options_;
  RecordingBus bus_;
  client::JointClient client_;
  uint8_t node_;
  Rng rng_;
  RunRecord record_;
  uint64_t t0_us_ = 0;
  bool recording_ = true;  // telemetry goes into the record (not while reading parameters)
  int step_ = -1;
  double torque_cmd_ = kNaN;
  double angle_cmd_ = kNaN;
  double velocity_cmd_ = 0;
  double drop_probability_ = 0;
  std::vector<std::pair<uint16_t, uint32_t>> restore_;  // parameter id, value before
};

}  // namespace

RunRecord run_scenario(const Scenario& scenario, Target& target, const RunnerOptions& options) {
  Run run(scenario, target, options);
  return run.run();
}

}  // namespace tjc::bench
