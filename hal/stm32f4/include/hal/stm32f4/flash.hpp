// Flash sector erase and word programming for parameter storage (RM0090 3.6, 3.9). Sequences:
//   unlock:  KEYR = 0x45670123, KEYR = 0xCDEF89AB (only while CR.LOCK is set)
//   erase:   wait !BSY, clear SR errors, CR = SER | SNB | PSIZE x32, CR |= STRT, wait !BSY, check
//   SR program: wait !BSY, CR = PG | PSIZE x32, write each word, wait !BSY per word, check SR lock:
//   CR |= LOCK
// Memory writes go through `Memory` (write32/read32) so host tests see them; on the MCU it is a
// plain volatile store into the flash array. The F405 has one bank: code executing from flash
// stalls while an erase runs (up to 2 s for a 128 KiB sector), so erase only with the drive
// disabled (the parameter store's caller decides when).
// After an erase or a program the ART caches are reset (RM0090 3.5.2, only while disabled): the
// D-cache may still hold the old content of the lines just changed, and a read back would see it.
// F4SectorFlash (below) is the driver as a hal::SectorFlash, what the parameter store uses.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>

#include "hal/flash.hpp"
#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

enum class FlashStatus : uint8_t { ok, busy_timeout, locked, bad_sector, bad_address, error };

// Sector start addresses of the 1 MiB part: 4 x 16 KiB, 1 x 64 KiB, 7 x 128 KiB.
constexpr uint32_t flash_sector_address(uint32_t sector) {
  if (sector < 4) return addr::kFlashBase + sector * 0x4000u;
  if (sector == 4) return addr::kFlashBase + 0x1'0000u;
  return addr::kFlashBase + 0x2'0000u * (sector - 4u);
}
constexpr uint32_t flash_sector_size(uint32_t sector) {
  return sector < 4 ? 0x4000u : (sector == 4 ? 0x1'0000u : 0x2'0000u);
}
inline constexpr uint32_t kFlashSectors = 12;

struct MmioMemory {
  static void write32(uint32_t address, uint32_t value) noexcept {
    // NOLINTNEXTLINE(performance-no-int-to-ptr): flash and its controller are memory-mapped
    *reinterpret_cast<volatile uint32_t*>(address) = value;
  }
  static uint32_t read32(uint32_t address) noexcept {
    // NOLINTNEXTLINE(performance-no-int-to-ptr)
    return *reinterpret_cast<volatile const uint32_t*>(address);
  }
  static void copy(uint32_t address, std::span<uint8_t> out) noexcept {
    // NOLINTNEXTLINE(performance-no-int-to-ptr): flash is memory-mapped (the MmioMemory above)
    std::memcpy(out.data(), reinterpret_cast<const void*>(static_cast<uintptr_t>(address)),
                out.size());
  }
};

template <class Flash, class Memory = MmioMemory>
class FlashSectors {
 public:
  explicit FlashSectors(Flash& fl, Memory mem = {}, uint32_t busy_budget = 20'000'000) noexcept
      : fl_(fl), mem_(mem), budget_(busy_budget) {}

  FlashStatus unlock() noexcept {
    if ((fl_.CR.read() & flash::kCrLock) == 0) return FlashStatus::ok;
    fl_.KEYR.write(flash::kKey1);
    fl_.KEYR.write(flash::kKey2);
    return (fl_.CR.read() & flash::kCrLock) == 0 ? FlashStatus::ok : FlashStatus::locked;
  }
  void lock() noexcept { set_bits(fl_.CR, flash::kCrLock); }

  FlashStatus erase_sector(uint32_t sector) noexcept {
    if (sector >= kFlashSectors) return FlashStatus::bad_sector;
    if ((fl_.CR.read() & flash::kCrLock) != 0) return FlashStatus::locked;
    if (!wait_idle()) return FlashStatus::busy_timeout;
    fl_.SR.write(flash::kSrErrors | flash::kSrEop);  // rc_w1
    fl_.CR.write(flash::kCrSer | (sector << flash::kCrSnbShift) | flash::kCrPsizeX32);
    fl_.CR.write(fl_.CR.read() | flash::kCrStrt);
    const bool idle = wait_idle();
    fl_.CR.write(fl_.CR.read() & ~(flash::kCrSer | flash::kCrSnbMask));
    flush_caches(flash::kAcrIcen | flash::kAcrDcen);
    if (!idle) return FlashStatus::busy_timeout;
    return (fl_.SR.read() & flash::kSrErrors) != 0 ? FlashStatus::error : FlashStatus::ok;
  }

