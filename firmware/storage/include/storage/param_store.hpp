// The parameter store: the application's parameters as (id, value) records in two flash sectors,
// banks A and B, so that losing power at any moment leaves a complete record to boot from.
//
// Save (the commit protocol): pick the target bank, which is never the one holding the record
// loaded last (so: the older or invalid bank); encode the record in RAM with a sequence one above
// the other bank's; erase the target; blank-check it; program the payload words; program the
// header words except the commit word; program the commit word; read everything back. A record only
// counts once its commit word reads exactly kCommitMarker and both CRCs match, and the commit word
// is the last thing programmed, so an interruption at any step leaves the target bank invalid (or
// holding its own older record) and the other bank's record untouched.
//
// Load (boot): check both banks; take the valid one with the newest sequence (serial-number order,
// so the wrap from 2^32-1 to 0 is handled); apply it over the caller's defaults. Parameters the
// record lacks keep their defaults, record entries the firmware does not know are reported, a
// record from an older parameter schema goes through the migration hook entry by entry. Nothing
// is applied unless the whole record checked out: the result is the old or the new record, never
// a mix. With no valid record, the defaults stay and the report says why (per bank).
//
// No heap, no exceptions; one record buffer (record_bytes(MaxEntries)) inside the object. Not
// thread safe: the main loop owns it. Each call blocks for the flash (an erase takes seconds).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "hal/flash.hpp"
#include "storage/param_record.hpp"

namespace tjc::storage {

enum class Bank : uint8_t { a, b, none };

constexpr const char* to_string(Bank b) {
  switch (b) {
    case Bank::a:
      return "A";
    case Bank::b:
      return "B";
    case Bank::none:
      return "none";
  }
  return "unknown";
}

// Maps one entry of a record written with an older parameter schema to this firmware's meaning:
// rewrite entry.id / entry.value in place and return true, or return false to drop it (it is then
// reported as unknown). Called only for records whose schema is older than the firmware's.
using MigrateFn = bool (*)(uint16_t record_schema, ParamEntry& entry);

struct ParamStoreConfig {
  uint32_t bank_a_sector = 0;
  uint32_t bank_b_sector = 1;
  uint16_t schema_version = 1;  // the parameter set this firmware writes (and reads up to)
  MigrateFn migrate = nullptr;  // older schemas; nullptr: entries are taken as they are
};

enum class LoadStatus : uint8_t {
  ok,               // a record was applied (report.bank says which)
  no_record,        // both banks erased (first boot): the defaults stay
  no_valid_record,  // no bank holds a record this firmware can use: the defaults stay
  bad_config,       // bank sectors missing, equal, or too small
};

constexpr const char* to_string(LoadStatus s) {
  switch (s) {
    case LoadStatus::ok:
      return "ok";
    case LoadStatus::no_record:
      return "no_record (defaults)";
    case LoadStatus::no_valid_record:
      return "no_valid_record (defaults)";
    case LoadStatus::bad_config:
      return "bad_config";
  }
  return "unknown";
}

inline constexpr std::size_t kMaxReportedIds = 8;

struct LoadReport {
  LoadStatus status = LoadStatus::bad_config;
  Bank bank = Bank::none;                // the bank applied
  uint32_t sequence = 0;                 // its sequence
  uint16_t record_schema = 0;            // the schema it was written with
  bool migrated = false;                 // record_schema older than the firmware's
  RecordError bank_a = RecordError::ok;  // what each bank holds (ok: a usable record)
  RecordError bank_b = RecordError::ok;
  uint16_t applied = 0;  // parameters set from the record
  uint16_t missing = 0;  // parameters the record lacks: kept their defaults
  uint16_t unknown = 0;  // record entries not among the parameters (or dropped)
  std::array<uint16_t, kMaxReportedIds> unknown_ids{};  // the first min(unknown, 8) of them
  constexpr bool ok() const { return status == LoadStatus::ok; }
};

enum class StoreStatus : uint8_t {
  ok,
  bad_config,          // as LoadStatus::bad_config
  too_many_entries,    // more than MaxEntries, or more than fit in a bank
  invalid_entries,     // duplicate ids or kInvalidParamId
  erase_failed,        // StoreResult::flash says why
  blank_check_failed,  // the erased sector does not read 0xFF
  program_failed,
  verify_failed,  // read back differs from what was programmed
  read_failed,
};

constexpr const char* to_string(StoreStatus s) {
  switch (s) {
    case StoreStatus::ok:
      return "ok";
    case StoreStatus::bad_config:
      return "bad_config";
    case StoreStatus::too_many_entries:
      return "too_many_entries";
    case StoreStatus::invalid_entries:
      return "invalid_entries";
    case StoreStatus::erase_failed:
      return "erase_failed";
    case StoreStatus::blank_check_failed:
      return "blank_check_failed";
    case StoreStatus::program_failed:
      return "program_failed";
    case StoreStatus::verify_failed:
      return "verify_failed";
    case StoreStatus::read_failed:
      return "read_failed";
  }
  return "unknown";
}

struct StoreResult {
  StoreStatus status = StoreStatus::ok;
  hal::FlashStatus flash = hal::FlashStatus::ok;  // the failing flash call's status
  Bank bank = Bank::none;                         // the bank written (or attempted)
  uint32_t sequence = 0;
  constexpr bool ok() const { return status == StoreStatus::ok; }
};

template <hal::SectorFlash Flash, uint16_t MaxEntries = 128>
class ParamStore {
 public:
  static constexpr uint32_t kBufferBytes = record::record_bytes(MaxEntries);

