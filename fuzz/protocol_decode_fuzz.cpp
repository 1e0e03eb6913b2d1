// libFuzzer target: arbitrary (id, bytes) into decode_frame. Input: 2 bytes of identifier
// (little-endian, so ids above 0x7FF occur too), the rest is the payload, of any length.
// Whatever decode_frame accepts must be inside the spec: the node in the message's scope, the
// length one of its two, every signal within the kSignals min..max (enums among their values),
// FD-only fields untouched in classic frames, and encode(decode(x)) must decode to the same value.
// A violation traps, which libFuzzer reports as a crash.
#include <cstddef>
#include <cstdint>
#include <span>

#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

[[noreturn]] void violated() {
  __builtin_trap();
}

bool enum_has(std::string_view enum_name, double value) {
  for (const EnumValueInfo& e : kEnumValues) {
    if (e.enum_name == enum_name && static_cast<double>(e.value) == value) return true;
  }
  return false;
}

struct CheckingVisitor {
  std::size_t length = 0;
  int calls = 0;

  template <class Msg>
  void on(const Msg& m, uint8_t node) {
    ++calls;
    if (!Msg::node_allowed(node)) violated();
    if (length != Msg::kClassicLength && length != Msg::kFdLength) violated();
    const bool fd = length == Msg::kFdLength && Msg::kFdLength != Msg::kClassicLength;
    if constexpr (Msg::kFdLength != Msg::kClassicLength) {
      if (m.fd != fd) violated();
    }
    const Msg defaults{};
    for (std::size_t i = 0; i < Msg::kSignalCount; ++i) {
      const SignalInfo& s = kSignals[Msg::kFirstSignal + i];
      const double v = get_signal(m, i);
      if (s.fd_only && !fd) {
        if (v != get_signal(defaults, i)) violated();
        continue;
      }
      switch (s.type) {
        case SignalType::scaled:
        case SignalType::float32: {
          const auto f = static_cast<float>(v);
          if (!(f >= static_cast<float>(s.min) && f <= static_cast<float>(s.max))) violated();
          break;
        }
        case SignalType::enumeration:
          if (!enum_has(s.enum_name, v)) violated();
          break;
        case SignalType::integer:
        case SignalType::boolean:
          if (!(v >= s.min && v <= s.max) || v != static_cast<double>(static_cast<int64_t>(v))) {
            violated();
          }
          break;
      }
    }
    // What was accepted encodes, in the same layout, and decodes to the same message.
    uint8_t buf[kMaxFdLength] = {};
    uint8_t n = 0;
    if (encode(m, std::span<uint8_t>(buf), fd, &n) != EncodeStatus::ok || n != length) violated();
    Msg again{};
    if (decode(std::span<const uint8_t>(buf, n), &again) != DecodeStatus::ok) violated();
    if (!(again == m)) violated();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const uint32_t id = uint32_t{data[0]} | (uint32_t{data[1]} << 8);
  const std::span<const uint8_t> payload(data + 2, size - 2);
  CheckingVisitor visitor;
  visitor.length = payload.size();
  const DecodeStatus s = decode_frame(id, payload, visitor);
  if ((s == DecodeStatus::ok) != (visitor.calls == 1) || visitor.calls > 1) violated();
  if (s == DecodeStatus::ignored) violated();  // the visitor takes every message
  if (s != DecodeStatus::unknown_id) {
    const MessageInfo* m = find_message(function_of(id));
    if (id > kMaxStandardId || m == nullptr || !node_in_scope(m->nodes, node_of(id))) violated();
    const bool length_ok = payload.size() == m->classic_length || payload.size() == m->fd_length;
    if ((s == DecodeStatus::wrong_length) == length_ok) violated();
  }
  return 0;
}
