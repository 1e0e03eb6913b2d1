// The clock tree: 168 MHz SYSCLK from the HSE crystal through the main PLL (RM0090 6.2, 7.3),
// with every wait bounded. Where the crystal or the PLL does not come up (a broken board, or QEMU,
// whose RCC is a stub that never sets HSERDY/PLLRDY) the MCU stays on the 16 MHz HSI and the
// result says why, so the caller can report it and derive its timer settings from what runs.
#pragma once

#include <cstdint>

#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// A wait_bits poll is a 7-instruction loop (load, mask, compare, count, two branches): >= 7 CPU
// cycles, ~12 with the pipeline refills of its taken branches and the bus access, <= ~14 with the
// flash wait states; the wall time of a bound is budget x cycles / f_CPU. Bench-checked numbers go
// in docs/FIRMWARE.md ("Bring-up checklist").
inline constexpr uint32_t kPollCyclesMin = 7, kPollCyclesTypical = 12, kPollCyclesMax = 14;

struct ClockConfig {
  uint32_t hse_hz = 8'000'000;  // board crystal: 4..26 MHz, a multiple of 1 MHz (plan_pll)
  bool hse_bypass = false;      // external clock instead of a crystal (1..50 MHz)
  // Polls per wait, run on the 16 MHz HSI: 50,000 x 12 cycles = ~37 ms (>= 22 ms), 18x the
  // crystal's typical 2 ms start-up (DS8626 t_SU(HSE)). The watchdog is not running yet.
  uint32_t ready_budget = 50'000;
  uint32_t hse_tolerance_ppm = 100;  // the crystal's: initial + temperature + ageing (board part)
};

enum class ClockSource : uint8_t { hsi = 0, pll_hse = 1 };
enum class ClockFailure : uint8_t {
  none = 0,
  hse_timeout = 1,
  pll_timeout = 2,
  switch_timeout = 3,
  bad_crystal = 4,  // hse_hz gives no valid PLL input or VCO frequency (plan_pll): HSE untouched
};

// DS8626 (HSI oscillator characteristics): factory-trimmed +-1 % at 25 degC, -8 %..+4.5 % over
// -40..105 degC. The 25 degC figure, the kindest, is what a consumer gets here.
inline constexpr uint32_t kHsiTolerancePpm = 10'000;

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
  // How far the running clock may be off its nominal frequency: the CAN bit timing needs it.
  uint32_t tolerance_ppm = kHsiTolerancePpm;
};

inline constexpr uint32_t kSysclkHz = 168'000'000;
inline constexpr uint32_t kFlashLatency168MHz = 5;  // 2.7-3.6 V (RM0090 table 10)

// The main PLL for 168 MHz SYSCLK and 48 MHz USB/SDIO from the HSE (RM0090 7.3.2 RCC_PLLCFGR):
// PLLM 2..63 with the VCO input f_HSE / M in 1..2 MHz (2 MHz recommended: less PLL jitter), the
// VCO output input x N (N 50..432) in 100..432 MHz, here 336 MHz, P = 2, Q = 7. A crystal that is
// a multiple of 2 MHz gets the 2 MHz input, any other whole MHz the 1 MHz one; the rest (and
// crystals outside DS8626's 4..26 MHz, 1..50 MHz for an external clock) has no plan.
struct PllPlan {
  bool valid = false;
  uint32_t m = 0, n = 0, p = 2, q = 7;
  uint32_t vco_in_hz = 0, vco_out_hz = 0;
};
constexpr PllPlan plan_pll(uint32_t hse_hz, bool bypass = false) {
  PllPlan p;
  const uint32_t lo = bypass ? 1'000'000u : 4'000'000u, hi = bypass ? 50'000'000u : 26'000'000u;
  if (hse_hz < lo || hse_hz > hi) return p;
  const uint32_t in = hse_hz % 2'000'000u == 0 && hse_hz >= 4'000'000u ? 2'000'000u : 1'000'000u;
  if (hse_hz % in != 0) return p;
  p.m = hse_hz / in;
  p.vco_out_hz = 2u * kSysclkHz;
  p.n = p.vco_out_hz / in;
  p.vco_in_hz = in;
  p.valid = p.m >= 2 && p.m <= 63 && p.n >= 50 && p.n <= 432 && p.vco_out_hz >= 100'000'000u &&
            p.vco_out_hz <= 432'000'000u && p.vco_out_hz / p.p == kSysclkHz &&
            p.vco_out_hz / p.q == 48'000'000u;
  return p;
}

