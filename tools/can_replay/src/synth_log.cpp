#include "can_replay/synth_log.hpp"

#include <cmath>
#include <cstring>
#include <numbers>

#include "protocol/protocol.hpp"

namespace tjc::can_log {

namespace {

namespace p = tjc::protocol;
constexpr double kPi = std::numbers::pi;

class Emitter {
 public:
  Emitter(const SynthOptions& o, LogWriter& w) : o_(o), w_(w) {}

  template <class Msg>
  bool emit(const Msg& m, uint8_t node, uint64_t t_ns) {
    if (written_ >= o_.frames) return false;
    p::Frame pf;
    if (p::encode_frame(m, node, o_.fd, pf) != p::EncodeStatus::ok)
      return true;  // skip, keep going
    LogFrame f;
    f.timestamp_ns = t_ns;
    f.set_interface(o_.iface);
    f.id = pf.id;
    f.fd = o_.fd;
    f.fd_flags = o_.fd ? kFdFlagBrs : 0;
    f.length = pf.length;
    std::memcpy(f.data.data(), pf.data.data(), pf.length);
    w_.write(f);
    ++written_;
    return written_ < o_.frames;
  }
  uint64_t written() const { return written_; }

 private:
  const SynthOptions& o_;
  LogWriter& w_;
  uint64_t written_ = 0;
};

}  // namespace

uint64_t synthesize_log(const SynthOptions& options, LogWriter& writer) {
  Emitter e(options, writer);
  if (options.frames == 0) return 0;
  const uint8_t joints =
      options.joints < 1 ? uint8_t{1} : (options.joints > 8 ? uint8_t{8} : options.joints);
  const uint8_t slots = options.fd ? uint8_t{8} : uint8_t{4};
  for (uint64_t tick = 0;; ++tick) {
    const uint64_t t = options.start_ns + tick * 1'000'000u;
    const double s = static_cast<double>(tick) * 1e-3;
    uint64_t dt = 0;
    auto next_t = [&] {
      dt += 17u + (tick * 7u + dt) % 4u;  // 17-20 us apart, like frames on a 1 Mbit/s bus
      return t + dt * 1000u;
    };
    // Host: grouped torque setpoints.
    for (uint8_t g = 0; g * slots < joints; ++g) {
      p::TorqueGroup m;
      m.group = g;
      m.sequence = static_cast<uint8_t>(tick & 15u);
      for (uint8_t k = 0; k < slots; ++k) {
        m.torque_nm[k] = static_cast<float>(2.0 * std::sin(2.0 * kPi * 0.5 * s + k));
      }
      if (!e.emit(m, 0, next_t())) return e.written();
    }
    if (tick % 50 == 0) {
      p::HostHeartbeat hb;
      hb.counter = static_cast<uint8_t>(tick / 50);
      if (!e.emit(hb, 0, next_t())) return e.written();
    }
    for (uint8_t j = 1; j <= joints; ++j) {
      const double phase = 0.3 * j;
      p::TelemetryFast tf;
      tf.joint_torque_nm = static_cast<float>(2.0 * std::sin(2.0 * kPi * 0.5 * s + phase) +
                                              0.01 * std::sin(977.0 * s));
      tf.link_angle_rad = static_cast<float>(0.5 * std::sin(kPi * s + phase));
      tf.link_velocity_rad_s = static_cast<float>(0.5 * kPi * std::cos(kPi * s + phase));
      tf.state = p::State::enabled;
      tf.mode = p::Mode::torque;
      tf.seq = static_cast<uint8_t>(tick & 15u);
      tf.motor_torque_nm = static_cast<float>(0.02 * std::sin(2.0 * kPi * 0.5 * s + phase));
      tf.dob_estimate_nm = static_cast<float>(0.001 * std::cos(3.0 * s));
      if (!e.emit(tf, j, next_t())) return e.written();
      if (options.fd) {
        p::RawTick rt;
        rt.seq = static_cast<uint8_t>(tick & 0xFFu);
        rt.motor_counts = static_cast<int32_t>(100000.0 * std::sin(kPi * s + phase));
        rt.link_code = static_cast<uint32_t>(8388608.0 + 4000000.0 * std::sin(kPi * s + phase));
        rt.torque_code = static_cast<int32_t>(200000.0 * std::sin(2.0 * kPi * 0.5 * s + phase));
        rt.applied_torque_nm = tf.motor_torque_nm;
        rt.motor_torque_nm = tf.motor_torque_nm;
        rt.command_count = 1;
        if (!e.emit(rt, j, next_t())) return e.written();
      }
      if ((tick + j) % 10 == 0) {
        p::TelemetrySlow ts;
        ts.motor_angle_rad = static_cast<float>(50.0 * std::sin(kPi * s + phase));
        ts.motor_torque_nm = tf.motor_torque_nm;
        ts.dob_estimate_nm = tf.dob_estimate_nm;
        ts.torque_ref_nm = static_cast<float>(2.0 * std::sin(2.0 * kPi * 0.5 * s + phase));
        ts.last_sequence = static_cast<uint8_t>(tick & 0xFFu);
        if (!e.emit(ts, j, next_t())) return e.written();
      }
      if ((tick + 3u * j) % 100 == 0) {
        p::Heartbeat h;
        h.state = p::State::enabled;
        h.counter = static_cast<uint8_t>(tick / 100);
        if (!e.emit(h, j, next_t())) return e.written();
      }
    }
  }
}

}  // namespace tjc::can_log
