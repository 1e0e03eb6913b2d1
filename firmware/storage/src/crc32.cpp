#include "storage/crc32.hpp"

#include <array>

namespace tjc::storage {

namespace {

constexpr std::array<uint32_t, 256> make_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xEDB8'8320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

constexpr std::array<uint32_t, 256> kTable = make_table();
static_assert(kTable[1] == 0x7707'3096u);

}  // namespace

uint32_t crc32_update(uint32_t state, std::span<const uint8_t> bytes) {
  for (const uint8_t b : bytes) state = kTable[(state ^ b) & 0xFFu] ^ (state >> 8);
  return state;
}

}  // namespace tjc::storage
