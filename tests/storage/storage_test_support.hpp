// Shared by the storage tests: an independent writer of the record format (its own bitwise CRC,
// the layout spelled out byte by byte, so it also pins the format down), the parameter set of the
// protocol spec with generated values, and helpers.
#pragma once

#include <algorithm>
#include <cstdint>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "protocol/protocol.hpp"
#include "sim_hal/sim_flash.hpp"
#include "storage/param_record.hpp"
#include "storage/param_store.hpp"

namespace tjc::storage {

inline void PrintTo(const ParamEntry& e, std::ostream* os) {
  *os << "{" << e.id << ", 0x" << std::hex << e.value << std::dec << "}";
}

}  // namespace tjc::storage

namespace tjc::storage::test {

// Bitwise CRC-32 (IEEE), written independently of the library's table.
inline uint32_t reference_crc32(std::span<const uint8_t> bytes) {
  uint32_t crc = 0xFFFF'FFFFu;
  for (const uint8_t b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB8'8320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

inline void put32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

struct WriterOptions {
  uint32_t magic = 0x5043'4A54u;  // "TJCP"
  uint16_t layout = 1;
  uint16_t header_bytes = 32;
  uint32_t commit = 0x5AA5'C33Cu;
  int32_t count_override = -1;  // >= 0: entry_count written instead of the real one
  bool fix_crcs = true;         // false: both CRC words 0
};

// A record in layout 1 exactly as the format comment says, entries in the order given (so tests
// can write unsorted ones). For layout > 1 the header is padded to header_bytes with zeros and the
// header CRC is its last word.
inline std::vector<uint8_t> write_record(const std::vector<ParamEntry>& entries, uint32_t sequence,
                                         uint16_t schema, const WriterOptions& o = {}) {
  std::vector<uint8_t> payload;
  for (const ParamEntry& e : entries) {
    put32(payload, e.id);
    put32(payload, e.value);
  }
  const uint32_t count = o.count_override >= 0 ? static_cast<uint32_t>(o.count_override)
                                               : static_cast<uint32_t>(entries.size());
  std::vector<uint8_t> out;
  put32(out, o.magic);
  put32(out, o.layout | (uint32_t{o.header_bytes} << 16));
  put32(out, o.commit);
  put32(out, sequence);
  put32(out, schema | (count << 16));
  put32(out, o.fix_crcs ? reference_crc32(payload) : 0);
  while (out.size() + 4 < o.header_bytes) put32(out, 0);
  // The CRC covers the header as it reads once committed (commit word = the marker).
  std::vector<uint8_t> for_crc = out;
  for (int i = 0; i < 4; ++i) for_crc[8 + i] = static_cast<uint8_t>(0x5AA5'C33Cu >> (8 * i));
  put32(out, o.fix_crcs ? reference_crc32(for_crc) : 0);
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

// The test flash: sector 0 stands for code (must never change), banks in sectors 1 and 2, 16 KiB
// each as sectors 1 and 2 of the STM32F405.
inline sim::SimFlash make_flash() {
  return sim::SimFlash({16384, 16384, 16384});
}
inline constexpr uint32_t kBankA = 1;
inline constexpr uint32_t kBankB = 2;
inline constexpr uint16_t kSchema = 2;
inline ParamStoreConfig config(MigrateFn migrate = nullptr) {
  return {kBankA, kBankB, kSchema, migrate};
}
using Store = ParamStore<sim::SimFlash>;

inline void place(sim::SimFlash& flash, uint32_t sector, const std::vector<uint8_t>& image) {
  const std::span<uint8_t> raw = flash.raw(sector);
  std::fill(raw.begin(), raw.end(), uint8_t{0xFF});
  std::copy(image.begin(), image.end(), raw.begin());
}

// A value per (parameter, generation); generation 0 is the firmware default.
inline uint32_t value_for(uint16_t id, uint32_t generation) {
  uint32_t x = (uint32_t{id} << 16) ^ (generation * 0x9E37'79B9u) ^ 0x1234'5678u;
  x ^= x >> 15;
  x *= 0x2C1B'3C6Du;
  x ^= x >> 12;
  return x;
}

// The firmware's parameters: every parameter of the protocol spec, at its default.
inline std::vector<ParamEntry> defaults() {
  std::vector<ParamEntry> p;
  for (const protocol::ParamInfo& info : protocol::kParameters) {
    p.push_back({info.id, value_for(info.id, 0)});
  }
  return p;
}

// `set` applied over `base` (ids base lacks are ignored): what a load of `set` must produce.
inline std::vector<ParamEntry> overlay(std::vector<ParamEntry> base,
                                       const std::vector<ParamEntry>& set) {
  for (ParamEntry& p : base) {
    for (const ParamEntry& s : set) {
      if (s.id == p.id) p.value = s.value;
    }
  }
  return base;
}

}  // namespace tjc::storage::test
