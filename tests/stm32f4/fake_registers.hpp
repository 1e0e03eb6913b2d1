// Register-level fakes for the STM32F4 drivers: a register block instantiated with FakeReg
// records every access (block, offset, read/write, value) in a journal, and per-register hooks
// play the hardware's part (a ready flag that follows an enable bit, a FIFO that fills...).
// FakeReg is exactly 4 bytes, so a fake block has the hardware's offsets (registers.hpp checks
// them for MmioReg; the same template gives the same layout).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace tjc::test {

struct Access {
  std::string block;
  uint32_t offset;
  bool write;
  uint32_t value;
  bool operator==(const Access&) const = default;
};

struct FakeReg;

// One journal per test (FakeBus::current()).
class FakeBus {
 public:
  FakeBus() { current_ = this; }
  ~FakeBus() { current_ = nullptr; }
  static FakeBus* current() { return current_; }

  template <class Block>
  void add_block(Block& b, std::string name) {
    blocks_.push_back({reinterpret_cast<uintptr_t>(&b), sizeof(Block), std::move(name)});
  }
  // Called after a write (the new value already stored, the old one in old_value); may change
  // the stored value (read-only bits, write-one-to-clear flags).
  void on_write(const FakeReg& r, std::function<void(uint32_t written)> f);
  // Called before a read returns; may change the value first.
  void on_read(const FakeReg& r, std::function<void()> f);

  void record(const FakeReg& r, bool write, uint32_t value);
  void run_write_hook(const FakeReg& r, uint32_t value);
  void run_read_hook(const FakeReg& r);

  std::vector<Access> writes() const {
    std::vector<Access> w;
    for (const Access& a : log) {
      if (a.write) w.push_back(a);
    }
    return w;
  }
  // Writes to one register, in order.
  std::vector<uint32_t> writes_to(const std::string& block, uint32_t offset) const {
    std::vector<uint32_t> w;
    for (const Access& a : log) {
      if (a.write && a.block == block && a.offset == offset) w.push_back(a.value);
    }
    return w;
  }
  // Index in the log of the first write to (block, offset) with (value & mask) == expected.
  long first_write(const std::string& block, uint32_t offset, uint32_t mask = 0,
                   uint32_t expected = 0) const {
    for (std::size_t i = 0; i < log.size(); ++i) {
      const Access& a = log[i];
      if (a.write && a.block == block && a.offset == offset && (a.value & mask) == expected) {
        return static_cast<long>(i);
      }
    }
    return -1;
  }
  void clear() { log.clear(); }

  std::vector<Access> log;
  uint32_t old_value = 0;  // in a write hook: the register's value before the write

 private:
  struct BlockInfo {
    uintptr_t base;
    std::size_t size;
    std::string name;
  };
  const BlockInfo* find(uintptr_t a) const {
    for (const BlockInfo& b : blocks_) {
      if (a >= b.base && a < b.base + b.size) return &b;
    }
    return nullptr;
  }
  std::vector<BlockInfo> blocks_;
  std::map<uintptr_t, std::function<void(uint32_t)>> write_hooks_;
  std::map<uintptr_t, std::function<void()>> read_hooks_;
  static inline FakeBus* current_ = nullptr;
};

struct FakeReg {
  uint32_t value = 0;
  uint32_t read() const {
    if (FakeBus* b = FakeBus::current()) {
      b->run_read_hook(*this);
      b->record(*this, false, value);
    }
    return value;
  }
  void write(uint32_t v) {
    const uint32_t before = value;
    value = v;
    if (FakeBus* b = FakeBus::current()) {
      b->old_value = before;
      b->record(*this, true, v);
      b->run_write_hook(*this, v);
    }
  }
};
static_assert(sizeof(FakeReg) == 4);

inline void FakeBus::on_write(const FakeReg& r, std::function<void(uint32_t)> f) {
  write_hooks_[reinterpret_cast<uintptr_t>(&r)] = std::move(f);
}
inline void FakeBus::on_read(const FakeReg& r, std::function<void()> f) {
  read_hooks_[reinterpret_cast<uintptr_t>(&r)] = std::move(f);
}
inline void FakeBus::record(const FakeReg& r, bool write, uint32_t value) {
  const auto a = reinterpret_cast<uintptr_t>(&r);
  const BlockInfo* b = find(a);
  log.push_back({b ? b->name : "?", b ? static_cast<uint32_t>(a - b->base) : 0u, write, value});
}
inline void FakeBus::run_write_hook(const FakeReg& r, uint32_t value) {
  auto it = write_hooks_.find(reinterpret_cast<uintptr_t>(&r));
  if (it != write_hooks_.end()) it->second(value);
}
inline void FakeBus::run_read_hook(const FakeReg& r) {
  auto it = read_hooks_.find(reinterpret_cast<uintptr_t>(&r));
  if (it != read_hooks_.end()) it->second();
}

}  // namespace tjc::test