  ParamStore(Flash& flash, const ParamStoreConfig& config) : flash_(flash), config_(config) {}

  // `params` holds every parameter the firmware has: its id and its default value going in, the
  // value to use coming out. Unchanged unless the result is ok.
  LoadReport load(std::span<ParamEntry> params) {
    LoadReport report;
    scanned_ = false;            // boot: look at the flash as it is now
    if (!scan()) return report;  // bad_config
    report.bank_a = banks_[0].error;
    report.bank_b = banks_[1].error;
    if (current_ == Bank::none) {
      const bool blank =
          banks_[0].error == RecordError::no_record && banks_[1].error == RecordError::no_record;
      report.status = blank ? LoadStatus::no_record : LoadStatus::no_valid_record;
      return report;
    }
    // Re-read the winner into the buffer and check it again (the scan read both banks).
    RecordHeader h;
    const RecordError again = read_and_check(current_, h);
    if (again != RecordError::ok) {
      (current_ == Bank::a ? report.bank_a : report.bank_b) = again;
      current_ = Bank::none;
      report.status = LoadStatus::no_valid_record;
      return report;
    }
    const std::span<const uint8_t> bank(buffer_.data(), buffer_.size());
    report.status = LoadStatus::ok;
    report.bank = current_;
    report.sequence = h.sequence;
    report.record_schema = h.schema_version;
    report.migrated = h.schema_version < config_.schema_version;
    for (uint32_t i = 0; i < h.entry_count; ++i) {
      ParamEntry e = entry_at(bank, i);
      const uint16_t stored_id = e.id;
      if (report.migrated && config_.migrate != nullptr && !config_.migrate(h.schema_version, e)) {
        note_unknown(report, stored_id);
        continue;
      }
      ParamEntry* p = find(params, e.id);
      if (p == nullptr) {
        note_unknown(report, stored_id);
        continue;
      }
      p->value = e.value;
    }
    for (const ParamEntry& p : params) {
      if (record_has(bank, h, p.id)) {
        ++report.applied;
      } else {
        ++report.missing;
      }
    }
    return report;
  }

