// Sector-erasable, word-programmable NOR flash (the STM32F4's embedded flash), as a C++20 concept.
// Used by the parameter store (firmware/storage); implemented by the STM32F4 flash driver
// (hal/stm32f4) and by the simulated flash that can lose power (sim_hal/sim_flash.hpp).
//
// The model (what every implementation must provide, and all the store relies on):
// - The device is a list of sectors, addressed as (sector index, byte offset in the sector).
//   Sectors may differ in size (STM32F405: 4 x 16 KiB, 1 x 64 KiB, 7 x 128 KiB).
// - erase_sector() sets every byte of one sector to 0xFF (kFlashErasedByte).
// - program_word() writes one 32-bit word at a 4-byte aligned offset, little-endian (the word's
//   low byte at `offset`). Programming can only clear bits (1 -> 0). The STM32F4 with x32
//   parallelism (PSIZE = 0b10, VDD 2.7..3.6 V) programs exactly one word per operation.
//   Programming a word whose new value needs a 0 -> 1 change is a caller error: an
//   implementation either reports FlashStatus::not_erased (the simulated flash does; a driver may
//   check by reading first) or, like the STM32F4 silicon, silently stores old & new. Programming
//   a value that only clears further bits ("over-programming") is allowed: the F4 has no flash
//   ECC, so the result is old & new.
// - read() copies bytes out; on the MCU the flash is memory mapped, so this is a memcpy.
// - Every call blocks until the operation is over (a 128 KiB sector erase takes 1..2 s on the
//   F405; a word program ~16 us). Call from the main loop only, never from the control tick, and
//   size the watchdog for the longest erase. While the F405 (single bank) erases or programs, any
//   fetch from flash stalls the CPU: interrupts served from flash are delayed too.
// - Power can fail during any erase or program: the sector or word is then in an undefined state
//   (see sim_hal/sim_flash.hpp for the model). Nothing here reports that: it is the store's
//   format that must survive it.
#pragma once

#include <concepts>
#include <cstdint>
#include <span>

namespace tjc::hal {

inline constexpr uint8_t kFlashErasedByte = 0xFF;
inline constexpr uint32_t kFlashErasedWord = 0xFFFF'FFFFu;
inline constexpr uint32_t kFlashWordBytes = 4;  // program granularity and alignment

enum class FlashStatus : uint8_t {
  ok,
  out_of_range,     // no such sector, or offset + length past the sector's end
  misaligned,       // program offset not a multiple of kFlashWordBytes (F4: PGAERR / PGPERR)
  not_erased,       // program needs a 0 -> 1 change: the word was not erased first
  write_protected,  // the sector is write protected, or the flash is locked (F4: WRPERR)
  hardware_error,   // any other controller error (F4: PGSERR, OPERR) or a busy timeout
  power_lost,       // simulation only: the supply failed before or during the operation
};

constexpr const char* to_string(FlashStatus s) {
  switch (s) {
    case FlashStatus::ok:
      return "ok";
    case FlashStatus::out_of_range:
      return "out_of_range";
    case FlashStatus::misaligned:
      return "misaligned";
    case FlashStatus::not_erased:
      return "not_erased";
    case FlashStatus::write_protected:
      return "write_protected";
    case FlashStatus::hardware_error:
      return "hardware_error";
    case FlashStatus::power_lost:
      return "power_lost";
  }
  return "unknown";
}

// sector_count(): number of sectors.
// sector_size(sector): its size in bytes (a multiple of kFlashWordBytes); 0 if no such sector.
// erase_sector(sector): every byte of the sector to 0xFF.
// program_word(sector, offset, word): program one aligned word (bits can only be cleared).
// read(sector, offset, out): copy out.size() bytes starting at offset.
template <class F>
concept SectorFlash = requires(F& f, const F& cf, uint32_t sector, uint32_t offset, uint32_t word,
                               std::span<uint8_t> out) {
  { cf.sector_count() } -> std::same_as<uint32_t>;
  { cf.sector_size(sector) } -> std::same_as<uint32_t>;
  { f.erase_sector(sector) } -> std::same_as<FlashStatus>;
  { f.program_word(sector, offset, word) } -> std::same_as<FlashStatus>;
  { cf.read(sector, offset, out) } -> std::same_as<FlashStatus>;
};

}  // namespace tjc::hal
