#include "joint_client.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "app/joint.hpp"

namespace tjc::client {

namespace p = protocol;

const char* to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::timeout:
      return "timeout";
    case ErrorCode::refused:
      return "refused";
    case ErrorCode::fault:
      return "fault";
    case ErrorCode::transport:
      return "transport";
    case ErrorCode::invalid_argument:
      return "invalid argument";
    case ErrorCode::mismatch:
      return "mismatch";
  }
  return "?";
}

bool NodeInfo::compatible() const {
  return protocol_major == p::kProtocolVersionMajor && spec_hash == p::kSpecHash;
}

std::string describe(const p::ErrorReport& r) {
  const p::MessageInfo* m = p::find_message(p::function_of(r.rejected_id));
  char id[16];
  std::snprintf(id, sizeof id, "0x%03x", static_cast<unsigned>(r.rejected_id));
  return "rejected " + (m != nullptr ? std::string(m->name) : std::string("an unknown message")) +
         " (id " + id + ", " + std::to_string(r.received_length) +
         " bytes): " + std::string(p::to_string(r.reason));
}

std::string fault_names(uint16_t faults) {
  // The spec's enum fault: value k names bit k of the fault words.
  std::string out;
  uint16_t known = 0;
  for (const p::EnumValueInfo& v : p::kEnumValues) {
    if (v.enum_name != "fault" || v.value >= 16) continue;
    const auto bit = static_cast<uint16_t>(1u << v.value);
    known = static_cast<uint16_t>(known | bit);
    if (faults & bit) {
      if (!out.empty()) out += ',';
      out += v.name;
    }
  }
  if (const uint16_t rest = static_cast<uint16_t>(faults & ~known)) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "0x%04x", rest);
    if (!out.empty()) out += ',';
    out += buf;
  }
  return out.empty() ? "none" : out;
}

std::string ParamValue::to_string() const {
  char buf[64];
  switch (info->type) {
    case p::ParamType::float32:
      std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(p::param_float(bits)));
      break;
    case p::ParamType::int32:
      std::snprintf(buf, sizeof buf, "%d", p::param_int(bits));
      break;
    case p::ParamType::boolean:
    case p::ParamType::uint8:
    case p::ParamType::uint16:
    case p::ParamType::uint32:
      std::snprintf(buf, sizeof buf, "%u", bits);
      break;
  }
  std::string s = buf;
  if (!info->unit.empty()) {
    s += ' ';
    s += info->unit;
  }
  return s;
}

JointClient::JointClient(HostBus& bus, ClientOptions options) : bus_(bus), options_(options) {}

template <class Msg>
Status JointClient::send(const Msg& m, uint8_t node) {
  p::Frame f;
  if (p::encode_frame(m, node, bus_.fd(), f) != p::EncodeStatus::ok) {
    return ClientError{ErrorCode::invalid_argument,
                       std::string(Msg::kName) + ": a value is outside the protocol's range"};
  }
  hal::CanFrame out{};
  out.id = f.id;
  out.fd = f.fd;
  out.brs = f.fd;
  out.length = f.length;
  std::copy_n(f.data.begin(), f.length, out.data.begin());
  if (!bus_.send(out)) {
    return ClientError{ErrorCode::transport,
                       "cannot send " + std::string(Msg::kName) + ": " + bus_.last_error()};
  }
  return Done{};
}

