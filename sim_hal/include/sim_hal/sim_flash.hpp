// A simulated sector flash (hal::SectorFlash) with the STM32F4's rules, that can lose power at
// any erase or program step. Host only (it owns its memory in a std::vector); header only.
//
// Rules enforced (as hal/flash.hpp states them):
// - erase_sector() sets the sector to 0xFF; program_word() needs a 4-byte aligned offset inside
//   the sector; a program that would need a 0 -> 1 change is refused with not_erased and changes
//   nothing. (STM32F4 silicon does not refuse it, it stores old & new; refusing is stricter and
//   makes a store bug visible.) Programming that only clears further bits is allowed, as on the F4
//   (no flash ECC).
//
// Power-loss model: every erase and every program is one numbered operation (operations()
// counts them from construction). cut_power_at(n, effect) makes operation n the one during which
// the supply fails; it then has `effect`, returns FlashStatus::power_lost, and every later call
// (reads too) returns power_lost without effect until power_on(). What the STM32F4 does when the
// supply drops below its brown-out level in the middle of an operation:
// - Sector erase: the erase pulses act on the whole sector at once, so an interrupted erase
//   leaves cells anywhere between programmed and erased: any bit that was 0 may now read 1, in no
//   particular order across the sector. Modelled as old | random mask (effect partial; the mask's
//   density, 1/16, 1/2 or 15/16, follows the seed, so "barely started" and "almost done" occur).
// - Word program: the bits being cleared (old & ~new) may each be cleared or not: old & ~subset,
//   with at least one bit left uncleared (effect partial), so the word is neither old nor new.
//   Bits never go 0 -> 1 in a program.
// - effect before: the operation had not started; completed: it finished and only its status
//   was lost (power failed right after).
// Not modelled: marginally erased or programmed cells that read differently from one read to the
// next (after a partial erase, a cell can flip later); the store's CRCs and commit word turn such
// a bank into "invalid", which the tests cover through the random partial patterns.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <utility>
#include <vector>

#include "hal/flash.hpp"

namespace tjc::sim {

enum class PowerCutEffect : uint8_t { before, partial, completed };

constexpr const char* to_string(PowerCutEffect e) {
  switch (e) {
    case PowerCutEffect::before:
      return "before";
    case PowerCutEffect::partial:
      return "partial";
    case PowerCutEffect::completed:
      return "completed";
  }
  return "unknown";
}

class SimFlash {
 public:
  // One sector per entry, sizes in bytes (multiples of 4); starts erased.
  explicit SimFlash(std::vector<uint32_t> sector_sizes) : sizes_(std::move(sector_sizes)) {
    uint32_t total = 0;
    for (const uint32_t s : sizes_) {
      bases_.push_back(total);
      total += s;
    }
    memory_.assign(total, hal::kFlashErasedByte);
    erases_.assign(sizes_.size(), 0);
  }

  // The STM32F405's 1 MiB: sectors 0..3 16 KiB, 4 64 KiB, 5..11 128 KiB.
  static SimFlash stm32f405() {
    return SimFlash({16384, 16384, 16384, 16384, 65536, 131072, 131072, 131072, 131072, 131072,
                     131072, 131072});
  }

  // ---- hal::SectorFlash ------------------------------------------------------------------------
  uint32_t sector_count() const { return static_cast<uint32_t>(sizes_.size()); }
  uint32_t sector_size(uint32_t sector) const {
    return sector < sizes_.size() ? sizes_[sector] : 0;
  }

  hal::FlashStatus erase_sector(uint32_t sector) {
    if (!powered_) return hal::FlashStatus::power_lost;
    if (sector >= sizes_.size()) return hal::FlashStatus::out_of_range;
    const std::span<uint8_t> s = raw(sector);
    ++erases_[sector];
    if (begin_operation()) {
      switch (cut_effect_) {
        case PowerCutEffect::before:
          break;
        case PowerCutEffect::partial: {
          // Density of bits that reached "erased": 1/16, 1/2 or 15/16 of them.
          const uint32_t density = cut_seed_ % 3;
          for (uint8_t& b : s) {
            uint8_t mask = 0;
            for (int bit = 0; bit < 8; ++bit) {
              const uint32_t r = next_random() & 15u;
              const bool set = density == 0 ? r == 0 : density == 1 ? r < 8 : r != 0;
              if (set) mask = static_cast<uint8_t>(mask | (1u << bit));
            }
            b = static_cast<uint8_t>(b | mask);
          }
          break;
        }
        case PowerCutEffect::completed:
          std::memset(s.data(), hal::kFlashErasedByte, s.size());
          break;
      }
      return hal::FlashStatus::power_lost;
    }
    std::memset(s.data(), hal::kFlashErasedByte, s.size());
    return hal::FlashStatus::ok;
  }

