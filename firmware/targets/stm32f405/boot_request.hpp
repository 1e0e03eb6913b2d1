// "Stay in the bootloader" across a software reset (update_command enter_bootloader): one word at
// the top of SRAM (tjc_boot_request, defined by stm32f405_app.ld and stm32f405_boot.ld), outside
// every section, so neither image's startup initialises it. The application writes the magic and
// resets; the bootloader reads and clears it first thing. At power-on the word holds whatever the
// SRAM came up with: 1 in 2^32 that it reads as a request, which costs an update_command reset.
#pragma once

#include <cstdint>

extern "C" uint32_t tjc_boot_request;  // the linker's: an address, not an object it allocated

namespace tjc::board {

inline constexpr uint32_t kBootRequestMagic = 0xB007'10ADu;

inline volatile uint32_t& boot_request_word() noexcept {
  return *static_cast<volatile uint32_t*>(&tjc_boot_request);
}
inline void request_bootloader() noexcept {
  boot_request_word() = kBootRequestMagic;
}
// True once per request; clears it.
inline bool take_boot_request() noexcept {
  const bool asked = boot_request_word() == kBootRequestMagic;
  boot_request_word() = 0;
  return asked;
}

}  // namespace tjc::board
