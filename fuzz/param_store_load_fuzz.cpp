// libFuzzer target: the parameter loader on arbitrary bank bytes. Input: byte 0 = flags (bit 0/1:
// fix up the CRCs of bank A/B, so the checks behind them are reached; bit 2: the store runs with
// a migration hook), bytes 1..2 = how many of the following bytes go to bank A (little-endian,
// clamped), the rest to bank B; each bank is a 1 KiB sector, erased where the input ends.
// Properties (a violation traps, which libFuzzer reports as a crash):
// - load() returns ok, no_record or no_valid_record, and what it says about each bank is what
//   check_record() says about its bytes; with two usable banks it picks the newer sequence;
// - not ok: every parameter keeps its default; ok: every parameter is its default or the value of
//   the chosen record's entry with its id, applied + missing = parameter count;
// - the device can always save afterwards, the save leaves the loaded bank untouched, and a fresh
//   load returns exactly what was saved.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "sim_hal/sim_flash.hpp"
#include "storage/crc32.hpp"
#include "storage/param_record.hpp"
#include "storage/param_store.hpp"

namespace {

using namespace tjc;
using namespace tjc::storage;

[[noreturn]] void violated() {
  __builtin_trap();
}

constexpr uint32_t kSector = 1024;
constexpr uint16_t kSchema = 3;

bool migrate(uint16_t schema, ParamEntry& e) {
  if (schema == 1 && e.id == 5) return false;  // dropped
  if (schema <= 2 && e.id == 40) e.id = 48;    // renumbered
  if (schema == 1 && e.id == 17) e.value /= 1000u;
  return true;
}

std::vector<ParamEntry> defaults() {
  std::vector<ParamEntry> p;
  constexpr uint16_t kIds[] = {1, 2, 3, 4, 5, 6, 7, 16, 17, 18, 19, 20, 32, 33, 48, 64, 65, 300};
  for (const uint16_t id : kIds) p.push_back({id, 0xD0D0'0000u + id});
  return p;
}

void fix_crcs(std::span<uint8_t> bank) {
  const uint32_t version = record::load_u32(bank, record::kVersionOffset);
  const uint32_t header_bytes = version >> 16;
  const uint32_t count = record::load_u32(bank, record::kSchemaCountOffset) >> 16;
  if (header_bytes == record::kHeaderBytes && record::record_bytes(count) <= bank.size()) {
    const auto payload =
        std::span<const uint8_t>(bank).subspan(record::kHeaderBytes, count * record::kEntryBytes);
    record::store_u32(bank, record::kPayloadCrcOffset, crc32(payload));
  }
  if (header_bytes >= record::kMinHeaderBytes && header_bytes <= record::kMaxHeaderBytes &&
      header_bytes % 4 == 0) {
    const uint32_t at = header_bytes - 4;
    record::store_u32(bank, at, crc32(std::span<const uint8_t>(bank).first(at)));
  }
}

// The chosen record's value for `id` after migration, if it has one.
bool record_value(std::span<const uint8_t> bank, const RecordHeader& h, const ParamStoreConfig& c,
                  uint16_t id, uint32_t* value) {
  bool found = false;
  for (uint32_t i = 0; i < h.entry_count; ++i) {
    ParamEntry e = entry_at(bank, i);
    if (h.schema_version < c.schema_version && c.migrate != nullptr &&
        !c.migrate(h.schema_version, e)) {
      continue;
    }
    if (e.id == id) {
      *value = e.value;  // the last one wins when a migration maps two entries to one id
      found = true;
    }
  }
  return found;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  const uint8_t flags = data[0];
  std::size_t len_a = std::size_t{data[1]} | (std::size_t{data[2]} << 8);
  const std::span<const uint8_t> rest(data + 3, size - 3);
  if (len_a > rest.size()) len_a = rest.size();
  if (len_a > kSector) len_a = kSector;
  std::size_t len_b = rest.size() - len_a;
  if (len_b > kSector) len_b = kSector;

  sim::SimFlash flash({kSector, kSector});
  std::memcpy(flash.raw(0).data(), rest.data(), len_a);
  std::memcpy(flash.raw(1).data(), rest.data() + len_a, len_b);
  if ((flags & 1u) != 0) fix_crcs(flash.raw(0));
  if ((flags & 2u) != 0) fix_crcs(flash.raw(1));

  const ParamStoreConfig config{0, 1, kSchema, (flags & 4u) != 0 ? &migrate : nullptr};
  const std::vector<ParamEntry> defs = defaults();
  std::vector<ParamEntry> params = defs;
  ParamStore<sim::SimFlash> store(flash, config);
  const LoadReport r = store.load(params);

  // The report agrees with the record checks on the raw bytes.
  constexpr uint32_t kMaxEntries = (kSector - record::kHeaderBytes) / record::kEntryBytes;
  RecordHeader ha;
  RecordHeader hb;
  const RecordError ea = check_record(flash.raw(0), kSchema, kMaxEntries, ha);
  const RecordError eb = check_record(flash.raw(1), kSchema, kMaxEntries, hb);
  if (ea != r.bank_a || eb != r.bank_b) violated();

  if (!r.ok()) {
    if (r.status == LoadStatus::bad_config) violated();
    if (ea == RecordError::ok || eb == RecordError::ok) violated();
    const bool blank = ea == RecordError::no_record && eb == RecordError::no_record;
    if ((r.status == LoadStatus::no_record) != blank) violated();
    if (params != defs) violated();
  } else {
    if (r.bank == Bank::none) violated();
    const bool a = r.bank == Bank::a;
    if ((a ? ea : eb) != RecordError::ok) violated();
    if (ea == RecordError::ok && eb == RecordError::ok) {
      const bool b_newer = sequence_newer(hb.sequence, ha.sequence);
      if (a == b_newer) violated();
    }
    const RecordHeader& h = a ? ha : hb;
    if (r.sequence != h.sequence || r.record_schema != h.schema_version) violated();
    if (std::size_t{r.applied} + r.missing != params.size()) violated();
    const std::span<const uint8_t> bank = flash.raw(a ? 0 : 1);
    uint16_t applied = 0;
    for (std::size_t i = 0; i < params.size(); ++i) {
      uint32_t v = 0;
      if (record_value(bank, h, config, params[i].id, &v)) {
        if (params[i].value != v) violated();
        ++applied;
      } else if (params[i] != defs[i]) {
        violated();
      }
    }
    if (applied != r.applied) violated();
  }

  // Whatever was there, the device can save, keeps the loaded record while doing so, and boots
  // what it saved.
  const uint32_t kept_sector = r.bank == Bank::b ? 1 : 0;
  const std::vector<uint8_t> kept(flash.raw(kept_sector).begin(), flash.raw(kept_sector).end());
  const StoreResult s = store.save(params);
  if (!s.ok()) violated();
  if (r.ok()) {
    if (s.bank == r.bank) violated();
    if (!std::equal(kept.begin(), kept.end(), flash.raw(kept_sector).begin())) violated();
  }
  std::vector<ParamEntry> again = defs;
  for (ParamEntry& e : again) e.value = ~e.value;
  const LoadReport r2 = ParamStore<sim::SimFlash>(flash, config).load(again);
  if (!r2.ok() || r2.bank != s.bank || r2.sequence != s.sequence || again != params) violated();
  return 0;
}