  hal::FlashStatus program_word(uint32_t sector, uint32_t offset, uint32_t word) {
    if (!powered_) return hal::FlashStatus::power_lost;
    if (sector >= sizes_.size() || offset >= sizes_[sector] ||
        sizes_[sector] - offset < hal::kFlashWordBytes) {
      return hal::FlashStatus::out_of_range;
    }
    if (offset % hal::kFlashWordBytes != 0) return hal::FlashStatus::misaligned;
    const uint32_t old = load(sector, offset);
    if ((~old & word) != 0) return hal::FlashStatus::not_erased;
    if (begin_operation()) {
      switch (cut_effect_) {
        case PowerCutEffect::before:
          break;
        case PowerCutEffect::partial: {
          const uint32_t to_clear = old & ~word;
          uint32_t cleared = to_clear & next_random();
          if (cleared == to_clear && to_clear != 0) {
            cleared &= ~(to_clear & (~to_clear + 1));  // leave the lowest such bit set
          }
          store(sector, offset, old & ~cleared);
          break;
        }
        case PowerCutEffect::completed:
          store(sector, offset, old & word);
          break;
      }
      return hal::FlashStatus::power_lost;
    }
    store(sector, offset, old & word);
    return hal::FlashStatus::ok;
  }

  hal::FlashStatus read(uint32_t sector, uint32_t offset, std::span<uint8_t> out) const {
    if (!powered_) return hal::FlashStatus::power_lost;
    if (sector >= sizes_.size() || offset > sizes_[sector] ||
        out.size() > sizes_[sector] - offset) {
      return hal::FlashStatus::out_of_range;
    }
    if (!out.empty()) std::memcpy(out.data(), memory_.data() + bases_[sector] + offset, out.size());
    return hal::FlashStatus::ok;
  }

  // ---- Power ----------------------------------------------------------------------------------
  // Operation `index` (as numbered by operations()) is cut with `effect`; `seed` picks the
  // partial pattern.
  void cut_power_at(uint64_t index, PowerCutEffect effect, uint32_t seed = 1) {
    cut_armed_ = true;
    cut_at_ = index;
    cut_effect_ = effect;
    cut_seed_ = seed;
    random_ = 0x9E37'79B9'7F4A'7C15ull ^ (uint64_t{seed} * 0xBF58'476D'1CE4'E5B9ull);
  }
  void disarm() { cut_armed_ = false; }
  // Power back: calls work again on whatever the cut left.
  void power_on() {
    powered_ = true;
    cut_armed_ = false;
  }
  bool powered() const { return powered_; }
  // Erase and program operations started so far (the cut one included).
  uint64_t operations() const { return operations_; }
  uint64_t erase_count(uint32_t sector) const { return erases_.at(sector); }

  // ---- Test access (no rules: to corrupt or inspect the array) -------------------------------
  std::span<uint8_t> raw(uint32_t sector) {
    return {memory_.data() + bases_.at(sector), sizes_.at(sector)};
  }
  std::span<const uint8_t> raw(uint32_t sector) const {
    return {memory_.data() + bases_.at(sector), sizes_.at(sector)};
  }

 private:
  // Counts the operation; true when it is the one the power fails in (power is then off).
  bool begin_operation() {
    const uint64_t n = operations_++;
    if (!cut_armed_ || n != cut_at_) return false;
    cut_armed_ = false;
    powered_ = false;
    return true;
  }
  uint32_t next_random() {  // splitmix64
    random_ += 0x9E37'79B9'7F4A'7C15ull;
    uint64_t z = random_;
    z = (z ^ (z >> 30)) * 0xBF58'476D'1CE4'E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D0'49BB'1331'11EBull;
    return static_cast<uint32_t>(z ^ (z >> 31));
  }
  uint32_t load(uint32_t sector, uint32_t offset) const {
    const uint8_t* p = memory_.data() + bases_[sector] + offset;
    return uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
  }
  void store(uint32_t sector, uint32_t offset, uint32_t v) {
    uint8_t* p = memory_.data() + bases_[sector] + offset;
    for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
  }

  std::vector<uint32_t> sizes_;
  std::vector<uint32_t> bases_;
  std::vector<uint8_t> memory_;
  std::vector<uint64_t> erases_;
  uint64_t operations_ = 0;
  bool powered_ = true;
  bool cut_armed_ = false;
  uint64_t cut_at_ = 0;
  PowerCutEffect cut_effect_ = PowerCutEffect::before;
  uint32_t cut_seed_ = 1;
  uint64_t random_ = 0;
};

static_assert(hal::SectorFlash<SimFlash>);

}  // namespace tjc::sim