  // Writes `params` as the new record (see the top of the file). On any failure the previous
  // record is still the one a load finds.
  StoreResult save(std::span<const ParamEntry> params) {
    StoreResult result;
    if (!scan()) {
      result.status = StoreStatus::bad_config;
      return result;
    }
    if (params.size() > MaxEntries ||
        record::record_bytes(static_cast<uint32_t>(params.size())) > usable_bytes()) {
      result.status = StoreStatus::too_many_entries;
      return result;
    }
    const Bank target = pick_target();
    // Newer than the bank that stays (the current record, or whatever intact header is there):
    // the target's own old sequence does not matter, it is erased.
    const BankState& kept = banks_[index(target == Bank::a ? Bank::b : Bank::a)];
    const uint32_t sequence = kept.header_intact ? kept.sequence + 1 : 1;
    uint32_t size = 0;
    const EncodeStatus enc =
        encode_record(params, sequence, config_.schema_version, std::span<uint8_t>(buffer_), size);
    if (enc != EncodeStatus::ok) {
      result.status = enc == EncodeStatus::too_many_entries ? StoreStatus::too_many_entries
                                                            : StoreStatus::invalid_entries;
      return result;
    }
    const uint32_t sector = sector_of(target);
    result.bank = target;
    result.sequence = sequence;
    // From here on the target bank's old content is gone: rescan before the next save unless
    // everything succeeds.
    scanned_ = false;
    if (!run(result, StoreStatus::erase_failed, flash_.erase_sector(sector))) return result;
    if (!blank_check(sector, size, result)) return result;
    // Payload, then the header without its commit word, then the commit word.
    for (uint32_t offset = record::kHeaderBytes; offset < size; offset += hal::kFlashWordBytes) {
      if (!program(sector, offset, result)) return result;
    }
    for (uint32_t offset = 0; offset < record::kHeaderBytes; offset += hal::kFlashWordBytes) {
      if (offset == record::kCommitOffset) continue;
      if (!program(sector, offset, result)) return result;
    }
    if (!program(sector, record::kCommitOffset, result)) return result;
    if (!verify(sector, size, result)) return result;
    current_ = target;
    banks_[index(target)] = {RecordError::ok, true, sequence};
    scanned_ = true;
    return result;
  }

  // What one bank holds, without changing anything the store remembers.
  RecordError inspect(Bank bank, RecordHeader* header = nullptr) {
    RecordHeader h;
    const RecordError e = config_ok() ? read_and_check(bank, h) : RecordError::read_error;
    if (header != nullptr) *header = h;
    return e;
  }

  // The bank holding the record loaded or saved last (none before a load, or if none is valid).
  Bank current_bank() const { return current_; }

 private:
  struct BankState {
    RecordError error = RecordError::no_record;
    bool header_intact = false;  // header CRC good: its sequence is real
    uint32_t sequence = 0;
  };

  static constexpr uint32_t kChunkBytes = 64;  // read-back granularity (stack)

  static constexpr std::size_t index(Bank b) { return b == Bank::b ? 1 : 0; }
  uint32_t sector_of(Bank b) const {
    return b == Bank::b ? config_.bank_b_sector : config_.bank_a_sector;
  }

  bool config_ok() const {
    const uint32_t a = config_.bank_a_sector;
    const uint32_t b = config_.bank_b_sector;
    return a != b && a < flash_.sector_count() && b < flash_.sector_count() &&
           flash_.sector_size(a) >= record::kHeaderBytes &&
           flash_.sector_size(b) >= record::kHeaderBytes;
  }

  // Bytes of a bank the store uses: the smaller bank, at most the buffer.
  uint32_t usable_bytes() const {
    uint32_t n = flash_.sector_size(config_.bank_a_sector);
    const uint32_t nb = flash_.sector_size(config_.bank_b_sector);
    if (nb < n) n = nb;
    return n < kBufferBytes ? n : kBufferBytes;
  }

  RecordError read_and_check(Bank bank, RecordHeader& h) {
    const uint32_t n = usable_bytes();
    const std::span<uint8_t> view(buffer_.data(), n);
    if (flash_.read(sector_of(bank), 0, view) != hal::FlashStatus::ok) {
      return RecordError::read_error;
    }
    const uint32_t max_entries = (n - record::kHeaderBytes) / record::kEntryBytes;
    return check_record(view, config_.schema_version, max_entries, h);
  }