  // Programs words at a 4-byte aligned address inside the flash (x32 parallelism: VDD 2.7-3.6 V).
  FlashStatus program(uint32_t address, std::span<const uint32_t> words) noexcept {
    if ((address & 3u) != 0 || address < addr::kFlashBase ||
        address + 4u * words.size() > addr::kFlashBase + 0x10'0000u) {
      return FlashStatus::bad_address;
    }
    if ((fl_.CR.read() & flash::kCrLock) != 0) return FlashStatus::locked;
    if (!wait_idle()) return FlashStatus::busy_timeout;
    fl_.SR.write(flash::kSrErrors | flash::kSrEop);
    fl_.CR.write(flash::kCrPg | flash::kCrPsizeX32);
    FlashStatus s = FlashStatus::ok;
    for (std::size_t i = 0; i < words.size(); ++i) {
      mem_.write32(address + 4u * static_cast<uint32_t>(i), words[i]);
      if (!wait_idle()) {
        s = FlashStatus::busy_timeout;
        break;
      }
      if ((fl_.SR.read() & flash::kSrErrors) != 0) {
        s = FlashStatus::error;
        break;
      }
    }
    fl_.CR.write(fl_.CR.read() & ~flash::kCrPg);
    flush_caches(flash::kAcrDcen);
    if (s == FlashStatus::ok) {  // read back
      for (std::size_t i = 0; i < words.size(); ++i) {
        if (mem_.read32(address + 4u * static_cast<uint32_t>(i)) != words[i]) {
          return FlashStatus::error;
        }
      }
    }
    return s;
  }

 private:
  bool wait_idle() noexcept { return wait_bits(fl_.SR, flash::kSrBsy, 0, budget_); }

  // `enables`: kAcrIcen and/or kAcrDcen. Disable, reset, release the reset, restore ACR.
  void flush_caches(uint32_t enables) noexcept {
    const uint32_t acr = fl_.ACR.read();
    const uint32_t off = acr & ~enables;
    const uint32_t reset = ((enables & flash::kAcrIcen) != 0 ? flash::kAcrIcrst : 0u) |
                           ((enables & flash::kAcrDcen) != 0 ? flash::kAcrDcrst : 0u);
    fl_.ACR.write(off);
    fl_.ACR.write(off | reset);
    fl_.ACR.write(off);
    fl_.ACR.write(acr);
  }

  Flash& fl_;
  Memory mem_;
  uint32_t budget_;
};

// The F405's flash as a hal::SectorFlash: 12 sectors (4 x 16 KiB, 1 x 64 KiB, 7 x 128 KiB from
// 0x0800'0000), offsets inside a sector, hal::FlashStatus codes. Each erase or program unlocks
// the controller and locks it again, so between stores a stray write cannot program the flash.
// program_word() reads the word first and refuses a 0 -> 1 change (not_erased) instead of letting
// the silicon store old & new. `busy_budget` bounds every BSY wait in polls of SR: size it for the
// worst sector erase (2 s for 128 KiB) at the CPU clock, and below the watchdog's timeout.
template <class Flash, class Memory = MmioMemory>
class F4SectorFlash {
 public:
  explicit F4SectorFlash(Flash& fl, Memory mem = {}, uint32_t busy_budget = 20'000'000) noexcept
      : fl_(fl), mem_(mem), sectors_(fl, mem, busy_budget) {}

  uint32_t sector_count() const noexcept { return kFlashSectors; }
  uint32_t sector_size(uint32_t sector) const noexcept {
    return sector < kFlashSectors ? flash_sector_size(sector) : 0u;
  }

  hal::FlashStatus erase_sector(uint32_t sector) noexcept {
    if (sector >= kFlashSectors) return hal::FlashStatus::out_of_range;
    if (sectors_.unlock() != FlashStatus::ok) return hal::FlashStatus::write_protected;
    const FlashStatus s = sectors_.erase_sector(sector);
    sectors_.lock();
    return map(s);
  }

  hal::FlashStatus program_word(uint32_t sector, uint32_t offset, uint32_t word) noexcept {
    if (sector >= kFlashSectors || offset >= flash_sector_size(sector) ||
        flash_sector_size(sector) - offset < hal::kFlashWordBytes) {
      return hal::FlashStatus::out_of_range;
    }
    if (offset % hal::kFlashWordBytes != 0) return hal::FlashStatus::misaligned;
    const uint32_t address = flash_sector_address(sector) + offset;
    if ((~mem_.read32(address) & word) != 0) return hal::FlashStatus::not_erased;
    if (sectors_.unlock() != FlashStatus::ok) return hal::FlashStatus::write_protected;
    const uint32_t words[1] = {word};
    const FlashStatus s = sectors_.program(address, words);
    sectors_.lock();
    return map(s);
  }