// Back to the HSI with the PLL, the HSE and its clock security system off (the reset state of the
// clock tree). Bus prescalers are returned to /1 so the result's frequencies are right.
template <class Rcc>
void fall_back_to_hsi(Rcc& rcc) noexcept {
  set_bits(rcc.CR, rcc::kCrHsiOn);
  (void)wait_bits(rcc.CR, rcc::kCrHsiRdy, rcc::kCrHsiRdy, 50'000);
  modify(rcc.CFGR, rcc::kCfgrSwMask, rcc::kCfgrSwHsi);
  (void)wait_bits(rcc.CFGR, rcc::kCfgrSwsMask, rcc::kCfgrSwsHsi, 50'000);
  modify(rcc.CFGR, rcc::kCfgrHpreMask | rcc::kCfgrPpre1Mask | rcc::kCfgrPpre2Mask, 0);
  clear_bits(rcc.CR, rcc::kCrPllOn | rcc::kCrCssOn | rcc::kCrHseOn | rcc::kCrHseByp);
}

// HSE -> PLL (plan_pll: 2 MHz input, 336 MHz VCO, 168 MHz SYSCLK, 48 MHz for USB/SDIO), AHB /1,
// APB1 /4 (42 MHz), APB2 /2 (84 MHz), flash 5 wait states with prefetch and caches. The clock
// security system is on from HSERDY (RM0090 7.2.7): if the crystal stops later, the MCU switches
// to the HSI and raises the NMI (the board's handler turns the drive off and resets).
template <class Rcc, class Flash, class Pwr>
ClockResult configure_clock_168mhz(Rcc& rcc, Flash& fl, Pwr& pwr, const ClockConfig& c) noexcept {
  ClockResult r;
  const PllPlan pll = plan_pll(c.hse_hz, c.hse_bypass);
  if (!pll.valid) {
    r.failure = ClockFailure::bad_crystal;
    return r;
  }
  // Voltage scale 1 is required above 144 MHz (RM0090 5.1.4); PWR needs its clock first.
  set_bits(rcc.APB1ENR, rcc::kApb1Pwr);
  set_bits(pwr.CR, pwr::kCrVos);

  set_bits(rcc.CR, rcc::kCrHseOn | (c.hse_bypass ? rcc::kCrHseByp : 0u));
  if (!wait_bits(rcc.CR, rcc::kCrHseRdy, rcc::kCrHseRdy, c.ready_budget)) {
    fall_back_to_hsi(rcc);
    r.failure = ClockFailure::hse_timeout;
    return r;
  }
  set_bits(rcc.CR, rcc::kCrCssOn);
  // The PLL may only be configured while off.
  clear_bits(rcc.CR, rcc::kCrPllOn);
  rcc.PLLCFGR.write(rcc::pllcfgr(pll.m, pll.n, pll.p, pll.q) | rcc::kPllcfgrSrcHse);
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
  r.tolerance_ppm = c.hse_tolerance_ppm;
  return r;
}

// The clock security system's NMI (RM0090 7.2.7, 7.3.3 RCC_CIR): CSSF set, cleared by CSSC. The
// MCU is on the HSI by then, with the HSE and the PLL off.
template <class Rcc>
bool clear_css_interrupt(Rcc& rcc) noexcept {
  const bool css = (rcc.CIR.read() & rcc::kCirCssf) != 0;
  rcc.CIR.write(rcc::kCirCssc);
  return css;
}

constexpr const char* clock_failure_name(ClockFailure f) noexcept {
  switch (f) {
    case ClockFailure::none:
      return "none";
    case ClockFailure::hse_timeout:
      return "hse_timeout";
    case ClockFailure::pll_timeout:
      return "pll_timeout";
    case ClockFailure::switch_timeout:
      return "switch_timeout";
    case ClockFailure::bad_crystal:
      return "bad_crystal";
  }
  return "unknown";
}

// GPIO pin setup (RM0090 8.3): alternate function, pull, high speed, then the mode, last: the pin
// drives nothing until everything else is set. An output's level is set first (`initial_high`,
// through BSRR), so it never shows the reset ODR's low (a chip select would select).
template <class Gpio>
void configure_pin(Gpio& g, uint32_t pin, gpio::Mode mode, uint32_t af = 0,
                   gpio::Pull pull = gpio::Pull::none, bool initial_high = false) noexcept {
  const uint32_t shift2 = 2u * pin;
  if (mode == gpio::Mode::alternate) {
    auto& afr = g.AFR[pin / 8u];
    const uint32_t shift4 = 4u * (pin % 8u);
    modify(afr, 0xFu << shift4, (af & 0xFu) << shift4);
  }
  if (mode == gpio::Mode::output) g.BSRR.write(initial_high ? 1u << pin : 1u << (pin + 16u));
  modify(g.PUPDR, 0x3u << shift2, static_cast<uint32_t>(pull) << shift2);
  modify(g.OSPEEDR, 0x3u << shift2, 0x2u << shift2);
  modify(g.MODER, 0x3u << shift2, static_cast<uint32_t>(mode) << shift2);
}

// Peripherals stopped while a debugger halts the core (RM0090 38.16.4/38.16.5 DBGMCU_APBx_FZ):
// TIM1, the amplifier's set value: with DBG_TIM1_STOP its outputs are disabled as if MOE were
// cleared (RM0090 17.3.20, debug mode), so a halt no longer keeps the amplifier at its last duty
// (the set value line is released; the enable line, a GPIO, stays: docs/FIRMWARE.md). Also the
// control tick (TIM3) and the microsecond clock (TIM5), so the joint's timing checks see no gap,
// CAN1, and both watchdogs (a halt would otherwise reset the MCU under the debugger). Not the
// motor encoder's timer: frozen, it would miss the edges of a motion during the halt.
template <class Dbgmcu>
void freeze_on_debug_halt(Dbgmcu& d) noexcept {
  set_bits(d.APB1_FZ, dbgmcu::kApb1Tim3 | dbgmcu::kApb1Tim5 | dbgmcu::kApb1Wwdg |
                          dbgmcu::kApb1Iwdg | dbgmcu::kApb1Can1);
  set_bits(d.APB2_FZ, dbgmcu::kApb2Tim1);
}

}  // namespace tjc::hal::stm32f4
