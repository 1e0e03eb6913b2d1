// What the generated codec (protocol/joint_protocol.hpp) is built from: status codes, the
// identifier scheme, FD payload lengths, exact and portable bit packing, the types of the
// generated tables and the frame dispatch over any list of messages. Only what the spec decides
// is generated; everything here is the same for every spec. Header-only, no heap, no exceptions;
// everything is constexpr so tests can check it at compile time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <type_traits>

namespace tjc::protocol {

enum class EncodeStatus : uint8_t {
  ok = 0,
  out_of_range = 1,      // a field outside its min..max, NaN, or an enum outside its values
  buffer_too_small = 2,  // out is shorter than the frame
  bad_node = 3,          // encode_frame: node not allowed for this message
};

// The numeric values of wrong_length .. unknown_id are those of the spec's error_reason enum.
enum class DecodeStatus : uint8_t {
  ok = 0,
  wrong_length = 1,  // neither the classic nor the FD length of the message
  out_of_range = 2,  // a raw value outside the signal's min..max (NaN for float32)
  bad_enum = 3,      // an enum signal outside its values
  unknown_id = 4,    // decode_frame: no message with this function code, or node not allowed
  ignored = 5,       // decode_frame: the visitor has no on() for this message; not decoded
};

enum class Direction : uint8_t { host_to_joint = 0, joint_to_host = 1 };

// Which node numbers a message may carry in its identifier.
enum class NodeScope : uint8_t {
  unicast = 0,    // 1..63
  broadcast = 1,  // 0 only
  any = 2,        // 0..63
};

constexpr std::string_view to_string(EncodeStatus s) noexcept {
  switch (s) {
    case EncodeStatus::ok:
      return "ok";
    case EncodeStatus::out_of_range:
      return "out_of_range";
    case EncodeStatus::buffer_too_small:
      return "buffer_too_small";
    case EncodeStatus::bad_node:
      return "bad_node";
  }
  return "?";
}

constexpr std::string_view to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::ok:
      return "ok";
    case DecodeStatus::wrong_length:
      return "wrong_length";
    case DecodeStatus::out_of_range:
      return "out_of_range";
    case DecodeStatus::bad_enum:
      return "bad_enum";
    case DecodeStatus::unknown_id:
      return "unknown_id";
    case DecodeStatus::ignored:
      return "ignored";
  }
  return "?";
}

// 11-bit identifiers: id = (function << 6) | node.
inline constexpr unsigned kNodeBits = 6;
inline constexpr uint8_t kBroadcastNode = 0;
inline constexpr uint8_t kMaxNode = 63;
inline constexpr unsigned kFunctionCount = 32;
inline constexpr uint32_t kMaxStandardId = 0x7FF;
inline constexpr std::size_t kMaxFdLength = 64;

constexpr uint32_t make_can_id(uint8_t function, uint8_t node) noexcept {
  return ((uint32_t{function} & 0x1Fu) << kNodeBits) | (uint32_t{node} & 0x3Fu);
}
constexpr uint8_t function_of(uint32_t id) noexcept {
  return static_cast<uint8_t>((id >> kNodeBits) & 0x1Fu);
}
constexpr uint8_t node_of(uint32_t id) noexcept {
  return static_cast<uint8_t>(id & 0x3Fu);
}

constexpr bool node_in_scope(NodeScope scope, uint8_t node) noexcept {
  switch (scope) {
    case NodeScope::unicast:
      return node >= 1 && node <= kMaxNode;
    case NodeScope::broadcast:
      return node == kBroadcastNode;
    case NodeScope::any:
      return node <= kMaxNode;
  }
  return false;
}

// A frame as a CAN driver sees it (encode_frame fills one); the same fields as hal::CanFrame,
// which the protocol does not include (it depends on nothing). Standard identifiers only:
// receivers pass extended (29-bit) and remote frames to neither decode_frame nor decode.
struct Frame {
  uint32_t id = 0;
  uint8_t length = 0;
  bool fd = false;
  std::array<uint8_t, kMaxFdLength> data{};
};

