#include "bus_load.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include "hal/can_frame_time.hpp"
#include "protocol/protocol.hpp"

namespace tjc::busload {

namespace {

namespace p = tjc::protocol;

const p::MessageInfo* find_by_name(std::string_view name) {
  for (const p::MessageInfo& m : p::kMessages) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::string known_messages() {
  std::string known;
  for (const p::MessageInfo& k : p::kMessages) {
    if (!known.empty()) known += ", ";
    known += k.name;
  }
  return known;
}

std::string_view name_of(uint8_t function) {
  const p::MessageInfo* m = p::find_message(function);
  return m != nullptr ? m->name : std::string_view{};
}

std::string number(double v) {
  std::string s = std::to_string(v);
  // std::to_string gives 6 decimals; drop the trailing zeros for messages.
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s;
}

// A bit rate the frame-time helpers take: a whole number of bit/s in 1..2^32-1.
std::optional<uint32_t> to_bitrate(double v) {
  if (!std::isfinite(v) || v <= 0.0 || v != std::floor(v) ||
      v > static_cast<double>(std::numeric_limits<uint32_t>::max())) {
    return std::nullopt;
  }
  return static_cast<uint32_t>(v);
}

Stream nominal(std::string_view message, Scope scope, int group_size = 1) {
  const p::MessageInfo* m = find_by_name(message);
  return Stream{std::string(message), m != nullptr ? static_cast<double>(m->rate_hz) : 0.0, scope,
                group_size};
}

ComputeResult fail(std::string message) {
  return ComputeResult{std::nullopt, std::move(message)};
}

const StreamLoad* find_load(const Report& r, std::string_view message) {
  for (const StreamLoad& s : r.streams) {
    if (s.message == message) return &s;
  }
  return nullptr;
}

// A stream's time per joint, in % of the bus: its frames shared by joints_per_frame joints.
double per_joint_percent(const StreamLoad& s) {
  return s.us_per_frame * s.rate_hz / s.joints_per_frame / 1e4;
}

void add_targets(const BusConfig& c, Report& r) {
  const auto& t = p::kBusLoadTargets;
  const StreamLoad* cmd = find_load(r, name_of(t.command_function));
  const StreamLoad* tel = find_load(r, name_of(t.telemetry_function));
  if (cmd == nullptr || tel == nullptr || cmd->rate_hz != t.rate_hz || tel->rate_hz != t.rate_hz) {
    return;  // the targets are about the command + telemetry pair at 1 kHz
  }
  const std::string pair =
      cmd->message + " + " + tel->message + " at " + std::to_string(t.rate_hz) + " Hz";
  if (!c.fd && c.arbitration_bitrate == t.classic_bitrate) {
    const double load = per_joint_percent(*cmd) + per_joint_percent(*tel);
    r.targets.push_back({"classic " + number(t.classic_bitrate / 1e6) +
                             " Mbit/s, per joint: " + pair + " (command shared by " +
                             std::to_string(cmd->joints_per_frame) + ")",
                         load, t.classic_target_percent, load <= t.classic_target_percent});
  }
  if (c.fd && c.arbitration_bitrate == t.fd_arbitration_bitrate &&
      c.data_bitrate == t.fd_data_bitrate && c.joints == t.fd_joints) {
    const double load = cmd->percent + tel->percent;
    r.targets.push_back({"CAN FD " + number(t.fd_arbitration_bitrate / 1e6) + "/" +
                             number(t.fd_data_bitrate / 1e6) + " Mbit/s, " +
                             std::to_string(t.fd_joints) + " joints: " + pair,
                         load, t.fd_target_percent, load <= t.fd_target_percent});
  }
}

}  // namespace

const char* scope_name(Scope scope) {
  switch (scope) {
    case Scope::per_joint:
      return "per_joint";
    case Scope::per_group:
      return "per_group";
    case Scope::per_bus:
      return "per_bus";
  }
  return "?";
}

std::vector<Stream> default_streams(bool fd, bool only_fast) {
  const int group =
      static_cast<int>(fd ? p::TorqueGroup::kTorqueNmCount : p::TorqueGroup::kTorqueNmClassicCount);
  const std::string_view command = name_of(p::kBusLoadTargets.command_function);
  const std::string_view telemetry = name_of(p::kBusLoadTargets.telemetry_function);
  if (only_fast)
    return {nominal(command, Scope::per_group, group), nominal(telemetry, Scope::per_joint)};
  return {nominal(command, Scope::per_group, group),
          nominal(p::HostHeartbeat::kName, Scope::per_bus), nominal(telemetry, Scope::per_joint),
          nominal(p::TelemetrySlow::kName, Scope::per_joint),
          nominal(p::Heartbeat::kName, Scope::per_joint)};
}

BusConfig default_config(int joints, bool fd) {
  const auto& t = p::kBusLoadTargets;
  return BusConfig{joints, fd,
                   static_cast<double>(fd ? t.fd_arbitration_bitrate : t.classic_bitrate),
                   static_cast<double>(t.fd_data_bitrate), default_streams(fd)};
}

std::optional<std::string> set_rate(BusConfig& config, const std::string& message, double rate_hz) {
  const p::MessageInfo* m = find_by_name(message);
  if (m == nullptr) return "unknown message '" + message + "' (known: " + known_messages() + ")";
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    return "rate of " + message + " must be positive, not " + number(rate_hz) + " Hz";
  }
  for (Stream& s : config.streams) {
    if (s.message == message) {
      s.rate_hz = rate_hz;
      return std::nullopt;
    }
  }
  // A message the configuration does not send yet: one frame per joint, or per bus for a
  // broadcast-only one.
  const Scope scope = m->nodes == p::NodeScope::broadcast ? Scope::per_bus : Scope::per_joint;
  config.streams.push_back(Stream{message, rate_hz, scope, 1});
  return std::nullopt;
}

ComputeResult compute(const BusConfig& c) {
  if (c.joints < 1 || c.joints > p::kMaxNode) {
    return fail("joints must be 1.." + std::to_string(p::kMaxNode) + ", not " +
                std::to_string(c.joints));
  }
  const std::optional<uint32_t> arb = to_bitrate(c.arbitration_bitrate);
  if (!arb) {
    return fail(std::string(c.fd ? "arbitration" : "classic") +
                " bit rate must be a positive whole number of bit/s, not " +
                number(c.arbitration_bitrate));
  }
  const std::optional<uint32_t> data = c.fd ? to_bitrate(c.data_bitrate) : arb;
  if (!data) {
    return fail("data bit rate must be a positive whole number of bit/s, not " +
                number(c.data_bitrate));
  }
  if (c.streams.empty()) return fail("no streams: nothing to compute");

  Report r;
  for (const Stream& s : c.streams) {
    const p::MessageInfo* m = find_by_name(s.message);
    if (m == nullptr) {
      return fail("unknown message '" + s.message + "' (known: " + known_messages() + ")");
    }
    if (!std::isfinite(s.rate_hz) || s.rate_hz <= 0.0) {
      return fail("rate of " + s.message + " must be positive, not " + number(s.rate_hz) + " Hz");
    }
    if (s.scope == Scope::per_group && s.group_size < 1) {
      return fail("group size of " + s.message + " must be at least 1, not " +
                  std::to_string(s.group_size));
    }
    if (find_load(r, s.message) != nullptr) return fail("message " + s.message + " listed twice");

    StreamLoad l;
    l.message = s.message;
    l.scope = s.scope;
    l.rate_hz = s.rate_hz;
    int frames_per_period = 1;
    switch (s.scope) {
      case Scope::per_joint:
        l.joints_per_frame = 1;
        frames_per_period = c.joints;
        break;
      case Scope::per_group:
        l.joints_per_frame = s.group_size;
        frames_per_period = (c.joints + s.group_size - 1) / s.group_size;
        break;
      case Scope::per_bus:
        l.joints_per_frame = c.joints;
        frames_per_period = 1;
        break;
    }
    l.frames_per_s = frames_per_period * s.rate_hz;
    l.payload_bytes = c.fd ? m->fd_length : m->classic_length;
    // 11-bit identifiers; FD frames switch the bit rate.
    const hal::CanFrameBits bits =
        hal::worst_case_frame_bits(l.payload_bytes, {.extended = false, .fd = c.fd, .brs = c.fd});
    l.arbitration_bits = bits.nominal;
    l.data_bits = bits.data;
    l.us_per_frame = hal::frame_time_us(bits, *arb, c.fd ? *data : 0);
    l.bits_per_frame = l.arbitration_bits + l.data_bits;
    l.us_per_s = l.frames_per_s * l.us_per_frame;
    l.percent = l.us_per_s / 1e4;  // of 1e6 us per second
    r.total_frames_per_s += l.frames_per_s;
    r.total_us_per_s += l.us_per_s;
    r.streams.push_back(std::move(l));
  }
  r.total_percent = r.total_us_per_s / 1e4;
  add_targets(c, r);
  return ComputeResult{std::move(r), {}};
}

}  // namespace tjc::busload
