// CRC-32 as in IEEE 802.3 / zlib (reflected polynomial 0xEDB88320, initial value and final xor
// 0xFFFFFFFF; check value crc32("123456789") = 0xCBF43926). Table driven four bits at a time
// (a 64-byte table). Not the STM32F4's CRC unit, which computes CRC-32/MPEG-2 (no reflection, no
// final xor): the software version gives the same result on every target and in every host tool.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace tjc::storage {

// Continues a CRC: crc32_update(crc32_update(kCrc32Init, a), b) == crc of a followed by b;
// crc32_final() applies the final xor.
inline constexpr uint32_t kCrc32Init = 0xFFFF'FFFFu;
uint32_t crc32_update(uint32_t state, std::span<const uint8_t> bytes);
constexpr uint32_t crc32_final(uint32_t state) {
  return state ^ 0xFFFF'FFFFu;
}

inline uint32_t crc32(std::span<const uint8_t> bytes) {
  return crc32_final(crc32_update(kCrc32Init, bytes));
}

}  // namespace tjc::storage
