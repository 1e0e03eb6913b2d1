// The protocol as a joint or a host uses it: the generated codec plus the rules around it that
// the spec states in words - typed, range-checked parameter values, which rejected frames get an
// error_report, and counting what was rejected.
#pragma once

#include <bit>
#include <cstdint>

#include "protocol/joint_protocol.hpp"

namespace tjc::protocol {

// kSpecHash as the tjc_protocol library was compiled (src/protocol_checks.cpp).
uint32_t spec_hash() noexcept;

// ---- Parameter values: 32 bits on the wire, read as the parameter's type ----------------------

constexpr uint32_t param_bits(float v) noexcept {
  return std::bit_cast<uint32_t>(v);
}
constexpr uint32_t param_bits(int32_t v) noexcept {
  return static_cast<uint32_t>(v);
}
constexpr uint32_t param_bits(uint32_t v) noexcept {
  return v;
}
constexpr uint32_t param_bits(bool v) noexcept {
  return v ? 1u : 0u;
}
constexpr float param_float(uint32_t bits) noexcept {
  return std::bit_cast<float>(bits);
}
constexpr int32_t param_int(uint32_t bits) noexcept {
  return static_cast<int32_t>(bits);
}

// The value as a double (for range checks and tools); NaN for a float32 NaN.
constexpr double param_value(ParamType type, uint32_t bits) noexcept {
  switch (type) {
    case ParamType::int32:
      return static_cast<double>(param_int(bits));
    case ParamType::float32:
      return static_cast<double>(param_float(bits));
    case ParamType::boolean:
    case ParamType::uint8:
    case ParamType::uint16:
    case ParamType::uint32:
      break;
  }
  return static_cast<double>(bits);
}

// Is `bits` a valid value of `info` (its type's width, the parameter's min..max, not NaN)?
constexpr bool param_value_in_range(const ParamInfo& info, uint32_t bits) noexcept {
  switch (info.type) {
    case ParamType::boolean:
      if (bits > 1u) return false;
      break;
    case ParamType::uint8:
      if (bits > 0xFFu) return false;
      break;
    case ParamType::uint16:
      if (bits > 0xFFFFu) return false;
      break;
    case ParamType::float32: {
      // Compared in float, as the codec compares scaled signals: the float nearest min passes.
      const float v = param_float(bits);
      return v >= static_cast<float>(info.min) && v <= static_cast<float>(info.max);
    }
    case ParamType::uint32:
    case ParamType::int32:
      break;
  }
  const double v = param_value(info.type, bits);
  return v >= info.min && v <= info.max;
}

// What a joint answers to a param_write before it asks its application (which may still refuse
// or fail to store): unknown id, read-only, wrong type, out of range - or ok.
constexpr ParamStatus check_param_write(const ParamWrite& w) noexcept {
  const ParamInfo* info = find_parameter(w.param_id);
  if (info == nullptr) return ParamStatus::unknown_param;
  if (!info->writable) return ParamStatus::read_only;
  if (w.type != info->type) return ParamStatus::type_mismatch;
  if (!param_value_in_range(*info, w.value)) return ParamStatus::out_of_range;
  return ParamStatus::ok;
}

// ---- Rejected frames ----------------------------------------------------------------------------

constexpr ErrorReason to_error_reason(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::wrong_length:
      return ErrorReason::wrong_length;
    case DecodeStatus::out_of_range:
      return ErrorReason::out_of_range;
    case DecodeStatus::bad_enum:
      return ErrorReason::bad_enum;
    case DecodeStatus::unknown_id:
    case DecodeStatus::ok:
    case DecodeStatus::ignored:
      break;
  }
  return ErrorReason::unknown_id;
}

// The spec's error_answer rule: a joint answers a rejected frame with an error_report only if
// it was addressed to it (node == own_node, not broadcast) and came from the host - a defined
// host->joint message, or a function code the spec does not define.
constexpr bool should_answer_error(uint32_t id, uint8_t own_node) noexcept {
  if (id > kMaxStandardId || own_node == kBroadcastNode || node_of(id) != own_node) return false;
  const MessageInfo* m = find_message(function_of(id));
  return m == nullptr || m->direction == Direction::host_to_joint;
}

constexpr ErrorReport make_error_report(uint32_t id, ErrorReason reason, std::size_t length,
                                        uint16_t rejected_count) noexcept {
  ErrorReport r;
  r.rejected_id = static_cast<uint16_t>(id & kMaxStandardId);
  r.reason = reason;
  r.received_length = static_cast<uint8_t>(length > kMaxFdLength ? kMaxFdLength : length);
  r.rejected_count = rejected_count;
  return r;
}

// Counts of received frames by outcome (a joint keeps one; heartbeat and the rx_* parameters
// report them).
struct RxCounters {
  uint32_t accepted = 0;
  uint32_t ignored = 0;  // valid id, not for this receiver
  uint32_t wrong_length = 0;
  uint32_t out_of_range = 0;
  uint32_t bad_enum = 0;
  uint32_t unknown_id = 0;

  constexpr void count(DecodeStatus s) noexcept {
    switch (s) {
      case DecodeStatus::ok:
        ++accepted;
        return;
      case DecodeStatus::ignored:
        ++ignored;
        return;
      case DecodeStatus::wrong_length:
        ++wrong_length;
        return;
      case DecodeStatus::out_of_range:
        ++out_of_range;
        return;
      case DecodeStatus::bad_enum:
        ++bad_enum;
        return;
      case DecodeStatus::unknown_id:
        ++unknown_id;
        return;
    }
  }
  constexpr uint32_t rejected() const noexcept {
    return wrong_length + out_of_range + bad_enum + unknown_id;
  }
};

}  // namespace tjc::protocol
