// The CAN endpoint's side of the parameter table: its configuration (CanEndpointConfig), what
// param_load_status reports, and one binding per persistent endpoint parameter
// (with_endpoint_field) that serves the endpoint's reads and writes and the persistence's store
// and load alike, as with_joint_field does for the joint (app/joint_parameters.hpp). The
// endpoint's read-only values (counters, bus state, uptime) are not configuration and stay in
// can_endpoint.hpp.
#pragma once

#include <cstdint>

#include "protocol/protocol.hpp"

namespace tjc::app {

struct CanEndpointConfig {
  uint8_t node = 1;                      // 1..63
  bool fd = false;                       // send the FD layouts
  uint16_t telemetry_fast_divider = 1;   // telemetry_fast every N ticks; 0 = off
  uint16_t telemetry_slow_divider = 10;  // telemetry_slow every N ticks (100 Hz at 1 kHz)
  uint16_t heartbeat_divider = 100;      // heartbeat every N ticks (10 Hz); 0 = off
  bool raw_stream = false;               // raw_tick (+ raw_tick_torque/_output on classic CAN)
  bool storage_available = false;        // store_parameters is refused without storage
  // Bus-off: the joint latches can_bus_off (its reaction stops the link: nobody can command it);
  // a port the application restarts (hal::RecoverableCanPort) is asked once per bus-off episode
  // to recover, this long after it went bus-off, so the fault report reaches the host. 0: never
  // (the controller recovers on its own).
  uint16_t bus_off_recovery_ms = 100;
  // How long a requested recovery may take before it is requested again. A request restarts the
  // controller's 128 x 11 recessive-bit sequence, which takes 1.4 ms on an idle 1 Mbit/s bus and
  // up to ~20 ms on a saturated one (one 11-bit idle per frame, <= 160 bits a frame): 1 s never
  // cuts short a sequence that a working bus completes, down to 125 kbit/s. Only a bus that gives
  // no recessive idle at all (stuck dominant) or a request the controller did not take needs
  // the retry. 0: one request per episode, never repeated.
  uint16_t bus_off_recovery_timeout_ms = 1000;
};

// What the param_load_status parameter reports (ParamPersistence::load sets it at boot).
enum class ParamLoadStatus : uint8_t {
  loaded = 0,           // the stored parameters are in effect
  no_record = 1,        // nothing stored yet: defaults
  no_valid_record = 2,  // no usable record (corrupt, or written by a newer firmware): defaults
  bad_config = 3,       // the store's bank configuration is wrong: defaults
  rejected = 4,         // a record whose values this firmware refuses: defaults
  no_storage = 5,       // the board has no parameter storage
};

// heartbeat_period_ms <-> the heartbeat divider at a tick period (rounded to whole ticks).
constexpr uint32_t heartbeat_ticks_for_ms(uint32_t ms, uint32_t period_us) noexcept {
  return (ms * 1000u + period_us / 2) / period_us;
}

namespace endpoint_param_detail {

// How a field maps onto its 32-bit wire value. write() is false for a value that passed the
// spec's range check and still cannot be taken (a heartbeat period shorter than half a tick).
struct AsIs {  // the wire value is the field (node id, dividers)
  template <class T>
  static constexpr uint32_t read(const T& field, uint32_t) noexcept {
    return field;
  }
  template <class T>
  static constexpr bool write(T& field, uint32_t bits, uint32_t) noexcept {
    field = static_cast<T>(bits);  // the spec's range fits the field
    return true;
  }
};
struct AsFlag {
  static constexpr uint32_t read(const bool& field, uint32_t) noexcept { return field ? 1u : 0u; }
  static constexpr bool write(bool& field, uint32_t bits, uint32_t) noexcept {
    field = bits != 0;
    return true;
  }
};
struct AsHeartbeatMs {  // the divider in ticks as milliseconds at the tick period
  static constexpr uint32_t read(const uint16_t& divider, uint32_t period_us) noexcept {
    return divider * period_us / 1000u;
  }
  static constexpr bool write(uint16_t& divider, uint32_t ms, uint32_t period_us) noexcept {
    const uint32_t ticks = heartbeat_ticks_for_ms(ms, period_us);
    if (ms != 0 && ticks == 0) return false;
    divider = static_cast<uint16_t>(ticks > 0xFFFF ? 0xFFFF : ticks);
    return true;
  }
};

// Calls f(field, codec) for the CanEndpointConfig field bound to `id`; false if it is none.
template <class Config, class F>
constexpr bool with_endpoint_field(Config& c, uint16_t id, F&& f) noexcept {
  using protocol::ParamId;
  switch (static_cast<ParamId>(id)) {
    case ParamId::node_id:
      f(c.node, AsIs{});
      return true;
    case ParamId::can_fd:
      f(c.fd, AsFlag{});
      return true;
    case ParamId::telemetry_fast_divider:
      f(c.telemetry_fast_divider, AsIs{});
      return true;
    case ParamId::telemetry_slow_divider:
      f(c.telemetry_slow_divider, AsIs{});
      return true;
    case ParamId::heartbeat_period_ms:
      f(c.heartbeat_divider, AsHeartbeatMs{});
      return true;
    case ParamId::raw_stream:
      f(c.raw_stream, AsFlag{});
      return true;
    default:
      break;
  }
  return false;
}

}  // namespace endpoint_param_detail

// True if `id` is one of the endpoint's configuration parameters (all of them persist).
constexpr bool is_endpoint_parameter(uint16_t id) noexcept {
  CanEndpointConfig probe{};
  return endpoint_param_detail::with_endpoint_field(probe, id, [](auto&, auto) {});
}

// The wire value of an endpoint parameter at a tick period; false if `id` is not one.
constexpr bool read_endpoint_parameter(const CanEndpointConfig& c, uint32_t period_us, uint16_t id,
                                       uint32_t& bits) noexcept {
  return endpoint_param_detail::with_endpoint_field(
      c, id, [&](const auto& field, auto codec) { bits = codec.read(field, period_us); });
}

enum class EndpointWrite : uint8_t { not_endpoint, ok, refused };

// `c` with one endpoint parameter changed; unchanged unless ok. The write must already have
// passed protocol::check_param_write (id, access, type, range).
constexpr EndpointWrite write_endpoint_parameter(CanEndpointConfig& c, uint32_t period_us,
                                                 uint16_t id, uint32_t bits) noexcept {
  CanEndpointConfig next = c;
  bool taken = false;
  if (!endpoint_param_detail::with_endpoint_field(next, id, [&](auto& field, auto codec) {
        taken = codec.write(field, bits, period_us);
      })) {
    return EndpointWrite::not_endpoint;
  }
  if (!taken) return EndpointWrite::refused;
  c = next;
  return EndpointWrite::ok;
}

}  // namespace tjc::app