void JointClient::dispatch(const hal::CanFrame& frame, uint64_t t_us) {
  if (frame.extended || frame.remote) return;
  const uint8_t node = p::node_of(frame.id);
  JointView& v = views_[node];
  ++v.frames;
  struct Visitor {
    JointClient* self;
    JointView* v;
    uint64_t t;
    void on(const p::TelemetryFast& m, uint8_t) {
      v->fast = m;
      v->fast_time_us = t;
    }
    void on(const p::TelemetrySlow& m, uint8_t) { v->slow = m; }
    void on(const p::Heartbeat& m, uint8_t) {
      v->heartbeat = m;
      v->heartbeat_time_us = t;
    }
    void on(const p::FaultReport& m, uint8_t) {
      v->fault_report = m;
      v->fault_time_us = t;
    }
    void on(const p::ErrorReport& m, uint8_t) {
      v->error_report = m;
      v->error_time_us = t;
    }
    void on(const p::VersionResponse& m, uint8_t node) {
      self->versions_.push_back(m);
      self->version_nodes_.push_back(node);
    }
    void on(const p::ParamResponse& m, uint8_t node) {
      if (node == self->param_node_) self->param_answer_ = m;
    }
    void on(const p::EchoReply& m, uint8_t node) {
      if (node == self->echo_node_) self->echoes_.emplace_back(m.host_time_us, t);
    }
    void on(const p::StateCommand&, uint8_t) {}  // host->joint traffic of other hosts
    void on(const p::TorqueGroup&, uint8_t) {}
    void on(const p::TorqueSetpoint&, uint8_t) {}
    void on(const p::PositionSetpoint&, uint8_t) {}
    void on(const p::HostHeartbeat&, uint8_t) {}
    void on(const p::RawTick&, uint8_t) {}
    void on(const p::RawTickTorque&, uint8_t) {}
    void on(const p::RawTickOutput&, uint8_t) {}
    void on(const p::ParamRead&, uint8_t) {}
    void on(const p::ParamWrite&, uint8_t) {}
    void on(const p::EchoRequest&, uint8_t) {}
    void on(const p::VersionRequest&, uint8_t) {}
  } visitor{this, &v, t_us};
  p::decode_frame(frame.id, frame.payload(), visitor);
}

void JointClient::poll() {
  hal::CanFrame f;
  while (bus_.receive(f)) {
    dispatch(f, f.timestamp_us);
    if (on_frame) on_frame(f);
  }
}

template <class Pred>
bool JointClient::wait_for(uint64_t deadline_us, Pred pred) {
  while (true) {
    poll();
    if (pred()) return true;
    if (bus_.now_us() >= deadline_us) return false;
    bus_.wait_until(deadline_us);
  }
}

void JointClient::listen(uint64_t duration_us) {
  const uint64_t end = bus_.now_us() + duration_us;
  wait_for(end, [] { return false; });
}

Result<std::vector<NodeInfo>> JointClient::discover(uint64_t window_us) {
  versions_.clear();
  version_nodes_.clear();
  if (Status s = send(p::VersionRequest{}, p::kBroadcastNode); !s) return s.error();
  listen(window_us);
  std::vector<NodeInfo> nodes;
  for (size_t i = 0; i < versions_.size(); ++i) {
    const p::VersionResponse& r = versions_[i];
    const uint8_t node = version_nodes_[i];
    if (std::any_of(nodes.begin(), nodes.end(), [&](const NodeInfo& n) { return n.node == node; }))
      continue;
    nodes.push_back(
        {node, r.protocol_major, r.protocol_minor, r.spec_hash, r.fd_capable, r.raw_capable});
  }
  std::sort(nodes.begin(), nodes.end(),
            [](const NodeInfo& a, const NodeInfo& b) { return a.node < b.node; });
  return nodes;
}

Result<NodeInfo> JointClient::version(uint8_t node) {
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    versions_.clear();
    version_nodes_.clear();
    if (Status s = send(p::VersionRequest{}, node); !s) return s.error();
    const uint64_t deadline = bus_.now_us() + options_.timeout_us;
    const auto answered = [&] {
      return std::find(version_nodes_.begin(), version_nodes_.end(), node) != version_nodes_.end();
    };
    if (!wait_for(deadline, answered)) continue;
    const size_t i = static_cast<size_t>(
        std::find(version_nodes_.begin(), version_nodes_.end(), node) - version_nodes_.begin());
    const p::VersionResponse& r = versions_[i];
    return NodeInfo{node,        r.protocol_major, r.protocol_minor,
                    r.spec_hash, r.fd_capable,     r.raw_capable};
  }
  return ClientError{ErrorCode::timeout, "node " + std::to_string(node) + " does not answer"};
}

