// Flash sector erase and word programming for parameter storage (RM0090 3.6, 3.9). Sequences:
//   unlock:  KEYR = 0x45670123, KEYR = 0xCDEF89AB (only while CR.LOCK is set)
//   erase:   wait !BSY, clear SR errors, CR = SER | SNB | PSIZE x32, CR |= STRT, wait !BSY, check
//   SR program: wait !BSY, CR = PG | PSIZE x32, write each word, wait !BSY per word, check SR lock:
//   CR |= LOCK
// Memory writes go through `Memory` (write32/read32) so host tests see them; on the MCU it is a
// plain volatile store into the flash array. The F405 has one bank: code executing from flash
// stalls while an erase runs (up to 2 s for a 128 KiB sector), so erase only with the drive
// disabled (the parameter store's caller decides when).
#pragma once

#include <cstdint>
#include <span>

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
    *reinterpret_cast<volatile uint32_t*>(address) = value;
  }
  static uint32_t read32(uint32_t address) noexcept {
    return *reinterpret_cast<volatile const uint32_t*>(address);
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

  Flash& fl_;
  Memory mem_;
  uint32_t budget_;
};

}  // namespace tjc::hal::stm32f4
