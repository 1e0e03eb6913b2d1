// The F405's side of the parameter store's supervision (app/param_store_flow.hpp): the flash's
// worst case from the datasheet, and the IWDG setting that covers it however fast the LSI runs.
// Constexpr and checked at compile time: the figures below are the whole argument.
#pragma once

#include <cstdint>

#include "app/param_store_flow.hpp"
#include "hal/stm32f4/clock.hpp"

namespace tjc::board {

// DS8626 (STM32F405xx/407xx) rev. 9, table "Flash memory programming", x32 parallelism
// (PSIZE = 0b10, VDD 2.7..3.6 V): 128 KB sector erase 1 s typical, 2 s maximum; word program
// 16 us typical, 100 us maximum. The banks are 128 KB sectors (10 and 11).
inline constexpr uint32_t kSectorEraseMaxMs = 2000, kWordProgramMaxUs = 100;

// The flash driver bounds each BSY wait in polls of SR (hal/stm32f4/flash.hpp). At the fastest
// poll (kPollCyclesMin) the bound must be past the worst erase; at the slowest it lasts
// kPollCyclesMax / kPollCyclesMin times longer. The store's supervision covers that longest
// wait, so a hung erase ends in the driver's busy_timeout, which the host is told, and not in a
// watchdog reset.
inline constexpr uint32_t kFlashBusyBoundMs = kSectorEraseMaxMs * 11u / 10u;
inline constexpr uint32_t kFlashBusyLongestMs =
    kFlashBusyBoundMs * hal::stm32f4::kPollCyclesMax / hal::stm32f4::kPollCyclesMin;
inline constexpr app::StoreTiming kF405StoreTiming{.erase_max_ms = kFlashBusyLongestMs,
                                                   .program_max_us = kWordProgramMaxUs};
inline constexpr uint32_t kStoreSupervisionMs = app::store_supervision_ms(kF405StoreTiming);

// The LSI that clocks the IWDG is 17..47 kHz (DS8626, LSI oscillator characteristics): a setting
// gives its shortest timeout at 47 kHz and its longest at 17 kHz.
inline constexpr uint32_t kLsiMinHz = 17'000, kLsiMaxHz = 47'000;

struct IwdgSetting {
  uint32_t prescaler_code;  // divider 4 << code, code 0..6
  uint32_t reload;          // 0..4095: reload + 1 counts
};

// The timeout of a setting at an LSI frequency, rounded down.
constexpr uint32_t iwdg_timeout_ms(IwdgSetting s, uint32_t lsi_hz) noexcept {
  return static_cast<uint32_t>((uint64_t{4} << s.prescaler_code) * (s.reload + 1u) * 1000u /
                               lsi_hz);
}

// The finest setting whose timeout at the fastest LSI is at least `ms` (the longest, /256 and
// 4096 counts, 22 s at 47 kHz, if none is).
constexpr IwdgSetting iwdg_at_least_ms(uint32_t ms) noexcept {
  for (uint32_t code = 0; code <= 6; ++code) {
    const uint64_t per_count = uint64_t{1000} * (uint64_t{4} << code);  // ms * lsi_hz units
    const uint64_t counts = (uint64_t{ms} * kLsiMaxHz + per_count - 1u) / per_count;
    if (counts <= 4096u) return {code, counts == 0 ? 0u : static_cast<uint32_t>(counts - 1u)};
  }
  return {6, 4095};
}

inline constexpr IwdgSetting kStoreIwdg = iwdg_at_least_ms(kStoreSupervisionMs);
static_assert(iwdg_timeout_ms(kStoreIwdg, kLsiMaxHz) >= kStoreSupervisionMs,
              "the store's watchdog must outlast the worst erase at the fastest LSI");
static_assert(kStoreSupervisionMs >= 6600 && kStoreSupervisionMs < 6700,
              "the store's supervision: the driver's longest BSY wait + the record's words, "
              "+50 %, +50 ms");
static_assert(iwdg_timeout_ms(kStoreIwdg, kLsiMinHz) < 20'000,
              "at the slowest LSI a hung store still resets within 20 s");

// app::StoreWatchdog over the f4 Watchdog driver (hal/stm32f4/system.hpp).
template <class Watchdog>
class F4StoreWatchdog {
 public:
  F4StoreWatchdog(Watchdog& watchdog, IwdgSetting run) noexcept : w_(watchdog), run_(run) {}
  bool widen_to_at_least_ms(uint32_t ms) noexcept {
    const IwdgSetting s = iwdg_at_least_ms(ms);
    return w_.set_timeout(s.prescaler_code, s.reload);
  }
  bool restore_run_timeout() noexcept { return w_.set_timeout(run_.prescaler_code, run_.reload); }

 private:
  Watchdog& w_;
  IwdgSetting run_;
};

}  // namespace tjc::board
