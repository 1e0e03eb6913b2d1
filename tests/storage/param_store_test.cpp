// Load and save through the simulated flash: first boot, bank alternation, corruption of either
// bank, records from newer firmware, migration from an older schema, the sequence wrap, flash
// failures and bad configuration.
#include <gtest/gtest.h>

#include <bit>
#include <vector>

#include "storage_test_support.hpp"

namespace tjc::storage {
namespace {

using sim::SimFlash;
using test::config;
using test::defaults;
using test::kBankA;
using test::kBankB;
using test::make_flash;
using test::overlay;
using test::place;
using test::Store;
using test::value_for;
using test::write_record;

std::vector<ParamEntry> generation(uint32_t g) {
  std::vector<ParamEntry> p = defaults();
  for (ParamEntry& e : p) e.value = value_for(e.id, g);
  return p;
}

std::vector<uint8_t> snapshot(const SimFlash& f, uint32_t sector) {
  const std::span<const uint8_t> r = f.raw(sector);
  return {r.begin(), r.end()};
}

TEST(ParamStore, FirstBootKeepsDefaultsAndSaysSo) {
  SimFlash flash = make_flash();
  Store store(flash, config());
  std::vector<ParamEntry> p = defaults();
  const LoadReport r = store.load(p);
  EXPECT_EQ(r.status, LoadStatus::no_record);
  EXPECT_EQ(r.bank, Bank::none);
  EXPECT_EQ(r.bank_a, RecordError::no_record);
  EXPECT_EQ(r.bank_b, RecordError::no_record);
  EXPECT_EQ(p, defaults());
  EXPECT_EQ(flash.operations(), 0u);  // loading never writes
}

TEST(ParamStore, SavesAlternateBanksWithRisingSequence) {
  SimFlash flash = make_flash();
  const std::vector<uint8_t> code = snapshot(flash, 0);
  Bank expected = Bank::a;
  for (uint32_t g = 1; g <= 5; ++g) {
    Store store(flash, config());
    std::vector<ParamEntry> p = defaults();
    store.load(p);
    const StoreResult s = store.save(generation(g));
    ASSERT_TRUE(s.ok()) << to_string(s.status);
    EXPECT_EQ(s.bank, expected);
    EXPECT_EQ(s.sequence, g);
    EXPECT_EQ(store.current_bank(), expected);

    Store boot(flash, config());
    p = defaults();
    const LoadReport r = boot.load(p);
    ASSERT_TRUE(r.ok()) << to_string(r.status);
    EXPECT_EQ(r.bank, expected);
    EXPECT_EQ(r.sequence, g);
    EXPECT_EQ(r.applied, p.size());
    EXPECT_EQ(r.missing, 0);
    EXPECT_EQ(r.unknown, 0);
    EXPECT_FALSE(r.migrated);
    EXPECT_EQ(p, generation(g));
    expected = expected == Bank::a ? Bank::b : Bank::a;
  }
  EXPECT_EQ(snapshot(flash, 0), code);  // never touches other sectors
  EXPECT_EQ(flash.erase_count(kBankA), 3u);
  EXPECT_EQ(flash.erase_count(kBankB), 2u);
}

TEST(ParamStore, SaveWithoutLoadAndRepeatedSavesOnOneObject) {
  SimFlash flash = make_flash();
  Store store(flash, config());
  for (uint32_t g = 1; g <= 4; ++g) ASSERT_TRUE(store.save(generation(g)).ok());
  std::vector<ParamEntry> p = defaults();
  const LoadReport r = Store(flash, config()).load(p);
  EXPECT_EQ(r.sequence, 4u);
  EXPECT_EQ(r.bank, Bank::b);
  EXPECT_EQ(p, generation(4));
}

TEST(ParamStore, PartialRecordKeepsDefaultsAndReportsUnknownIds) {
  SimFlash flash = make_flash();
  std::vector<ParamEntry> saved{{17, 111}, {250, 5}, {1, 7}, {251, 6}};  // 250, 251: not ours
  ASSERT_TRUE(Store(flash, config()).save(saved).ok());
  std::vector<ParamEntry> p = defaults();
  const LoadReport r = Store(flash, config()).load(p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.applied, 2);
  EXPECT_EQ(r.missing, p.size() - 2);
  EXPECT_EQ(r.unknown, 2);
  EXPECT_EQ(r.unknown_ids[0], 250);
  EXPECT_EQ(r.unknown_ids[1], 251);
  EXPECT_EQ(p, overlay(defaults(), saved));
}

TEST(ParamStore, NewestBankCorruptFallsBackToTheOlderRecord) {
  SimFlash good = make_flash();
  {
    Store s(good, config());
    ASSERT_TRUE(s.save(generation(1)).ok());  // A, seq 1
    ASSERT_TRUE(s.save(generation(2)).ok());  // B, seq 2
  }
  const std::size_t record = record::record_bytes(static_cast<uint32_t>(defaults().size()));
  int checked = 0;
  for (std::size_t byte = 0; byte < record; ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      SimFlash f = good;
      f.raw(kBankB)[byte] = static_cast<uint8_t>(f.raw(kBankB)[byte] ^ (1u << bit));
      std::vector<ParamEntry> p = defaults();
      const LoadReport r = Store(f, config()).load(p);
      ASSERT_TRUE(r.ok()) << byte << ":" << bit;
      ASSERT_EQ(r.bank, Bank::a) << byte << ":" << bit;
      ASSERT_NE(r.bank_b, RecordError::ok);
      ASSERT_EQ(p, generation(1)) << byte << ":" << bit;
      ++checked;
    }
  }
  EXPECT_EQ(checked, static_cast<int>(record * 8));
}

TEST(ParamStore, BothBanksCorruptKeepsDefaults) {
  SimFlash flash = make_flash();
  {
    Store s(flash, config());
    ASSERT_TRUE(s.save(generation(1)).ok());
    ASSERT_TRUE(s.save(generation(2)).ok());
  }
  flash.raw(kBankA)[40] ^= 0x10;  // A: payload
  flash.raw(kBankB)[13] ^= 0x01;  // B: sequence field
  std::vector<ParamEntry> p = defaults();
  const LoadReport r = Store(flash, config()).load(p);
  EXPECT_EQ(r.status, LoadStatus::no_valid_record);
  EXPECT_EQ(r.bank_a, RecordError::payload_crc_mismatch);
  EXPECT_EQ(r.bank_b, RecordError::header_crc_mismatch);
  EXPECT_EQ(p, defaults());
  // Garbage in both.
  for (uint8_t& b : flash.raw(kBankA)) b = 0x5A;
  for (uint8_t& b : flash.raw(kBankB)) b = 0x00;
  p = defaults();
  const LoadReport g = Store(flash, config()).load(p);
  EXPECT_EQ(g.status, LoadStatus::no_valid_record);
  EXPECT_EQ(g.bank_a, RecordError::bad_magic);
  EXPECT_EQ(g.bank_b, RecordError::bad_magic);
  EXPECT_EQ(p, defaults());
  // And the store recovers: the next save makes a valid record.
  Store s(flash, config());
  ASSERT_TRUE(s.save(generation(3)).ok());
  p = defaults();
  EXPECT_TRUE(Store(flash, config()).load(p).ok());
  EXPECT_EQ(p, generation(3));
}

TEST(ParamStore, RecordsOfNewerFirmwareAreRejectedAndKept) {
  SimFlash flash = make_flash();
  ASSERT_TRUE(Store(flash, config()).save(generation(1)).ok());  // A, seq 1, schema 2
  test::WriterOptions future;
  future.layout = 2;
  future.header_bytes = 40;
  place(flash, kBankB, write_record({{1, 99}}, 2, 2, future));
  std::vector<ParamEntry> p = defaults();
  LoadReport r = Store(flash, config()).load(p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.bank, Bank::a);
  EXPECT_EQ(r.bank_b, RecordError::layout_too_new);
  EXPECT_EQ(p, generation(1));

  // Only the newer firmware's record (schema from the future): defaults, clearly reported.
  place(flash, kBankA, {});
  place(flash, kBankB, write_record({{1, 99}}, 10, test::kSchema + 1));
  p = defaults();
  r = Store(flash, config()).load(p);
  EXPECT_EQ(r.status, LoadStatus::no_valid_record);
  EXPECT_EQ(r.bank_b, RecordError::schema_too_new);
  EXPECT_EQ(p, defaults());
  // A save goes to the other bank, keeping the newer record, with a sequence above its one.
  const StoreResult s = Store(flash, config()).save(generation(4));
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s.bank, Bank::a);
  EXPECT_EQ(s.sequence, 11u);
  EXPECT_EQ(Store(flash, config()).inspect(Bank::b), RecordError::schema_too_new);
}

