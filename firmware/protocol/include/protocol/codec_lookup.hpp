// The lookups of the spec's codec over its generated tables (AllMessages, kMessages,
// kParameters): the end of protocol/joint_protocol.hpp, which includes this after the tables.
// Include joint_protocol.hpp (or protocol.hpp), not this.
#pragma once

#include <cstdint>
#include <span>

namespace tjc::protocol {

// Calls f(std::type_identity<Msg>{}) for every message type, in function-code order.
template <class F>
constexpr void for_each_message_type(F&& f) {
  for_each_in(AllMessages{}, f);
}

// The message with this function code, or nullptr.
constexpr const MessageInfo* find_message(uint8_t function) noexcept {
  return find_in<&MessageInfo::function>(kMessages, function);
}

// The parameter with this id, or nullptr.
constexpr const ParamInfo* find_parameter(uint16_t id) noexcept {
  return find_in<&ParamInfo::id>(kParameters, id);
}

// decode_frame_of (codec_support.hpp) over the spec's messages.
template <class Visitor>
constexpr DecodeStatus decode_frame(uint32_t id, std::span<const uint8_t> data,
                                    Visitor& visitor) noexcept {
  return decode_frame_of<AllMessages>(id, data, visitor);
}

}  // namespace tjc::protocol