Status JointClient::state_command(uint8_t node, p::Command command, p::Mode mode,
                                  p::State expected) {
  const JointView& v = views_[node];
  // Resent on silence: a lost state command is harmless to repeat (each is idempotent).
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    const uint64_t sent = bus_.now_us();
    p::StateCommand m;
    m.command = command;
    m.mode = mode;
    if (Status s = send(m, node); !s) return s;
    const uint32_t id = p::StateCommand::can_id(node);
    std::optional<p::State> state;
    std::optional<p::Mode> seen_mode;
    bool rejected = false;
    const auto settled = [&] {
      if (v.error_report && v.error_time_us >= sent && v.error_report->rejected_id == id) {
        rejected = true;
        return true;
      }
      if (v.fast && v.fast_time_us > sent) {
        state = v.fast->state;
        seen_mode = v.fast->mode;
      } else if (v.heartbeat && v.heartbeat_time_us > sent) {
        state = v.heartbeat->state;
        seen_mode = v.heartbeat->mode;
      }
      if (!state) return false;
      const bool mode_ok = command != p::Command::select_mode || seen_mode == mode;
      return *state == expected && mode_ok;
    };
    const bool done = wait_for(sent + options_.timeout_us, settled);
    const std::string who = "node " + std::to_string(node);
    if (rejected) {  // the joint answered with an error_report: say why, and where it stays
      // The tick's telemetry follows its error_report.
      (void)wait_for(sent + options_.timeout_us, [&] {
        return (v.fast && v.fast_time_us > sent) || (v.heartbeat && v.heartbeat_time_us > sent);
      });
      const std::optional<p::State> now = v.fast        ? std::optional(v.fast->state)
                                          : v.heartbeat ? std::optional(v.heartbeat->state)
                                                        : std::nullopt;
      if (now == p::State::fault) {
        const uint16_t faults =
            v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
        return ClientError{ErrorCode::fault,
                           who + " is in fault (" + fault_names(faults) + "): clear-faults first"};
      }
      return ClientError{ErrorCode::refused,
                         who + " rejected " + std::string(p::to_string(command)) + " (" +
                             std::string(p::to_string(v.error_report->reason)) + ")" +
                             (now ? ": stays " + std::string(p::to_string(*now)) : "")};
    }
    if (done) return Done{};
    // Not there within the timeout. (A fault seen earlier may be telemetry from before the
    // command took effect, so only the state at the end counts.)
    if (state && *state == p::State::fault) {
      const uint16_t faults =
          v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
      return ClientError{ErrorCode::fault,
                         who + " is in fault (" + fault_names(faults) + "): clear-faults first"};
    }
    if (state) {  // it answers but does not go there: the state machine refused the command
      return ClientError{ErrorCode::refused, who + " stays " + std::string(p::to_string(*state)) +
                                                 " after " + std::string(p::to_string(command))};
    }
  }
  return ClientError{ErrorCode::timeout,
                     "node " + std::to_string(node) + " sends no telemetry (not on the bus?)"};
}

Status JointClient::enable(uint8_t node) {
  return state_command(node, p::Command::enable, p::Mode::torque, p::State::enabled);
}
Status JointClient::disable(uint8_t node) {
  return state_command(node, p::Command::disable, p::Mode::torque, p::State::disabled);
}
Status JointClient::quick_stop(uint8_t node) {
  return state_command(node, p::Command::quick_stop, p::Mode::torque, p::State::quick_stop);
}
Status JointClient::clear_faults(uint8_t node) {
  return state_command(node, p::Command::clear_faults, p::Mode::torque, p::State::disabled);
}
Status JointClient::select_mode(uint8_t node, p::Mode mode) {
  // Any state but fault keeps its state; wait for the mode in whatever state the joint is.
  poll();
  const JointView& v = views_[node];
  const p::State now =
      v.fast ? v.fast->state : (v.heartbeat ? v.heartbeat->state : p::State::disabled);
  return state_command(node, p::Command::select_mode, mode, now);
}

