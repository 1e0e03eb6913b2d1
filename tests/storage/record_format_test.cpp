// The record format as bytes: CRC, encoding, the frozen layout, and every way a header or payload
// can be wrong.
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "storage/crc32.hpp"
#include "storage/param_record.hpp"
#include "storage_test_support.hpp"

namespace tjc::storage {
namespace {

using test::write_record;
using test::WriterOptions;

std::span<const uint8_t> bytes_of(const std::vector<uint8_t>& v) {
  return {v.data(), v.size()};
}

std::vector<uint8_t> encode(const std::vector<ParamEntry>& entries, uint32_t sequence,
                            uint16_t schema) {
  std::vector<uint8_t> out(record::record_bytes(static_cast<uint32_t>(entries.size())), 0xEE);
  uint32_t n = 0;
  EXPECT_EQ(encode_record(entries, sequence, schema, out, n), EncodeStatus::ok);
  EXPECT_EQ(n, out.size());
  return out;
}

TEST(Crc32, MatchesTheStandardCheckValueAndABitwiseReference) {
  const std::string check = "123456789";
  const std::span<const uint8_t> c(reinterpret_cast<const uint8_t*>(check.data()), check.size());
  EXPECT_EQ(crc32(c), 0xCBF4'3926u);
  EXPECT_EQ(test::reference_crc32(c), 0xCBF4'3926u);
  EXPECT_EQ(crc32({}), 0u);
  std::vector<uint8_t> data;
  for (uint32_t i = 0; i < 1000; ++i) data.push_back(static_cast<uint8_t>(test::value_for(7, i)));
  EXPECT_EQ(crc32(data), test::reference_crc32(data));
  // Incremental use equals one pass.
  const uint32_t split = crc32_final(crc32_update(
      crc32_update(kCrc32Init, bytes_of(data).first(333)), bytes_of(data).subspan(333)));
  EXPECT_EQ(split, crc32(data));
}

TEST(RecordFormat, EncoderWritesTheDocumentedLayoutByteForByte) {
  // Unsorted input: the encoder sorts by id; the independent writer gets the sorted order.
  const std::vector<ParamEntry> entries{{48, 0xFFFF'FF9Cu}, {1, 5}, {17, 0x4120'0000u}};
  const std::vector<ParamEntry> sorted{{1, 5}, {17, 0x4120'0000u}, {48, 0xFFFF'FF9Cu}};
  EXPECT_EQ(encode(entries, 7, 3), write_record(sorted, 7, 3));
  // And a few bytes spelled out, so a change of the writer and the encoder together shows too.
  const std::vector<uint8_t> img = encode(entries, 0x0102'0304u, 3);
  const std::vector<uint8_t> head{'T',  'J',  'C', 'P', 1, 0, 32, 0, 0x3C, 0xC3,
                                  0xA5, 0x5A, 4,   3,   2, 1, 3,  0, 3,    0};
  EXPECT_EQ(std::vector<uint8_t>(img.begin(), img.begin() + 20), head);
  EXPECT_EQ(std::vector<uint8_t>(img.begin() + 24, img.begin() + 28), std::vector<uint8_t>(4, 0));
  const std::vector<uint8_t> first_entry{1, 0, 0, 0, 5, 0, 0, 0};
  EXPECT_EQ(std::vector<uint8_t>(img.begin() + 32, img.begin() + 40), first_entry);
}

TEST(RecordFormat, RoundTrip) {
  const std::vector<ParamEntry> entries = test::defaults();
  const std::vector<uint8_t> img = encode(entries, 42, 2);
  RecordHeader h;
  ASSERT_EQ(check_record(bytes_of(img), 2, 1000, h), RecordError::ok);
  EXPECT_EQ(h.sequence, 42u);
  EXPECT_EQ(h.schema_version, 2);
  EXPECT_EQ(h.layout_version, 1);
  ASSERT_EQ(h.entry_count, entries.size());
  for (uint32_t i = 0; i < h.entry_count; ++i) EXPECT_EQ(entry_at(bytes_of(img), i), entries[i]);
  // An empty record is a valid record.
  const std::vector<uint8_t> empty = encode({}, 1, 2);
  EXPECT_EQ(check_record(bytes_of(empty), 2, 1000, h), RecordError::ok);
  EXPECT_EQ(h.entry_count, 0);
}

TEST(RecordFormat, EncoderRejectsBadInput) {
  std::vector<uint8_t> out(1024);
  uint32_t n = 99;
  const std::vector<ParamEntry> dup{{3, 1}, {1, 1}, {3, 2}};
  EXPECT_EQ(encode_record(dup, 1, 1, out, n), EncodeStatus::duplicate_id);
  EXPECT_EQ(n, 0u);
  const std::vector<ParamEntry> reserved{{1, 1}, {kInvalidParamId, 0}};
  EXPECT_EQ(encode_record(reserved, 1, 1, out, n), EncodeStatus::invalid_id);
  const std::vector<ParamEntry> many(200, ParamEntry{});
  EXPECT_EQ(encode_record(many, 1, 1, out, n), EncodeStatus::too_many_entries);
  EXPECT_STRNE(to_string(EncodeStatus::duplicate_id), to_string(EncodeStatus::invalid_id));
}

TEST(RecordFormat, ErasedBankIsNoRecord) {
  const std::vector<uint8_t> erased(256, 0xFF);
  RecordHeader h;
  EXPECT_EQ(check_record(bytes_of(erased), 9, 100, h), RecordError::no_record);
  // Payload written, header not yet (a save interrupted before its header): still no record.
  std::vector<uint8_t> img = encode(test::defaults(), 1, 2);
  std::fill(img.begin(), img.begin() + 32, uint8_t{0xFF});
  EXPECT_EQ(check_record(bytes_of(img), 9, 100, h), RecordError::no_record);
  // Too small to hold a header at all.
  EXPECT_EQ(check_record(bytes_of(erased).first(8), 9, 100, h), RecordError::bad_header);
}

TEST(RecordFormat, EveryHeaderBitFlipIsRejected) {
  const std::vector<uint8_t> good = encode(test::defaults(), 5, 2);
  for (uint32_t byte = 0; byte < record::kHeaderBytes; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> img = good;
      img[byte] = static_cast<uint8_t>(img[byte] ^ (1u << bit));
      RecordHeader h;
      const RecordError e = check_record(bytes_of(img), 2, 1000, h);
      SCOPED_TRACE("byte " + std::to_string(byte) + " bit " + std::to_string(bit));
      if (byte < 4) {
        EXPECT_EQ(e, RecordError::bad_magic);
      } else if (byte >= 8 && byte < 12) {
        EXPECT_EQ(e, RecordError::not_committed);
      } else if (byte >= 4 && byte < 8) {
        EXPECT_TRUE(e == RecordError::bad_header || e == RecordError::header_crc_mismatch)
            << to_string(e);
      } else {
        EXPECT_EQ(e, RecordError::header_crc_mismatch);
      }
    }
  }
}

TEST(RecordFormat, EveryPayloadBitFlipIsRejected) {
  const std::vector<uint8_t> good = encode(test::defaults(), 5, 2);
  for (std::size_t byte = record::kHeaderBytes; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<uint8_t> img = good;
      img[byte] = static_cast<uint8_t>(img[byte] ^ (1u << bit));
      RecordHeader h;
      EXPECT_EQ(check_record(bytes_of(img), 2, 1000, h), RecordError::payload_crc_mismatch)
          << "byte " << byte << " bit " << bit;
    }
  }
}

TEST(RecordFormat, NewerLayoutWithValidHeaderIsTooNewNotCorrupt) {
  WriterOptions o;
  o.layout = 2;
  o.header_bytes = 48;  // a future layout with a bigger header
  const std::vector<uint8_t> img = write_record({{1, 2}}, 77, 2, o);
  RecordHeader h;
  EXPECT_EQ(check_record(bytes_of(img), 2, 1000, h), RecordError::layout_too_new);
  EXPECT_EQ(h.layout_version, 2);
  EXPECT_EQ(h.sequence, 77u);
  // The same with a damaged header is corruption, not "too new".
  std::vector<uint8_t> bad = img;
  bad[20] ^= 0x01;
  EXPECT_EQ(check_record(bytes_of(bad), 2, 1000, h), RecordError::header_crc_mismatch);
}

TEST(RecordFormat, NewerSchemaIsTooNew) {
  const std::vector<uint8_t> img = write_record({{1, 2}}, 1, 3);
  RecordHeader h;
  EXPECT_EQ(check_record(bytes_of(img), 2, 1000, h), RecordError::schema_too_new);
  EXPECT_EQ(check_record(bytes_of(img), 3, 1000, h), RecordError::ok);
}

TEST(RecordFormat, StructuralErrorsUnderValidCrcs) {
  RecordHeader h;
  WriterOptions o;
  o.count_override = 5000;  // more entries than the bank holds
  EXPECT_EQ(check_record(bytes_of(write_record({{1, 2}}, 1, 2, o)), 2, 1000, h),
            RecordError::bad_count);
  std::vector<uint8_t> two = write_record({{1, 2}, {2, 3}}, 1, 2);
  two.resize(512, 0xFF);
  EXPECT_EQ(check_record(bytes_of(two), 2, 1, h), RecordError::bad_count);
  EXPECT_EQ(check_record(bytes_of(write_record({{2, 2}, {1, 3}}, 1, 2)), 2, 1000, h),
            RecordError::bad_entry_order);
  EXPECT_EQ(check_record(bytes_of(write_record({{2, 2}, {2, 3}}, 1, 2)), 2, 1000, h),
            RecordError::bad_entry_order);
  EXPECT_EQ(check_record(bytes_of(write_record({{kInvalidParamId, 2}}, 1, 2)), 2, 1000, h),
            RecordError::bad_entry_order);
  WriterOptions odd;
  odd.header_bytes = 30;
  EXPECT_EQ(check_record(bytes_of(write_record({{1, 2}}, 1, 2, odd)), 2, 1000, h),
            RecordError::bad_header);
  WriterOptions zero_layout;
  zero_layout.layout = 0;
  EXPECT_EQ(check_record(bytes_of(write_record({{1, 2}}, 1, 2, zero_layout)), 2, 1000, h),
            RecordError::bad_header);
  WriterOptions wrong_size;  // layout 1 must have its 32-byte header
  wrong_size.header_bytes = 36;
  EXPECT_EQ(check_record(bytes_of(write_record({{1, 2}}, 1, 2, wrong_size)), 2, 1000, h),
            RecordError::bad_header);
  WriterOptions no_crc;
  no_crc.fix_crcs = false;
  EXPECT_EQ(check_record(bytes_of(write_record({{1, 2}}, 1, 2, no_crc)), 2, 1000, h),
            RecordError::header_crc_mismatch);
}

TEST(RecordFormat, SequenceOrderHandlesTheWrap) {
  EXPECT_TRUE(sequence_newer(2, 1));
  EXPECT_FALSE(sequence_newer(1, 2));
  EXPECT_FALSE(sequence_newer(5, 5));
  EXPECT_TRUE(sequence_newer(0, 0xFFFF'FFFFu));
  EXPECT_FALSE(sequence_newer(0xFFFF'FFFFu, 0));
  EXPECT_TRUE(sequence_newer(3, 0xFFFF'FFF0u));
  EXPECT_FALSE(sequence_newer(0x8000'0000u, 0));  // half-way: neither is newer
  EXPECT_FALSE(sequence_newer(0, 0x8000'0000u));
}

TEST(RecordFormat, EveryErrorHasItsOwnName) {
  std::set<std::string> names;
  for (int e = 0; e <= static_cast<int>(RecordError::read_error); ++e) {
    names.insert(to_string(static_cast<RecordError>(e)));
  }
  EXPECT_EQ(names.size(), static_cast<std::size_t>(RecordError::read_error) + 1);
  EXPECT_EQ(names.count("unknown"), 0u);
}

}  // namespace
}  // namespace tjc::storage
