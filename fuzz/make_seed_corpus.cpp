// Writes the seed corpus of fuzz_protocol_decode: for every message and layout, a frame with
// every field at its default, at its maximum and at its minimum, encoded by the codec itself.
// File format: 2 bytes of CAN id (little-endian), then the payload.
//   fuzz_protocol_seed_corpus DIR     (the committed corpus is fuzz/corpus/protocol_decode)
#include <cstdio>
#include <string>

#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

template <class Msg>
Msg at_extreme(bool maximum) {
  Msg m{};
  for (std::size_t i = 0; i < Msg::kSignalCount; ++i) {
    const SignalInfo& s = kSignals[Msg::kFirstSignal + i];
    double v = maximum ? s.max : s.min;
    if (s.type == SignalType::scaled) {
      v = static_cast<double>(static_cast<float>(
          static_cast<double>(maximum ? s.raw_max : s.raw_min) * s.scale + s.offset));
    }
    if (s.type == SignalType::enumeration) {
      for (const EnumValueInfo& e : kEnumValues) {
        if (e.enum_name == s.enum_name && (maximum ? e.value > v : e.value < v)) v = e.value;
      }
    }
    set_signal(m, i, v);
  }
  return m;
}

template <class Msg>
bool write_frame(const std::string& dir, const std::string& name, const Msg& m, bool fd) {
  const uint8_t node = Msg::node_allowed(1) ? 1 : 0;
  uint8_t buf[2 + kMaxFdLength] = {};
  uint8_t n = 0;
  if (encode(m, std::span<uint8_t>(buf + 2, kMaxFdLength), fd, &n) != EncodeStatus::ok) {
    std::fprintf(stderr, "%s: encode failed\n", name.c_str());
    return false;
  }
  const uint32_t id = Msg::can_id(node);
  buf[0] = static_cast<uint8_t>(id & 0xFFu);
  buf[1] = static_cast<uint8_t>(id >> 8);
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(buf, 1, std::size_t{2} + n, f) == std::size_t{2} + n;
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  bool ok = true;
  int files = 0;
  for_each_message_type([&](auto type) {
    using Msg = typename decltype(type)::type;
    for (const bool fd : {false, true}) {
      if (fd && Msg::kFdLength == Msg::kClassicLength) continue;
      const std::string base = std::string(Msg::kName) + (fd ? "_fd" : "_classic");
      ok = write_frame(dir, base + "_default", Msg{}, fd) && ok;
      ok = write_frame(dir, base + "_max", at_extreme<Msg>(true), fd) && ok;
      ok = write_frame(dir, base + "_min", at_extreme<Msg>(false), fd) && ok;
      files += 3;
    }
  });
  std::printf("%d seed frames in %s\n", files, dir.c_str());
  return ok ? 0 : 1;
}
