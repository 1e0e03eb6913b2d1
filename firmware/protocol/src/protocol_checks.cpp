// Compiles the generated codec with the project's warnings in every build, the MCU cross build
// included (nothing else in the firmware may use it yet), and pins facts about the spec that the
// rest of the firmware relies on. Header-only otherwise: this file defines no symbols anyone needs.
#include "protocol/protocol.hpp"

namespace tjc::protocol {
namespace {

// The identifier scheme.
static_assert(StateCommand::can_id(kBroadcastNode) == 0x000, "broadcast state command wins");
static_assert(TelemetryFast::can_id(5) == ((6u << 6) | 5u));
static_assert(function_of(TelemetryFast::can_id(63)) == TelemetryFast::kFunction);
static_assert(node_of(TelemetryFast::can_id(63)) == 63);

// Telemetry stays within a classic frame (that FD lengths are DLC steps: app/can_endpoint.hpp).
static_assert(TelemetryFast::kClassicLength <= 8 && TelemetrySlow::kClassicLength <= 8);

// The error reasons 1..3 are the DecodeStatus values (tools print either).
static_assert(static_cast<uint8_t>(ErrorReason::wrong_length) ==
              static_cast<uint8_t>(DecodeStatus::wrong_length));
static_assert(static_cast<uint8_t>(ErrorReason::out_of_range) ==
              static_cast<uint8_t>(DecodeStatus::out_of_range));
static_assert(static_cast<uint8_t>(ErrorReason::bad_enum) ==
              static_cast<uint8_t>(DecodeStatus::bad_enum));
static_assert(static_cast<uint8_t>(ErrorReason::unknown_id) ==
              static_cast<uint8_t>(DecodeStatus::unknown_id));

// A frame survives encode -> decode at compile time.
constexpr bool torque_round_trip() {
  TorqueSetpoint in;
  in.torque_nm = 1.5f;
  in.sequence = 7;
  uint8_t buf[8] = {};
  uint8_t n = 0;
  if (encode(in, buf, false, &n) != EncodeStatus::ok || n != 3) return false;
  TorqueSetpoint out;
  return decode(std::span<const uint8_t>(buf, n), &out) == DecodeStatus::ok && out == in;
}
static_assert(torque_round_trip());

// A visitor that takes nothing: every frame with a defined id is `ignored`.
struct NullVisitor {};
constexpr bool dispatch_compiles() {
  NullVisitor v;
  const uint8_t data[1] = {0};
  return decode_frame(0x000, data, v) == DecodeStatus::ignored &&
         decode_frame(0x7FF, data, v) == DecodeStatus::unknown_id;
}
static_assert(dispatch_compiles());

// Takes every message: makes decode_frame instantiate every decoder.
struct AnyMessage {
  uint8_t function = 0xFF;
  template <class Msg>
  void on(const Msg&, uint8_t) noexcept {
    function = Msg::kFunction;
  }
};

}  // namespace

uint32_t spec_hash() noexcept {
  return kSpecHash;
}

// Not part of the API: out-of-line users of every encoder, decoder and the dispatch table, so that
// each toolchain (the MCU's included) compiles the whole codec with the firmware's flags, not only
// what the application happens to use yet. Declared nowhere else; the linker drops them.
namespace compile_checks {

DecodeStatus decode_any(uint32_t id, std::span<const uint8_t> data, uint8_t* function) noexcept {
  AnyMessage v;
  const DecodeStatus s = decode_frame(id, data, v);
  *function = v.function;
  return s;
}

EncodeStatus encode_defaults(std::span<uint8_t> out, bool fd) noexcept {
  EncodeStatus worst = EncodeStatus::ok;
  for_each_message_type([&](auto type) {
    using Msg = typename decltype(type)::type;
    uint8_t n = 0;
    const EncodeStatus s = encode(Msg{}, out, fd, &n);
    if (s != EncodeStatus::ok) worst = s;
  });
  return worst;
}

}  // namespace compile_checks

}  // namespace tjc::protocol