namespace detail {

constexpr uint64_t mask(unsigned length) noexcept {
  return length >= 64 ? ~uint64_t{0} : (uint64_t{1} << length) - 1u;
}

// Little-endian (Intel) bit fields: bit k of the frame is bit (k % 8) of byte (k / 8); the field's
// least significant bit is at `start`. The caller guarantees start + length <= 8 * size and
// 1 <= length <= 64 (the generator checks every signal).
constexpr void put_bits(std::span<uint8_t> out, unsigned start, unsigned length,
                        uint64_t value) noexcept {
  value &= mask(length);
  unsigned done = 0;
  while (done < length) {
    const unsigned bit = start + done;
    const unsigned shift = bit % 8u;
    const unsigned take = (8u - shift) < (length - done) ? (8u - shift) : (length - done);
    const auto field = static_cast<unsigned>(((1u << take) - 1u) << shift);
    const auto chunk = static_cast<unsigned>((value >> done) & ((1u << take) - 1u));
    uint8_t& byte = out[bit / 8u];
    byte = static_cast<uint8_t>((byte & ~field) | (chunk << shift));
    done += take;
  }
}

constexpr uint64_t get_bits(std::span<const uint8_t> in, unsigned start, unsigned length) noexcept {
  uint64_t value = 0;
  unsigned done = 0;
  while (done < length) {
    const unsigned bit = start + done;
    const unsigned shift = bit % 8u;
    const unsigned take = (8u - shift) < (length - done) ? (8u - shift) : (length - done);
    const uint64_t chunk = (uint64_t{in[bit / 8u]} >> shift) & ((uint64_t{1} << take) - 1u);
    value |= chunk << done;
    done += take;
  }
  return value;
}

// Two's complement in `length` bits <-> int64, on unsigned arithmetic only.
constexpr int64_t sign_extend(uint64_t bits, unsigned length) noexcept {
  const uint64_t sign = uint64_t{1} << (length - 1u);
  return static_cast<int64_t>(((bits & mask(length)) ^ sign) - sign);
}
constexpr uint64_t to_field(int64_t raw, unsigned length) noexcept {
  return static_cast<uint64_t>(raw) & mask(length);
}

constexpr int64_t get_signed(std::span<const uint8_t> in, unsigned start,
                             unsigned length) noexcept {
  return sign_extend(get_bits(in, start, length), length);
}

constexpr void clear(std::span<uint8_t> out) noexcept {
  for (uint8_t& b : out) b = 0;
}

// False for NaN: every comparison with NaN is false.
constexpr bool in_range(float v, float lo, float hi) noexcept {
  return v >= lo && v <= hi;
}

// Physical -> raw for a value already checked against min..max: round half away from zero. The
// clamp only guards the rounding of the last half LSB; out-of-range values never get here.
constexpr int64_t scaled_to_raw(float v, double scale, double offset, int64_t raw_min,
                                int64_t raw_max) noexcept {
  const double x = (static_cast<double>(v) - offset) / scale;
  // Truncate, then compare the exact remainder with one half (x + 0.5 would round up
  // 0.49999999999999994; |x| < 2^40 here, so x - trunc(x) is exact).
  const double magnitude = x < 0.0 ? -x : x;
  auto whole = static_cast<int64_t>(magnitude);
  if (magnitude - static_cast<double>(whole) >= 0.5) ++whole;
  int64_t raw = x < 0.0 ? -whole : whole;
  if (raw < raw_min) raw = raw_min;
  if (raw > raw_max) raw = raw_max;
  return raw;
}

// Raw -> physical in double, rounded once to float.
constexpr float raw_to_scaled(int64_t raw, double scale, double offset) noexcept {
  return static_cast<float>(static_cast<double>(raw) * scale + offset);
}

// double -> integer field for set_signal(): saturating, NaN -> 0, never UB.
template <class T>
constexpr T saturate_cast(double v, double lo, double hi) noexcept {
  if (!(v == v)) return T{};
  if (v < lo) v = lo;
  if (v > hi) v = hi;
  return static_cast<T>(v);
}

}  // namespace detail

// ---- Types of the generated tables ----------------------------------------------------------

template <class... Ms>
struct MessageList {
  static constexpr std::size_t size = sizeof...(Ms);
};

// Calls f(std::type_identity<Msg>{}) for every message type of the list, in its order.
template <class... Ms, class F>
constexpr void for_each_in(MessageList<Ms...>, F&& f) {
  (f(std::type_identity<Ms>{}), ...);
}

struct MessageInfo {
  std::string_view name;
  uint8_t function;
  Direction direction;
  NodeScope nodes;
  uint8_t classic_length;
  uint8_t fd_length;
  uint16_t rate_hz;
  uint16_t first_signal;
  uint16_t signal_count;
};

enum class SignalType : uint8_t { scaled, integer, enumeration, boolean, float32 };

