// Helpers for the protocol tests: the signal table of one message, raw <-> physical from the
// table, and a bit reader/writer written independently of the codec's (bit by bit).
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "protocol/protocol.hpp"

namespace tjc::protocol::test {

template <class Msg>
std::span<const SignalInfo> signals_of() {
  return std::span<const SignalInfo>(kSignals).subspan(Msg::kFirstSignal, Msg::kSignalCount);
}

inline uint64_t read_bits(std::span<const uint8_t> d, unsigned start, unsigned length) {
  uint64_t v = 0;
  for (unsigned i = 0; i < length; ++i) {
    const unsigned b = start + i;
    if ((d[b / 8] >> (b % 8)) & 1u) v |= uint64_t{1} << i;
  }
  return v;
}

inline void write_bits(std::span<uint8_t> d, unsigned start, unsigned length, uint64_t v) {
  for (unsigned i = 0; i < length; ++i) {
    const unsigned b = start + i;
    const auto bit = static_cast<uint8_t>(1u << (b % 8));
    if ((v >> i) & 1u) {
      d[b / 8] = static_cast<uint8_t>(d[b / 8] | bit);
    } else {
      d[b / 8] = static_cast<uint8_t>(d[b / 8] & ~bit);
    }
  }
}

inline int64_t field_min(const SignalInfo& s) {
  return s.is_signed ? -(int64_t{1} << (s.length - 1)) : 0;
}
inline int64_t field_max(const SignalInfo& s) {
  return s.is_signed ? (int64_t{1} << (s.length - 1)) - 1 : (int64_t{1} << s.length) - 1;
}
inline uint64_t as_field(int64_t raw, unsigned length) {
  return static_cast<uint64_t>(raw) & (length >= 64 ? ~uint64_t{0} : (uint64_t{1} << length) - 1);
}

// The physical value the decoder must produce for a raw value (float for scaled signals).
inline double physical(const SignalInfo& s, int64_t raw) {
  if (s.type == SignalType::scaled) {
    return static_cast<double>(static_cast<float>(static_cast<double>(raw) * s.scale + s.offset));
  }
  return static_cast<double>(raw);
}

inline bool in_layout(const SignalInfo& s, bool fd) {
  return fd || !s.fd_only;
}

// The enum values of an enumeration signal.
inline std::vector<int64_t> enum_values(const SignalInfo& s) {
  std::vector<int64_t> v;
  for (const EnumValueInfo& e : kEnumValues) {
    if (e.enum_name == s.enum_name) v.push_back(e.value);
  }
  return v;
}

// Raw values of a non-float signal to round-trip: the edges (min, min + 1, 0, max - 1, max) and
// a few inside (+-7, a third of each end, 12345), those within range.
inline std::vector<int64_t> sample_raws(const SignalInfo& s) {
  if (s.type == SignalType::enumeration) return enum_values(s);
  std::vector<int64_t> v;
  for (const int64_t r : {s.raw_min, s.raw_min + 1, int64_t{0}, s.raw_max - 1, s.raw_max,
                          int64_t{7}, int64_t{-7}, s.raw_min / 3, s.raw_max / 3, int64_t{12345}}) {
    if (r >= s.raw_min && r <= s.raw_max) {
      bool seen = false;
      for (const int64_t x : v) seen = seen || x == r;
      if (!seen) v.push_back(r);
    }
  }
  return v;
}

// Edge values of a float32 signal: min, just inside min, 0, just inside max, max, and 1.5.
inline std::vector<float> float_edges(const SignalInfo& s) {
  const auto lo = static_cast<float>(s.min);
  const auto hi = static_cast<float>(s.max);
  return {lo, std::nextafter(lo, hi), 0.0f, std::nextafter(hi, lo), hi, 1.5f};
}

// Bits of the layout no signal uses: they must be sent as 0.
template <class Msg>
std::vector<unsigned> reserved_bits(bool fd) {
  const unsigned n = 8u * (fd ? Msg::kFdLength : Msg::kClassicLength);
  std::vector<bool> used(n, false);
  for (const SignalInfo& s : signals_of<Msg>()) {
    if (!in_layout(s, fd)) continue;
    for (unsigned b = s.start; b < s.start + s.length; ++b) used[b] = true;
  }
  std::vector<unsigned> r;
  for (unsigned b = 0; b < n; ++b) {
    if (!used[b]) r.push_back(b);
  }
  return r;
}

template <class Msg>
constexpr bool has_fd_layout() {
  return Msg::kFdLength != Msg::kClassicLength;
}

// What decode must give for m encoded in a layout: FD-only fields at their defaults in classic,
// and the fd flag set from the layout.
template <class Msg>
Msg as_decoded(Msg m, bool fd) {
  const Msg defaults{};
  const auto sigs = signals_of<Msg>();
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    if (!in_layout(sigs[i], fd)) set_signal(m, i, get_signal(defaults, i));
  }
  if constexpr (has_fd_layout<Msg>()) m.fd = fd;
  return m;
}

template <class Msg>
std::string layout_name(bool fd) {
  return std::string(Msg::kName) + (fd ? " (FD)" : " (classic)");
}

}  // namespace tjc::protocol::test
