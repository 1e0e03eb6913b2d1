// The parameter record: what one flash bank holds. Plain functions over bytes, so the format can
// be checked, fuzzed and written by host tools without a flash. All words are little-endian.
//
// Layout 1 (record_bytes(n) = 32 + 8 n bytes from the start of the bank):
//   offset  0  u32 magic          kMagic ("TJCP")                                   \ frozen for
//   offset  4  u16 layout_version (low half), u16 header_bytes (high half) = 32      | every
//   offset  8  u32 commit         kCommitMarker, programmed last of all              | layout
//   offset 12  u32 sequence       +1 per save, wraps (serial-number order)
//   offset 16  u16 schema_version (low), u16 entry_count (high)
//   offset 20  u32 payload_crc    CRC-32 of the entry_count * 8 payload bytes
//   offset 24  u32 reserved       written 0
//   offset 28  u32 header_crc     CRC-32 of bytes 0..27 (commit word as kCommitMarker) / frozen:
//                                 always the header's last word, over all words before it
//   offset 32  entries: u16 id, u16 reserved (0), u32 value; ids strictly ascending
//
// layout_version is the byte layout this code reads (newer: rejected, layout_too_new).
// schema_version is the application's parameter set (which ids exist and what their values
// mean): a record with an older schema is read and each entry passed through the migration hook;
// a newer one is rejected (schema_too_new). The magic, the version word, the commit word and the
// header CRC's position (the last header word, header_bytes from the version word) stay where they
// are in every future layout, so any firmware tells "a valid record of a newer layout" from
// "corrupt".
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace tjc::storage {

// One stored parameter: its id (the protocol's parameter id) and its 32 raw bits (read as the
// parameter's type says: the store does not interpret them).
struct ParamEntry {
  uint16_t id = 0;
  uint32_t value = 0;
  friend constexpr bool operator==(const ParamEntry&, const ParamEntry&) = default;
};

// An id never stored (it reads as erased flash).
inline constexpr uint16_t kInvalidParamId = 0xFFFF;

namespace record {
inline constexpr uint32_t kMagic = 0x5043'4A54u;  // bytes 'T' 'J' 'C' 'P'
inline constexpr uint32_t kCommitMarker = 0x5AA5'C33Cu;
inline constexpr uint16_t kLayoutVersion = 1;
inline constexpr uint32_t kHeaderBytes = 32;  // layout 1
inline constexpr uint32_t kEntryBytes = 8;
inline constexpr uint32_t kMinHeaderBytes = 16;  // magic, version, commit, crc: any layout
inline constexpr uint32_t kMaxHeaderBytes = 64;

inline constexpr uint32_t kMagicOffset = 0;
inline constexpr uint32_t kVersionOffset = 4;
inline constexpr uint32_t kCommitOffset = 8;
inline constexpr uint32_t kSequenceOffset = 12;
inline constexpr uint32_t kSchemaCountOffset = 16;
inline constexpr uint32_t kPayloadCrcOffset = 20;
inline constexpr uint32_t kReservedOffset = 24;
inline constexpr uint32_t kHeaderCrcOffset = 28;

constexpr uint32_t record_bytes(uint32_t entries) {
  return kHeaderBytes + entries * kEntryBytes;
}

constexpr uint32_t load_u32(std::span<const uint8_t> b, std::size_t offset) {
  return uint32_t{b[offset]} | (uint32_t{b[offset + 1]} << 8) | (uint32_t{b[offset + 2]} << 16) |
         (uint32_t{b[offset + 3]} << 24);
}
constexpr void store_u32(std::span<uint8_t> b, std::size_t offset, uint32_t v) {
  for (std::size_t i = 0; i < 4; ++i) b[offset + i] = static_cast<uint8_t>(v >> (8 * i));
}
}  // namespace record

// Why a bank holds no usable record.
enum class RecordError : uint8_t {
  ok,
  no_record,             // the header is erased: never written, or a save stopped before it
  bad_magic,             // not a parameter record (or its first word is damaged)
  not_committed,         // header present but the commit word is not: a save was interrupted
  bad_header,            // header size or layout field impossible (damaged, CRC aside)
  header_crc_mismatch,   // header damaged
  layout_too_new,        // a valid header of a layout newer than this firmware reads
  schema_too_new,        // a parameter schema newer than this firmware's
  bad_count,             // more entries than fit in the bank or than this firmware holds
  payload_crc_mismatch,  // entries damaged (or a save stopped while writing them)
  bad_entry_order,       // ids not strictly ascending, or the reserved id / field used
  read_error,            // the flash read failed
};

const char* to_string(RecordError e);

struct RecordHeader {
  uint16_t layout_version = 0;
  uint16_t header_bytes = 0;
  uint32_t sequence = 0;
  uint16_t schema_version = 0;
  uint16_t entry_count = 0;
  uint32_t payload_crc = 0;
};

// Reads and checks the header at the start of `bank` (the first bytes of a sector): no_record,
// bad_magic, not_committed, bad_header, header_crc_mismatch, layout_too_new, or ok with `out`
// filled. For layout_too_new the frozen fields of `out` (layout_version, header_bytes) are filled
// and `sequence` too (its position is not frozen, so only a hint).
RecordError parse_header(std::span<const uint8_t> bank, RecordHeader& out);

// The whole record: the header as above, then schema_version <= max_schema, entry_count <=
// max_entries and fitting in `bank`, the payload CRC and the entry order.
RecordError check_record(std::span<const uint8_t> bank, uint16_t max_schema, uint32_t max_entries,
                         RecordHeader& out);

// Entry i of a record check_record() accepted.
ParamEntry entry_at(std::span<const uint8_t> bank, uint32_t index);

enum class EncodeStatus : uint8_t {
  ok,
  too_many_entries,  // the record does not fit `out` (or more than 65535 entries)
  invalid_id,        // kInvalidParamId used
  duplicate_id,      // two entries with one id
};

const char* to_string(EncodeStatus s);

// Writes the complete record (entries sorted by id, commit word set) to out[0, *bytes). The store
// programs the same bytes in its own order (payload, header, commit word last).
EncodeStatus encode_record(std::span<const ParamEntry> entries, uint32_t sequence,
                           uint16_t schema_version, std::span<uint8_t> out, uint32_t& bytes);

// True when sequence a was written after b: serial-number order over the 2^32 wrap
// (a - b taken as signed is positive). Exactly half-way apart counts as not newer.
constexpr bool sequence_newer(uint32_t a, uint32_t b) {
  const uint32_t d = a - b;
  return d != 0 && d < 0x8000'0000u;
}

}  // namespace tjc::storage