// Schema 1 of the parameters, as an older firmware wrote them (the v1 writer is test::write_record
// with schema 1): id 17 held the torque limit in mNm as an integer (now float32 Nm), id 40 the
// torque sensor offset (now id 48), id 8 a debug flag that no longer exists, id 9 a parameter the
// migration does not mention.
bool migrate_v1(uint16_t schema, ParamEntry& e) {
  if (schema != 1) return true;
  switch (e.id) {
    case 17: {
      const float nm = static_cast<float>(e.value) / 1000.0f;
      e.value = std::bit_cast<uint32_t>(nm);
      return true;
    }
    case 40:
      e.id = 48;
      return true;
    case 8:
      return false;
    default:
      return true;
  }
}

TEST(ParamStore, MigratesARecordOfTheOlderSchema) {
  SimFlash flash = make_flash();
  const std::vector<ParamEntry> v1{{1, 3}, {8, 1}, {9, 77}, {17, 12500}, {40, 0xFFFF'FF00u}};
  place(flash, kBankA, write_record(v1, 41, 1));
  std::vector<ParamEntry> p = defaults();
  const LoadReport r = Store(flash, config(&migrate_v1)).load(p);
  ASSERT_TRUE(r.ok()) << to_string(r.status) << " " << to_string(r.bank_a);
  EXPECT_TRUE(r.migrated);
  EXPECT_EQ(r.record_schema, 1);
  EXPECT_EQ(r.applied, 3);  // 1, 17, 48
  EXPECT_EQ(r.missing, p.size() - 3);
  EXPECT_EQ(r.unknown, 2);  // 8 dropped by the migration, 9 unknown
  EXPECT_EQ(r.unknown_ids[0], 8);
  EXPECT_EQ(r.unknown_ids[1], 9);
  std::vector<ParamEntry> expected = defaults();
  for (ParamEntry& e : expected) {
    if (e.id == 1) e.value = 3;
    if (e.id == 17) e.value = std::bit_cast<uint32_t>(12.5f);
    if (e.id == 48) e.value = 0xFFFF'FF00u;
  }
  EXPECT_EQ(p, expected);

  // Saving writes the current schema; the next boot does not migrate again.
  Store store(flash, config(&migrate_v1));
  const StoreResult s = store.save(p);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s.bank, Bank::b);
  EXPECT_EQ(s.sequence, 42u);
  std::vector<ParamEntry> again = defaults();
  const LoadReport r2 = Store(flash, config(&migrate_v1)).load(again);
  ASSERT_TRUE(r2.ok());
  EXPECT_FALSE(r2.migrated);
  EXPECT_EQ(r2.record_schema, test::kSchema);
  EXPECT_EQ(again, expected);
}

TEST(ParamStore, SequenceWrapsFromMaxToZero) {
  SimFlash flash = make_flash();
  const std::vector<ParamEntry> old = generation(1);
  place(flash, kBankA, write_record(old, 0xFFFF'FFFEu, test::kSchema));
  place(flash, kBankB, write_record(generation(2), 0xFFFF'FFFFu, test::kSchema));
  std::vector<ParamEntry> p = defaults();
  LoadReport r = Store(flash, config()).load(p);
  EXPECT_EQ(r.bank, Bank::b);
  EXPECT_EQ(p, generation(2));
  for (uint32_t g = 3; g <= 5; ++g) {
    const StoreResult s = Store(flash, config()).save(generation(g));
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s.sequence, g - 3);  // 0, 1, 2
    p = defaults();
    r = Store(flash, config()).load(p);
    EXPECT_EQ(r.sequence, g - 3);
    EXPECT_EQ(p, generation(g));
  }
}

TEST(ParamStore, EqualSequencesPickBankA) {
  SimFlash flash = make_flash();
  place(flash, kBankA, write_record(generation(1), 9, test::kSchema));
  place(flash, kBankB, write_record(generation(2), 9, test::kSchema));
  std::vector<ParamEntry> p = defaults();
  EXPECT_EQ(Store(flash, config()).load(p).bank, Bank::a);
  EXPECT_EQ(p, generation(1));
}

TEST(ParamStore, RejectsBadInputWithoutTouchingFlash) {
  SimFlash flash = make_flash();
  Store store(flash, config());
  const std::vector<ParamEntry> dup{{1, 1}, {1, 2}};
  EXPECT_EQ(store.save(dup).status, StoreStatus::invalid_entries);
  const std::vector<ParamEntry> reserved{{kInvalidParamId, 1}};
  EXPECT_EQ(store.save(reserved).status, StoreStatus::invalid_entries);
  std::vector<ParamEntry> many;
  for (uint16_t i = 0; i < 129; ++i) many.push_back({i, i});
  EXPECT_EQ(store.save(many).status, StoreStatus::too_many_entries);
  EXPECT_EQ(flash.operations(), 0u);
}

TEST(ParamStore, BadConfigurationIsReported) {
  SimFlash flash = make_flash();
  std::vector<ParamEntry> p = defaults();
  EXPECT_EQ(Store(flash, {1, 1, 2, nullptr}).load(p).status, LoadStatus::bad_config);
  EXPECT_EQ(Store(flash, {1, 3, 2, nullptr}).load(p).status, LoadStatus::bad_config);
  EXPECT_EQ(Store(flash, {1, 3, 2, nullptr}).save(p).status, StoreStatus::bad_config);
  SimFlash tiny({16, 16});
  EXPECT_EQ(Store(tiny, {0, 1, 2, nullptr}).load(p).status, LoadStatus::bad_config);
  // A bank too small for the record: refused before anything is erased.
  SimFlash small({256, 256});
  EXPECT_EQ(Store(small, {0, 1, 2, nullptr}).save(p).status, StoreStatus::too_many_entries);
  EXPECT_EQ(small.operations(), 0u);
}

// A flash that fails the Nth program with an error status (not a power loss): the save reports
// it and the previous record is what boots.
struct FailingFlash : SimFlash {
  using SimFlash::SimFlash;
  int fail_program_at = -1;
  hal::FlashStatus program_word(uint32_t sector, uint32_t offset, uint32_t word) {
    if (fail_program_at-- == 0) return hal::FlashStatus::hardware_error;
    return SimFlash::program_word(sector, offset, word);
  }
};

TEST(ParamStore, FlashErrorsAreReportedAndTheOldRecordStays) {
  FailingFlash flash({16384, 16384, 16384});
  ASSERT_TRUE((ParamStore<FailingFlash>(flash, config()).save(generation(1)).ok()));
  flash.fail_program_at = 10;
  ParamStore<FailingFlash> store(flash, config());
  const StoreResult s = store.save(generation(2));
  EXPECT_EQ(s.status, StoreStatus::program_failed);
  EXPECT_EQ(s.flash, hal::FlashStatus::hardware_error);
  EXPECT_EQ(s.bank, Bank::b);
  std::vector<ParamEntry> p = defaults();
  EXPECT_TRUE((ParamStore<FailingFlash>(flash, config()).load(p).ok()));
  EXPECT_EQ(p, generation(1));
  // The same object retries into the same (still invalid) bank.
  const StoreResult retry = store.save(generation(2));
  ASSERT_TRUE(retry.ok());
  EXPECT_EQ(retry.bank, Bank::b);
  EXPECT_EQ(retry.sequence, 2u);
}

TEST(ParamStore, WordThatWasNotErasedFailsTheBlankCheck) {
  // An erase that "succeeds" but leaves a programmed word (a failing sector).
  struct StuckFlash : SimFlash {
    using SimFlash::SimFlash;
    hal::FlashStatus erase_sector(uint32_t sector) {
      const hal::FlashStatus s = SimFlash::erase_sector(sector);
      raw(sector)[100] = 0x00;
      return s;
    }
  };
  StuckFlash flash({16384, 16384, 16384});
  const StoreResult s = ParamStore<StuckFlash>(flash, config()).save(generation(1));
  EXPECT_EQ(s.status, StoreStatus::blank_check_failed);
}

}  // namespace
}  // namespace tjc::storage
