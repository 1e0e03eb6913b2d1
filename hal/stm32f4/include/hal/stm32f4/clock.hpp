// The clock tree: 168 MHz SYSCLK from the HSE crystal through the main PLL (RM0090 6.2, 7.3),
// with every wait bounded. Where the crystal or the PLL does not come up (a broken board, or QEMU,
// whose RCC is a stub that never sets HSERDY/PLLRDY) the MCU stays on the 16 MHz HSI and the
// result says why, so the caller can report it and derive its timer settings from what runs.
#pragma once

#include <cstdint>

#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

struct ClockConfig {
  uint32_t hse_hz = 8'000'000;     // board crystal; PLLM = hse / 1 MHz (1 MHz PLL input)
  bool hse_bypass = false;         // external clock instead of a crystal
  uint32_t ready_budget = 50'000;  // polls per wait (~6 ms at 16 MHz HSI, HSE needs <= 2 ms)
};

enum class ClockSource : uint8_t { hsi = 0, pll_hse = 1 };
enum class ClockFailure : uint8_t {
  none = 0,
  hse_timeout = 1,
  pll_timeout = 2,
  switch_timeout = 3
};

struct ClockResult {
  ClockSource source = ClockSource::hsi;
  ClockFailure failure = ClockFailure::none;
  uint32_t sysclk_hz = 16'000'000;
  uint32_t hclk_hz = 16'000'000;
  uint32_t pclk1_hz = 16'000'000;
  uint32_t pclk2_hz = 16'000'000;
  // Timer kernel clocks: x2 of PCLK when the APB prescaler is not 1 (RM0090 7.2).
  uint32_t tim_apb1_hz = 16'000'000;
  uint32_t tim_apb2_hz = 16'000'000;
};

inline constexpr uint32_t kSysclkHz = 168'000'000;
inline constexpr uint32_t kFlashLatency168MHz = 5;  // 2.7-3.6 V (RM0090 table 10)

// Back to the HSI with the PLL and HSE off (the reset state of the clock tree). Bus prescalers
// are returned to /1 so the result's frequencies are right.
template <class Rcc>
void fall_back_to_hsi(Rcc& rcc) noexcept {
  set_bits(rcc.CR, rcc::kCrHsiOn);
  (void)wait_bits(rcc.CR, rcc::kCrHsiRdy, rcc::kCrHsiRdy, 50'000);
  modify(rcc.CFGR, rcc::kCfgrSwMask, rcc::kCfgrSwHsi);
  (void)wait_bits(rcc.CFGR, rcc::kCfgrSwsMask, rcc::kCfgrSwsHsi, 50'000);
  modify(rcc.CFGR, rcc::kCfgrHpreMask | rcc::kCfgrPpre1Mask | rcc::kCfgrPpre2Mask, 0);
  clear_bits(rcc.CR, rcc::kCrPllOn | rcc::kCrHseOn | rcc::kCrHseByp);
}

// HSE -> PLL (M = hse/1 MHz, N = 336, P = 2, Q = 7: 168 MHz SYSCLK, 48 MHz for USB/SDIO),
// AHB /1, APB1 /4 (42 MHz), APB2 /2 (84 MHz), flash 5 wait states with prefetch and caches.
template <class Rcc, class Flash, class Pwr>
ClockResult configure_clock_168mhz(Rcc& rcc, Flash& fl, Pwr& pwr, const ClockConfig& c) noexcept {
  ClockResult r;
  // Voltage scale 1 is required above 144 MHz (RM0090 5.1.4); PWR needs its clock first.
  set_bits(rcc.APB1ENR, rcc::kApb1Pwr);
  set_bits(pwr.CR, pwr::kCrVos);

  set_bits(rcc.CR, rcc::kCrHseOn | (c.hse_bypass ? rcc::kCrHseByp : 0u));
  if (!wait_bits(rcc.CR, rcc::kCrHseRdy, rcc::kCrHseRdy, c.ready_budget)) {
    fall_back_to_hsi(rcc);
    r.failure = ClockFailure::hse_timeout;
    return r;
  }
  // The PLL may only be configured while off.
  clear_bits(rcc.CR, rcc::kCrPllOn);
  const uint32_t m = c.hse_hz / 1'000'000u;
  rcc.PLLCFGR.write(rcc::pllcfgr(m, 336, 2, 7) | rcc::kPllcfgrSrcHse);
  set_bits(rcc.CR, rcc::kCrPllOn);
  if (!wait_bits(rcc.CR, rcc::kCrPllRdy, rcc::kCrPllRdy, c.ready_budget)) {
    fall_back_to_hsi(rcc);
    r.failure = ClockFailure::pll_timeout;
    return r;
  }
  // More wait states before the faster clock (RM0090 3.5.1), read back to be sure they apply.
  fl.ACR.write(kFlashLatency168MHz | flash::kAcrPrften | flash::kAcrIcen | flash::kAcrDcen);
  if ((fl.ACR.read() & flash::kAcrLatencyMask) != kFlashLatency168MHz) {
    fall_back_to_hsi(rcc);
    r.failure = ClockFailure::switch_timeout;
    return r;
  }
  modify(rcc.CFGR, rcc::kCfgrHpreMask | rcc::kCfgrPpre1Mask | rcc::kCfgrPpre2Mask,
         rcc::kCfgrPpre1Div4 | rcc::kCfgrPpre2Div2);
  modify(rcc.CFGR, rcc::kCfgrSwMask, rcc::kCfgrSwPll);
  if (!wait_bits(rcc.CFGR, rcc::kCfgrSwsMask, rcc::kCfgrSwsPll, c.ready_budget)) {
    fall_back_to_hsi(rcc);
    r.failure = ClockFailure::switch_timeout;
    return r;
  }
  r.source = ClockSource::pll_hse;
  r.sysclk_hz = r.hclk_hz = kSysclkHz;
  r.pclk1_hz = kSysclkHz / 4;
  r.pclk2_hz = kSysclkHz / 2;
  r.tim_apb1_hz = 2 * r.pclk1_hz;
  r.tim_apb2_hz = 2 * r.pclk2_hz;
  return r;
}

// GPIO pin setup (RM0090 8.3): mode, alternate function, push-pull, high speed.
template <class Gpio>
void configure_pin(Gpio& g, uint32_t pin, gpio::Mode mode, uint32_t af = 0) noexcept {
  const uint32_t shift2 = 2u * pin;
  if (mode == gpio::Mode::alternate) {
    auto& afr = g.AFR[pin / 8u];
    const uint32_t shift4 = 4u * (pin % 8u);
    modify(afr, 0xFu << shift4, (af & 0xFu) << shift4);
  }
  modify(g.OSPEEDR, 0x3u << shift2, 0x2u << shift2);
  modify(g.MODER, 0x3u << shift2, static_cast<uint32_t>(mode) << shift2);
}

}  // namespace tjc::hal::stm32f4
