#include "storage/param_record.hpp"

#include "storage/crc32.hpp"

namespace tjc::storage {

using record::load_u32;
using record::store_u32;

const char* to_string(RecordError e) {
  switch (e) {
    case RecordError::ok:
      return "ok";
    case RecordError::no_record:
      return "no_record (bank erased)";
    case RecordError::bad_magic:
      return "bad_magic (not a parameter record)";
    case RecordError::not_committed:
      return "not_committed (save interrupted)";
    case RecordError::bad_header:
      return "bad_header";
    case RecordError::header_crc_mismatch:
      return "header_crc_mismatch";
    case RecordError::layout_too_new:
      return "layout_too_new (written by a newer firmware)";
    case RecordError::schema_too_new:
      return "schema_too_new (parameters of a newer firmware)";
    case RecordError::bad_count:
      return "bad_count";
    case RecordError::payload_crc_mismatch:
      return "payload_crc_mismatch";
    case RecordError::bad_entry_order:
      return "bad_entry_order";
    case RecordError::read_error:
      return "read_error";
  }
  return "unknown";
}

const char* to_string(EncodeStatus s) {
  switch (s) {
    case EncodeStatus::ok:
      return "ok";
    case EncodeStatus::too_many_entries:
      return "too_many_entries";
    case EncodeStatus::invalid_id:
      return "invalid_id";
    case EncodeStatus::duplicate_id:
      return "duplicate_id";
  }
  return "unknown";
}

RecordError parse_header(std::span<const uint8_t> bank, RecordHeader& out) {
  out = RecordHeader{};
  if (bank.size() < record::kMinHeaderBytes) return RecordError::bad_header;
  const std::size_t probe = bank.size() < record::kHeaderBytes ? bank.size() : record::kHeaderBytes;
  bool erased = true;
  for (std::size_t i = 0; i < probe; ++i) erased = erased && bank[i] == 0xFF;
  if (erased) return RecordError::no_record;
  if (load_u32(bank, record::kMagicOffset) != record::kMagic) return RecordError::bad_magic;
  if (load_u32(bank, record::kCommitOffset) != record::kCommitMarker) {
    return RecordError::not_committed;
  }
  const uint32_t version_word = load_u32(bank, record::kVersionOffset);
  const auto layout = static_cast<uint16_t>(version_word & 0xFFFFu);
  const auto header_bytes = static_cast<uint16_t>(version_word >> 16);
  if (header_bytes < record::kMinHeaderBytes || header_bytes > record::kMaxHeaderBytes ||
      header_bytes % 4 != 0 || header_bytes > bank.size() || layout == 0) {
    return RecordError::bad_header;
  }
  const uint32_t crc_offset = header_bytes - 4u;
  if (crc32(bank.first(crc_offset)) != load_u32(bank, crc_offset)) {
    return RecordError::header_crc_mismatch;
  }
  out.layout_version = layout;
  out.header_bytes = header_bytes;
  if (layout > record::kLayoutVersion) {
    if (header_bytes > record::kSequenceOffset + 4) {
      out.sequence = load_u32(bank, record::kSequenceOffset);
    }
    return RecordError::layout_too_new;
  }
  if (header_bytes != record::kHeaderBytes) return RecordError::bad_header;
  out.sequence = load_u32(bank, record::kSequenceOffset);
  const uint32_t schema_count = load_u32(bank, record::kSchemaCountOffset);
  out.schema_version = static_cast<uint16_t>(schema_count & 0xFFFFu);
  out.entry_count = static_cast<uint16_t>(schema_count >> 16);
  out.payload_crc = load_u32(bank, record::kPayloadCrcOffset);
  if (load_u32(bank, record::kReservedOffset) != 0) return RecordError::bad_header;
  return RecordError::ok;
}

RecordError check_record(std::span<const uint8_t> bank, uint16_t max_schema, uint32_t max_entries,
                         RecordHeader& out) {
  const RecordError e = parse_header(bank, out);
  if (e != RecordError::ok) return e;
  if (out.schema_version > max_schema) return RecordError::schema_too_new;
  if (out.entry_count > max_entries || record::record_bytes(out.entry_count) > bank.size()) {
    return RecordError::bad_count;
  }
  const std::span<const uint8_t> payload =
      bank.subspan(record::kHeaderBytes, std::size_t{out.entry_count} * record::kEntryBytes);
  if (crc32(payload) != out.payload_crc) return RecordError::payload_crc_mismatch;
  uint32_t previous_id = 0;
  for (uint32_t i = 0; i < out.entry_count; ++i) {
    const uint32_t id_word = load_u32(payload, std::size_t{i} * record::kEntryBytes);
    const uint32_t id = id_word & 0xFFFFu;
    if ((id_word >> 16) != 0 || id == kInvalidParamId || (i > 0 && id <= previous_id)) {
      return RecordError::bad_entry_order;
    }
    previous_id = id;
  }
  return RecordError::ok;
}

ParamEntry entry_at(std::span<const uint8_t> bank, uint32_t index) {
  const std::size_t offset = record::kHeaderBytes + std::size_t{index} * record::kEntryBytes;
  return {static_cast<uint16_t>(load_u32(bank, offset) & 0xFFFFu), load_u32(bank, offset + 4)};
}

EncodeStatus encode_record(std::span<const ParamEntry> entries, uint32_t sequence,
                           uint16_t schema_version, std::span<uint8_t> out, uint32_t& bytes) {
  bytes = 0;
  if (entries.size() > 0xFFFFu ||
      record::record_bytes(static_cast<uint32_t>(entries.size())) > out.size()) {
    return EncodeStatus::too_many_entries;
  }
  const auto count = static_cast<uint32_t>(entries.size());
  // Sorted by selection (no buffer, no heap; n is small and a save is rare): entry k is the
  // smallest id above entry k-1's.
  uint32_t previous = 0;
  for (uint32_t k = 0; k < count; ++k) {
    const ParamEntry* next = nullptr;
    for (const ParamEntry& e : entries) {
      if (e.id == kInvalidParamId) return EncodeStatus::invalid_id;
      if ((k == 0 || e.id > previous) && (next == nullptr || e.id < next->id)) next = &e;
    }
    if (next == nullptr) return EncodeStatus::duplicate_id;  // fewer distinct ids than entries
    const std::size_t offset = record::kHeaderBytes + std::size_t{k} * record::kEntryBytes;
    store_u32(out, offset, next->id);
    store_u32(out, offset + 4, next->value);
    previous = next->id;
  }
  const uint32_t size = record::record_bytes(count);
  const std::span<const uint8_t> payload =
      std::span<const uint8_t>(out).subspan(record::kHeaderBytes, size - record::kHeaderBytes);
  store_u32(out, record::kMagicOffset, record::kMagic);
  store_u32(out, record::kVersionOffset, record::kLayoutVersion | (record::kHeaderBytes << 16));
  store_u32(out, record::kCommitOffset, record::kCommitMarker);
  store_u32(out, record::kSequenceOffset, sequence);
  store_u32(out, record::kSchemaCountOffset, schema_version | (count << 16));
  store_u32(out, record::kPayloadCrcOffset, crc32(payload));
  store_u32(out, record::kReservedOffset, 0);
  store_u32(out, record::kHeaderCrcOffset,
            crc32(std::span<const uint8_t>(out).first(record::kHeaderCrcOffset)));
  bytes = size;
  return EncodeStatus::ok;
}

}  // namespace tjc::storage