Status JointClient::torque(uint8_t node, float torque_nm) {
  p::TorqueSetpoint m;
  m.torque_nm = torque_nm;
  m.sequence = ++sequence_[node];
  return send(m, node);
}

Status JointClient::position(uint8_t node, float angle_rad, float velocity_rad_s,
                             float torque_ff_nm) {
  p::PositionSetpoint m;
  m.angle_rad = angle_rad;
  m.velocity_rad_s = velocity_rad_s;
  m.torque_ff_nm = torque_ff_nm;
  m.sequence = ++sequence_[node];
  return send(m, node);
}

Status JointClient::host_heartbeat(uint8_t node) {
  return send(p::HostHeartbeat{}, node);
}

Result<ParamValue> JointClient::param_request(uint8_t node, uint16_t id,
                                              std::optional<uint32_t> write) {
  const p::ParamInfo* info = p::find_parameter(id);
  if (info == nullptr) {
    return ClientError{ErrorCode::invalid_argument, "no parameter " + std::to_string(id)};
  }
  const std::string name(info->name);
  if (write) {
    p::ParamWrite w;
    w.param_id = id;
    w.type = info->type;
    w.value = *write;
    if (const p::ParamStatus s = p::check_param_write(w); s != p::ParamStatus::ok) {
      return ClientError{ErrorCode::invalid_argument, name + ": " + std::string(p::to_string(s))};
    }
  }
  // Storing takes a flash erase and program: on the joint board (F405, 128 KiB bank sectors) the
  // erase alone is typically 1 s and up to 2 s (docs/FIRMWARE.md).
  const bool store = static_cast<p::ParamId>(id) == p::ParamId::store_parameters && write;
  const uint64_t timeout =
      store ? std::max<uint64_t>(options_.timeout_us, 3'000'000) : options_.timeout_us;
  for (int attempt = 0; attempt <= options_.retries; ++attempt) {
    param_answer_.reset();
    param_node_ = node;
    Status s =
        write ? send(p::ParamWrite{id, info->type, *write}, node) : send(p::ParamRead{id}, node);
    if (!s) return s.error();
    const auto answered = [&] { return param_answer_ && param_answer_->param_id == id; };
    if (!wait_for(bus_.now_us() + timeout, answered)) continue;
    const p::ParamResponse& r = *param_answer_;
    if (r.status != p::ParamStatus::ok) {
      std::string msg = "node " + std::to_string(node) + " answers " + name + ": " +
                        std::string(p::to_string(r.status));
      if (r.status == p::ParamStatus::refused) {
        msg += " (drive enabled, or inconsistent with another parameter); value stays " +
               ParamValue{info, r.value}.to_string();
      }
      return ClientError{ErrorCode::refused, msg};
    }
    return ParamValue{info, r.value};
  }
  return ClientError{ErrorCode::timeout,
                     "node " + std::to_string(node) + " does not answer for " + name};
}

Result<ParamValue> JointClient::get_param(uint8_t node, uint16_t id) {
  return param_request(node, id, std::nullopt);
}
Result<ParamValue> JointClient::set_param(uint8_t node, uint16_t id, uint32_t bits) {
  return param_request(node, id, bits);
}

const p::ParamInfo* JointClient::find_param(std::string_view name_or_id) {
  for (const p::ParamInfo& info : p::kParameters) {
    if (info.name == name_or_id) return &info;
  }
  unsigned id = 0;
  const char* end = name_or_id.data() + name_or_id.size();
  const auto [ptr, ec] = std::from_chars(name_or_id.data(), end, id);
  if (ec != std::errc{} || ptr != end || id > 0xFFFF) return nullptr;
  return p::find_parameter(static_cast<uint16_t>(id));
}