  // Reads both banks once (again after a failed save): which holds the newest usable record, and
  // each bank's sequence where its header is intact.
  bool scan() {
    if (!config_ok()) return false;
    if (scanned_) return true;
    current_ = Bank::none;
    for (const Bank bank : {Bank::a, Bank::b}) {
      RecordHeader h;
      BankState& s = banks_[index(bank)];
      s.error = read_and_check(bank, h);
      s.header_intact = h.header_bytes != 0;
      s.sequence = h.sequence;
      if (s.error == RecordError::ok &&
          (current_ == Bank::none || sequence_newer(h.sequence, banks_[0].sequence))) {
        current_ = bank;
      }
    }
    scanned_ = true;
    return true;
  }

  // Never the bank holding the current record. With none valid, A, unless A holds a record of a
  // newer firmware and B does not (keep what a newer firmware can still read).
  Bank pick_target() const {
    if (current_ == Bank::a) return Bank::b;
    if (current_ == Bank::b) return Bank::a;
    const auto newer = [](RecordError e) {
      return e == RecordError::layout_too_new || e == RecordError::schema_too_new;
    };
    return newer(banks_[0].error) && !newer(banks_[1].error) ? Bank::b : Bank::a;
  }

  static bool run(StoreResult& result, StoreStatus failure, hal::FlashStatus s) {
    if (s == hal::FlashStatus::ok) return true;
    result.status = failure;
    result.flash = s;
    return false;
  }

  bool program(uint32_t sector, uint32_t offset, StoreResult& result) {
    const uint32_t word = record::load_u32(std::span<const uint8_t>(buffer_), offset);
    return run(result, StoreStatus::program_failed, flash_.program_word(sector, offset, word));
  }

  bool blank_check(uint32_t sector, uint32_t size, StoreResult& result) {
    std::array<uint8_t, kChunkBytes> chunk{};
    for (uint32_t offset = 0; offset < size; offset += kChunkBytes) {
      const uint32_t n = size - offset < kChunkBytes ? size - offset : kChunkBytes;
      const std::span<uint8_t> part(chunk.data(), n);
      if (!run(result, StoreStatus::read_failed, flash_.read(sector, offset, part))) return false;
      for (const uint8_t b : part) {
        if (b != hal::kFlashErasedByte) {
          result.status = StoreStatus::blank_check_failed;
          return false;
        }
      }
    }
    return true;
  }

  bool verify(uint32_t sector, uint32_t size, StoreResult& result) {
    std::array<uint8_t, kChunkBytes> chunk{};
    for (uint32_t offset = 0; offset < size; offset += kChunkBytes) {
      const uint32_t n = size - offset < kChunkBytes ? size - offset : kChunkBytes;
      const std::span<uint8_t> part(chunk.data(), n);
      if (!run(result, StoreStatus::read_failed, flash_.read(sector, offset, part))) return false;
      for (uint32_t i = 0; i < n; ++i) {
        if (part[i] != buffer_[offset + i]) {
          result.status = StoreStatus::verify_failed;
          return false;
        }
      }
    }
    return true;
  }

  static ParamEntry* find(std::span<ParamEntry> params, uint16_t id) {
    for (ParamEntry& p : params) {
      if (p.id == id) return &p;
    }
    return nullptr;
  }

  // Whether the record (after migration) sets parameter `id`.
  bool record_has(std::span<const uint8_t> bank, const RecordHeader& h, uint16_t id) const {
    const bool migrated = h.schema_version < config_.schema_version && config_.migrate != nullptr;
    for (uint32_t i = 0; i < h.entry_count; ++i) {
      ParamEntry e = entry_at(bank, i);
      if (migrated && !config_.migrate(h.schema_version, e)) continue;
      if (e.id == id) return true;
    }
    return false;
  }

  static void note_unknown(LoadReport& report, uint16_t id) {
    if (report.unknown < kMaxReportedIds) report.unknown_ids[report.unknown] = id;
    ++report.unknown;
  }

  Flash& flash_;
  ParamStoreConfig config_;
  std::array<uint8_t, kBufferBytes> buffer_{};
  std::array<BankState, 2> banks_{};
  Bank current_ = Bank::none;
  bool scanned_ = false;
};

}  // namespace tjc::storage
