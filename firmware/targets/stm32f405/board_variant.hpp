// Which of the two joint images this is: the real board's (tjc_joint_stm32f405, what `--target
// flash` writes) or its QEMU self-test variant (tjc_joint_stm32f405_qemu, never flashed: the
// CMakeLists define TJC_QEMU_SELFTEST for it). The only place the preprocessor tells them apart;
// what QEMU 7.2 forces to differ (docs/FIRMWARE.md, "Run in QEMU") is chosen from kQemu at
// compile time: here, in board.hpp (the tick counter, the encoder's timer), in selftest.hpp (the
// self-test's hooks) and in the board main's control tick source (TIM3 or SysTick).
#pragma once

#include <cstdint>

#include "cortex_m.hpp"
#include "hal/stm32f4/clock.hpp"

namespace tjc::board {

#if defined(TJC_QEMU_SELFTEST)
inline constexpr bool kQemu = true;
#else
inline constexpr bool kQemu = false;
#endif

// The input clock of TIM2-5: QEMU clocks them at 1 GHz, whatever RCC says.
inline uint32_t apb1_timer_clock_hz(const hal::stm32f4::ClockResult& clock) noexcept {
  return kQemu ? 1'000'000'000u : clock.tim_apb1_hz;
}

// The main loop's wait for the next interrupt. Busy under QEMU, not WFI: under -icount QEMU 7.2
// loses every other timer interrupt that should wake the CPU (2 ms between ticks: the TIM5 clock
// saw each as an overrun).
inline void wait_for_interrupt() noexcept {
  if constexpr (kQemu) {
    target::busy_256_instructions();
  } else {
    target::wait_for_interrupt();
  }
}

}  // namespace tjc::board