Result<uint32_t> JointClient::parse_param_value(const p::ParamInfo& info, std::string_view text) {
  const std::string name(info.name);
  const auto bad = [&](const char* what) {
    return ClientError{ErrorCode::invalid_argument, name + ": '" + std::string(text) + "' " + what};
  };
  const char* begin = text.data();
  const char* end = begin + text.size();
  uint32_t bits = 0;
  switch (info.type) {
    case p::ParamType::float32: {
      // strtof wants a terminated string; from_chars for float is in GCC 11+.
      float v = 0;
      const auto [ptr, ec] = std::from_chars(begin, end, v);
      if (ec != std::errc{} || ptr != end) return bad("is not a number");
      bits = p::param_bits(v);
      break;
    }
    case p::ParamType::int32: {
      int32_t v = 0;
      const auto [ptr, ec] = std::from_chars(begin, end, v);
      if (ec != std::errc{} || ptr != end) return bad("is not a 32-bit integer");
      bits = p::param_bits(v);
      break;
    }
    case p::ParamType::boolean:
      if (text == "1" || text == "true" || text == "on") {
        bits = 1;
        break;
      }
      if (text == "0" || text == "false" || text == "off") {
        bits = 0;
        break;
      }
      return bad("is not a boolean (0/1, true/false, on/off)");
    case p::ParamType::uint8:
    case p::ParamType::uint16:
    case p::ParamType::uint32: {
      const auto [ptr, ec] = std::from_chars(begin, end, bits);
      if (ec != std::errc{} || ptr != end) return bad("is not an unsigned integer");
      break;
    }
  }
  if (!p::param_value_in_range(info, bits)) {
    char range[96];
    std::snprintf(range, sizeof range, "is outside %g..%g", info.min, info.max);
    std::string msg = range;
    if (!info.unit.empty()) msg += " " + std::string(info.unit);
    return bad(msg.c_str());
  }
  return bits;
}

Result<double> JointClient::echo(uint8_t node) {
  echo_node_ = node;
  echoes_.clear();
  const uint64_t sent = bus_.now_us();
  p::EchoRequest m;
  m.host_time_us = static_cast<uint32_t>(sent);
  if (Status s = send(m, node); !s) {
    echo_node_ = 0;
    return s.error();
  }
  std::optional<double> rtt;
  const auto answered = [&] {
    for (const auto& [host_time, received] : echoes_) {
      if (host_time == m.host_time_us) rtt = static_cast<double>(received - sent);
    }
    return rtt.has_value();
  };
  wait_for(sent + options_.timeout_us, answered);
  echo_node_ = 0;
  if (!rtt) {
    return ClientError{ErrorCode::timeout, "no echo answer from node " + std::to_string(node)};
  }
  return *rtt;
}

Result<LatencyStats> JointClient::latency(uint8_t node, int count, uint64_t interval_us) {
  LatencyStats st;
  std::vector<double> rtt;
  for (int i = 0; i < count; ++i) {
    const uint64_t sent = bus_.now_us();
    const Result<double> r = echo(node);
    if (!r && r.error().code != ErrorCode::timeout) return r.error();
    ++st.sent;
    if (r) rtt.push_back(*r);
    const uint64_t next = sent + interval_us;
    if (bus_.now_us() < next) wait_for(next, [] { return false; });
  }
  st.received = static_cast<int>(rtt.size());
  if (rtt.empty()) {
    return ClientError{ErrorCode::timeout, "node " + std::to_string(node) + " answered none of " +
                                               std::to_string(count) + " echo requests"};
  }
  std::sort(rtt.begin(), rtt.end());
  const auto at = [&](double q) {
    return rtt[std::min(rtt.size() - 1, static_cast<size_t>(q * static_cast<double>(rtt.size())))];
  };
  st.min_us = rtt.front();
  st.max_us = rtt.back();
  st.median_us = at(0.5);
  st.p99_us = at(0.99);
  double sum = 0;
  for (const double r : rtt) sum += r;
  st.mean_us = sum / static_cast<double>(rtt.size());
  return st;
}

Result<p::TelemetryFast> JointClient::next_telemetry(uint8_t node) {
  const uint64_t since = bus_.now_us();
  const JointView& v = views_[node];
  if (wait_for(since + options_.timeout_us, [&] { return v.fast && v.fast_time_us > since; })) {
    return *v.fast;
  }
  return ClientError{ErrorCode::timeout, "no telemetry from node " + std::to_string(node)};
}

}  // namespace tjc::client