  hal::FlashStatus read(uint32_t sector, uint32_t offset, std::span<uint8_t> out) const noexcept {
    if (sector >= kFlashSectors || offset > flash_sector_size(sector) ||
        out.size() > flash_sector_size(sector) - offset) {
      return hal::FlashStatus::out_of_range;
    }
    if (!out.empty()) mem_.copy(flash_sector_address(sector) + offset, out);
    return hal::FlashStatus::ok;
  }

  // The driver's status as the concept's; `error` by the SR flags the operation left.
  hal::FlashStatus map(FlashStatus s) const noexcept {
    switch (s) {
      case FlashStatus::ok:
        return hal::FlashStatus::ok;
      case FlashStatus::busy_timeout:
        return hal::FlashStatus::hardware_error;
      case FlashStatus::locked:
        return hal::FlashStatus::write_protected;
      case FlashStatus::bad_sector:
      case FlashStatus::bad_address:
        return hal::FlashStatus::out_of_range;
      case FlashStatus::error:
        break;
    }
    const uint32_t sr = fl_.SR.read();
    if ((sr & flash::kSrWrperr) != 0) return hal::FlashStatus::write_protected;
    if ((sr & (flash::kSrPgaerr | flash::kSrPgperr)) != 0) return hal::FlashStatus::misaligned;
    return hal::FlashStatus::hardware_error;  // PGSERR, OPERR, or the read back differed
  }

 private:
  Flash& fl_;
  Memory mem_;
  FlashSectors<Flash, Memory> sectors_;
};

static_assert(hal::SectorFlash<F4SectorFlash<FlashBlock<MmioReg>>>);

// The brown-out reset at level 3 (VDD 2.70 V, DS8626 BOR thresholds): below it the MCU is held in
// reset, where 5 wait states at 168 MHz and x32 flash programming need VDD >= 2.7 V, and the
// parameter store's power-loss model (a store ends or the MCU resets) holds. As shipped the BOR is
// off (POR/PDR at ~1.8 V only). The option byte sequence of RM0090 3.6.6: wait !BSY, OPTKEYR keys
// (OPTLOCK clears), the new BOR_LEV in OPTCR, OPTSTRT, wait !BSY, OPTLOCK. Only when BOR_LEV is
// not already level 3: every boot calls it, the option bytes are written once in a board's life.
// The other option bits (read protection, write protection, watchdog) are written back as read.
enum class OptionStatus : uint8_t { already_set, programmed, locked, busy_timeout, error };
template <class Flash>
OptionStatus program_bor_level3(Flash& fl, uint32_t busy_budget) noexcept {
  if ((fl.OPTCR.read() & flash::kOptcrBorLevMask) == flash::kOptcrBorLevel3) {
    return OptionStatus::already_set;
  }
  if (!wait_bits(fl.SR, flash::kSrBsy, 0, busy_budget)) return OptionStatus::busy_timeout;
  if ((fl.OPTCR.read() & flash::kOptcrOptlock) != 0) {
    fl.OPTKEYR.write(flash::kOptKey1);
    fl.OPTKEYR.write(flash::kOptKey2);
    if ((fl.OPTCR.read() & flash::kOptcrOptlock) != 0) return OptionStatus::locked;
  }
  fl.SR.write(flash::kSrErrors | flash::kSrEop);  // rc_w1
  modify(fl.OPTCR, flash::kOptcrBorLevMask, flash::kOptcrBorLevel3);
  set_bits(fl.OPTCR, flash::kOptcrOptstrt);
  const bool idle = wait_bits(fl.SR, flash::kSrBsy, 0, busy_budget);
  set_bits(fl.OPTCR, flash::kOptcrOptlock);
  if (!idle) return OptionStatus::busy_timeout;
  if ((fl.SR.read() & flash::kSrErrors) != 0) return OptionStatus::error;
  return (fl.OPTCR.read() & flash::kOptcrBorLevMask) == flash::kOptcrBorLevel3
             ? OptionStatus::programmed
             : OptionStatus::error;
}
constexpr const char* to_string(OptionStatus s) noexcept {
  switch (s) {
    case OptionStatus::already_set:
      return "already_set";
    case OptionStatus::programmed:
      return "programmed";
    case OptionStatus::locked:
      return "locked";
    case OptionStatus::busy_timeout:
      return "busy_timeout";
    case OptionStatus::error:
      return "error";
  }
  return "unknown";
}

}  // namespace tjc::hal::stm32f4
