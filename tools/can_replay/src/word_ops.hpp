// Eight bytes at a time in one 64-bit word, for the candump parser
// (no SIMD intrinsics: plain integer operations). A word holds text in memory order, its first
// byte in the low bits, on either byte order.
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>

namespace tjc::can_log::word {

inline constexpr uint64_t kOnes = 0x0101'0101'0101'0101u;
inline constexpr uint64_t kHigh = 0x8080'8080'8080'8080u;
inline constexpr uint64_t kPow10[] = {1,      10,      100,      1000,      10000,
                                      100000, 1000000, 10000000, 100000000, 1000000000};

inline uint64_t load8(const char* p) {
  uint64_t w;
  std::memcpy(&w, p, 8);
  if constexpr (std::endian::native == std::endian::big) w = __builtin_bswap64(w);
  return w;
}

// 0x80 in each byte of w that is zero (exact: no carry crosses a byte).
inline uint64_t zero_bytes(uint64_t w) {
  return ~(((w & ~kHigh) + ~kHigh) | w | ~kHigh);
}

}  // namespace tjc::can_log::word
