// The host side of the joint protocol: discover joints, change their state, command them, read
// their telemetry, get and set parameters, measure round-trip latency. One JointClient per bus;
// every call is synchronous with a timeout and returns what happened as a value (ClientError
// says which of timeout / refused / fault / ... it was, with a message for a person).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "host_bus.hpp"
#include "protocol/protocol.hpp"

namespace tjc::client {

enum class ErrorCode {
  timeout,           // the joint did not answer in time
  refused,           // the joint answered no (error_report, param status, state not reached)
  fault,             // the joint is (or went) in the fault state
  transport,         // the bus would not take a frame
  invalid_argument,  // the request cannot be encoded (unknown name, value outside the spec)
  mismatch,          // protocol version or spec hash differs from this host's
};
const char* to_string(ErrorCode code);

struct ClientError {
  ErrorCode code;
  std::string message;
};

// A value or the reason there is none.
template <class T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}    // NOLINT(google-explicit-constructor)
  Result(ClientError e) : v_(std::move(e)) {}  // NOLINT(google-explicit-constructor)
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const { return std::get<0>(v_); }
  T& value() { return std::get<0>(v_); }
  const T& operator*() const { return value(); }
  const T* operator->() const { return &value(); }
  const ClientError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, ClientError> v_;
};
struct Done {};
using Status = Result<Done>;

struct NodeInfo {
  uint8_t node = 0;
  uint8_t protocol_major = 0, protocol_minor = 0;
  uint32_t spec_hash = 0;
  bool fd_capable = false, raw_capable = false;
  bool compatible() const;  // same major version and spec hash as this host
};

// What the host last heard from one joint.
struct JointView {
  std::optional<protocol::TelemetryFast> fast;
  uint64_t fast_time_us = 0;
  std::optional<protocol::TelemetrySlow> slow;
  std::optional<protocol::Heartbeat> heartbeat;
  uint64_t heartbeat_time_us = 0;
  std::optional<protocol::FaultReport> fault_report;
  uint64_t fault_time_us = 0;
  std::optional<protocol::ErrorReport> error_report;
  uint64_t error_time_us = 0;
  uint64_t frames = 0;
};

struct ParamValue {
  const protocol::ParamInfo* info = nullptr;
  uint32_t bits = 0;
  double as_double() const { return protocol::param_value(info->type, bits); }
  std::string to_string() const;  // "0.0109 Nm/Nm", "damp (1)"... as a person reads it
};

struct LatencyStats {
  int sent = 0, received = 0;
  double min_us = 0, median_us = 0, p99_us = 0, max_us = 0, mean_us = 0;
};

struct ClientOptions {
  uint64_t timeout_us = 100'000;  // per request
  int retries = 2;                // extra attempts for idempotent requests (reads, writes, echo)
};

// Named faults of the latched fault bits (firmware/app/joint.hpp FaultBit), for messages.
std::string fault_names(uint16_t faults);

// An error_report for a person: "rejected torque_setpoint (id 0x041, 4 bytes): refused".
std::string describe(const protocol::ErrorReport& report);

class JointClient {
 public:
  explicit JointClient(HostBus& bus, ClientOptions options = {});

  // Every joint that answers a broadcast version_request within `window_us`, by node.
  Result<std::vector<NodeInfo>> discover(uint64_t window_us = 50'000);
  Result<NodeInfo> version(uint8_t node);

  // State changes wait until the joint's telemetry shows the state (or it faults / refuses).
  Status enable(uint8_t node);
  Status disable(uint8_t node);
  Status quick_stop(uint8_t node);
  Status clear_faults(uint8_t node);
  Status select_mode(uint8_t node, protocol::Mode mode);

  // Setpoints: one frame each with the node's next sequence number; no answer is awaited (the
  // telemetry shows the effect). Values outside the spec's ranges are refused here.
  Status torque(uint8_t node, float torque_nm);
  Status position(uint8_t node, float angle_rad, float velocity_rad_s = 0, float torque_ff_nm = 0);
  Status host_heartbeat(uint8_t node);

  Result<ParamValue> get_param(uint8_t node, uint16_t id);
  Result<ParamValue> set_param(uint8_t node, uint16_t id, uint32_t bits);
  // Parameter by name or number, value as text in the parameter's type ("0.02", "damp" is not
  // accepted: numbers only, as the spec types them).
  static const protocol::ParamInfo* find_param(std::string_view name_or_id);
  static Result<uint32_t> parse_param_value(const protocol::ParamInfo& info, std::string_view text);

  // One echo request and its answer: the round trip in microseconds on the bus's clock.
  Result<double> echo(uint8_t node);
  Result<LatencyStats> latency(uint8_t node, int count, uint64_t interval_us = 1000);

  // Waits for a telemetry_fast newer than now (the joint is alive and streaming).
  Result<protocol::TelemetryFast> next_telemetry(uint8_t node);

  // Receives for `duration_us`, keeping the views current.
  void listen(uint64_t duration_us);
  // Processes what has arrived without waiting.
  void poll();

  const JointView& view(uint8_t node) const { return views_.at(node); }
  // Called for every received frame (after the views are updated): recording, streaming.
  std::function<void(const hal::CanFrame&)> on_frame;

  HostBus& bus() { return bus_; }
  const ClientOptions& options() const { return options_; }

 private:
  template <class Msg>
  Status send(const Msg& m, uint8_t node);
  // Polls until pred() or the deadline; true if pred() held.
  template <class Pred>
  bool wait_for(uint64_t deadline_us, Pred pred);
  Status state_command(uint8_t node, protocol::Command command, protocol::Mode mode,
                       protocol::State expected);
  Result<ParamValue> param_request(uint8_t node, uint16_t id, std::optional<uint32_t> write);
  void dispatch(const hal::CanFrame& frame, uint64_t t_us);

  HostBus& bus_;
  ClientOptions options_;
  std::array<JointView, 64> views_{};
  std::array<uint8_t, 64> sequence_{};
  // Answers the request in flight is waiting for (one at a time: calls are synchronous).
  std::vector<protocol::VersionResponse> versions_;
  std::vector<uint8_t> version_nodes_;
  std::optional<protocol::ParamResponse> param_answer_;
  uint8_t param_node_ = 0;
  std::vector<std::pair<uint32_t, uint64_t>> echoes_;  // host_time_us, received at
  uint8_t echo_node_ = 0;
};

}  // namespace tjc::client
