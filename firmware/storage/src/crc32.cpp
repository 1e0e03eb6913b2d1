#include "storage/crc32.hpp"

#include <array>

namespace tjc::storage {

namespace {

// Four bits per lookup: a 64-byte table instead of 1 KiB (the MCU image's flash is the scarce
// resource; a parameter record is a few hundred bytes, checked at boot and after a store).
constexpr std::array<uint32_t, 16> make_table() {
  std::array<uint32_t, 16> t{};
  for (uint32_t i = 0; i < 16; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 4; ++k) c = (c & 1u) != 0 ? 0xEDB8'8320u ^ (c >> 1) : c >> 1;
    t[i] = c;
  }
  return t;
}

constexpr std::array<uint32_t, 16> kTable = make_table();
static_assert(kTable[1] == 0x1DB7'1064u);

}  // namespace

uint32_t crc32_update(uint32_t state, std::span<const uint8_t> bytes) {
  for (const uint8_t b : bytes) {
    state ^= b;
    state = kTable[state & 0xFu] ^ (state >> 4);
    state = kTable[state & 0xFu] ^ (state >> 4);
  }
  return state;
}

}  // namespace tjc::storage