// Every signal as the DBC describes it: the test suite compares this table with the DBC.
struct SignalInfo {
  std::string_view message;
  std::string_view name;
  uint8_t function;
  uint16_t start;  // LSB position, little-endian (Intel)
  uint8_t length;
  bool little_endian;
  bool is_signed;
  SignalType type;
  bool fd_only;  // only in the FD layout
  double scale;
  double offset;
  double min;  // physical
  double max;
  int64_t raw_min;  // the raw values min..max map to (float32: unused, 0)
  int64_t raw_max;
  std::string_view unit;
  std::string_view enum_name;  // enumeration signals
};

struct EnumValueInfo {
  std::string_view enum_name;
  std::string_view name;
  uint8_t value;
};

struct BusLoadTargets {
  uint32_t classic_bitrate;
  double classic_target_percent;  // per joint
  uint32_t fd_arbitration_bitrate;
  uint32_t fd_data_bitrate;
  uint8_t fd_joints;
  double fd_target_percent;
  uint16_t rate_hz;
  uint8_t command_function;
  uint8_t telemetry_function;
};

// ---- Frame dispatch -------------------------------------------------------------------------

namespace detail {

// decode() and encode() are found by argument-dependent lookup: the generated overloads.
template <class Msg, class Visitor>
constexpr DecodeStatus decode_and_visit(std::span<const uint8_t> data, uint8_t node,
                                        Visitor& visitor) noexcept {
  if constexpr (requires(Visitor & v, const Msg& m, uint8_t n) { v.on(m, n); }) {
    Msg m{};
    const DecodeStatus s = decode(data, &m);
    if (s == DecodeStatus::ok) visitor.on(static_cast<const Msg&>(m), node);
    return s;
  } else {
    static_cast<void>(data);
    static_cast<void>(node);
    static_cast<void>(visitor);
    return DecodeStatus::ignored;
  }
}

template <class Visitor>
struct DispatchEntry {
  NodeScope nodes;
  DecodeStatus (*decode)(std::span<const uint8_t>, uint8_t, Visitor&) noexcept;
};

// Indexed by function code; nullptr where the list has no message.
template <class Visitor, class... Ms>
constexpr std::array<DispatchEntry<Visitor>, kFunctionCount> make_dispatch(MessageList<Ms...>) {
  std::array<DispatchEntry<Visitor>, kFunctionCount> table{};
  for (DispatchEntry<Visitor>& e : table) e = {NodeScope::unicast, nullptr};
  ((table[Ms::kFunction] = {Ms::kNodes, &decode_and_visit<Ms, Visitor>}), ...);
  return table;
}

template <class Visitor, class List>
inline constexpr std::array<DispatchEntry<Visitor>, kFunctionCount> kDispatch =
    make_dispatch<Visitor>(List{});

}  // namespace detail

// Decodes a received standard (11-bit) frame of one of List's messages and calls
// visitor.on(const Msg&, uint8_t node) for it. Returns unknown_id for an id above 0x7FF, a
// function code no message of the list has or a node the message does not allow; ignored
// (without decoding) when the visitor has no on() for the message; otherwise what decode()
// returned. The visitor is called only for ok. (joint_protocol.hpp's decode_frame: the spec's
// messages.)
template <class List, class Visitor>
constexpr DecodeStatus decode_frame_of(uint32_t id, std::span<const uint8_t> data,
                                       Visitor& visitor) noexcept {
  if (id > kMaxStandardId) return DecodeStatus::unknown_id;
  const detail::DispatchEntry<Visitor>& e = detail::kDispatch<Visitor, List>[function_of(id)];
  const uint8_t node = node_of(id);
  if (e.decode == nullptr || !node_in_scope(e.nodes, node)) return DecodeStatus::unknown_id;
  return e.decode(data, node, visitor);
}

// Encodes m into a frame for node (checked against the message's node scope).
template <class Msg>
constexpr EncodeStatus encode_frame(const Msg& m, uint8_t node, bool fd, Frame& frame) noexcept {
  if (!Msg::node_allowed(node)) return EncodeStatus::bad_node;
  uint8_t length = 0;
  const EncodeStatus s = encode(m, std::span<uint8_t>(frame.data), fd, &length);
  if (s != EncodeStatus::ok) return s;
  frame.id = Msg::can_id(node);
  frame.length = length;
  frame.fd = fd;
  return EncodeStatus::ok;
}

// The entry of a generated table (kMessages, kParameters) whose `key` member equals k, or nullptr.
template <auto Key, class Table, class K>
constexpr const typename Table::value_type* find_in(const Table& table, K k) noexcept {
  for (const auto& entry : table) {
    if (entry.*Key == k) return &entry;
  }
  return nullptr;
}

}  // namespace tjc::protocol
