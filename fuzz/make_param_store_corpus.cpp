// Writes the seed corpus of fuzz_param_store_load (run by hand after a format change:
//   build/fuzz/fuzz/fuzz_param_store_seed_corpus fuzz/corpus/param_store_load).
// Each file: flags byte, 2-byte length of bank A, bank A bytes, bank B bytes (see the target).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "storage/param_record.hpp"

namespace {

using namespace tjc::storage;

std::vector<uint8_t> record_of(const std::vector<ParamEntry>& entries, uint32_t sequence,
                               uint16_t schema) {
  std::vector<uint8_t> out(record::record_bytes(static_cast<uint32_t>(entries.size())));
  uint32_t n = 0;
  if (encode_record(entries, sequence, schema, out, n) != EncodeStatus::ok) out.clear();
  return out;
}

bool write(const std::string& dir, const std::string& name, uint8_t flags,
           const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  std::vector<uint8_t> file{flags, static_cast<uint8_t>(a.size() & 0xFFu),
                            static_cast<uint8_t>(a.size() >> 8)};
  file.insert(file.end(), a.begin(), a.end());
  file.insert(file.end(), b.begin(), b.end());
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(file.data(), 1, file.size(), f) == file.size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const std::vector<ParamEntry> some{{1, 3}, {2, 1}, {17, 0x4120'0000u}, {48, 0xFFFF'FF00u}};
  const std::vector<ParamEntry> other{{1, 4}, {5, 9}, {40, 7}, {300, 1}, {1000, 2}};
  const std::vector<uint8_t> a1 = record_of(some, 1, 3);
  const std::vector<uint8_t> b2 = record_of(other, 2, 3);
  std::vector<uint8_t> torn = b2;  // commit word never programmed
  for (int i = 8; i < 12; ++i) torn[static_cast<std::size_t>(i)] = 0xFF;
  std::vector<uint8_t> future = record_of(some, 9, 3);
  future[4] = 2;  // layout 2 (fix-up flag recomputes the header CRC)
  bool ok = true;
  ok = ok && write(dir, "empty_banks", 0, {}, {});
  ok = ok && write(dir, "a_only", 0, a1, {});
  ok = ok && write(dir, "a_and_b", 0, a1, b2);
  ok = ok && write(dir, "b_torn", 0, a1, torn);
  ok = ok && write(dir, "wrap", 0, record_of(some, 0xFFFF'FFFFu, 3), record_of(other, 0, 3));
  ok = ok && write(dir, "schema1_migrate", 4, record_of(other, 5, 1), {});
  ok = ok && write(dir, "schema_future", 0, record_of(some, 5, 4), {});
  ok = ok && write(dir, "layout_future_fixed", 1, future, a1);
  ok = ok && write(dir, "no_entries", 0, record_of({}, 3, 3), {});
  if (!ok) std::fprintf(stderr, "cannot write to %s\n", dir.c_str());
  return ok ? 0 : 1;
}
