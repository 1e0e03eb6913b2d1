// The control interrupt from SysTick, for the images that run under QEMU's netduinoplus2.
// QEMU 7.2's STM32 timer model cannot make a periodic interrupt: hw/timer/stm32f2xx_timer.c arms
// its QEMU timer at `now + hit_time` where hit_time is already an absolute time, so after the
// first update the interval is a function of the elapsed time (measured: 6.75 ms for a 1 ms
// setting), and CNT never wraps at ARR. SysTick is modelled correctly (ARMv7-M core timer). The
// real image keeps the TIM3 update interrupt (hal/stm32f4 ControlTimerDriver, host-tested).
// hal::ControlTimer. The board calls on_interrupt() from SysTick_Handler.
#pragma once

#include <cstdint>

#include "cortex_m.hpp"
#include "hal/control_timer.hpp"

namespace tjc::target {

class SysTickControlTimer {
 public:
  explicit SysTickControlTimer(uint32_t cpu_hz) : cpu_hz_(cpu_hz) {}
  bool start(uint32_t period_us, hal::TickHandler handler, void* context) {
    const uint64_t reload = static_cast<uint64_t>(cpu_hz_) * period_us / 1'000'000u;
    if (handler == nullptr || reload < 2 || reload > 0x0100'0000u) return false;
    handler_ = handler;
    context_ = context;
    systick::CTRL() = 0;
    systick::LOAD() = static_cast<uint32_t>(reload - 1);
    systick::VAL() = 0;
    systick::CTRL() = systick::kEnable | systick::kTickInt | systick::kCpuClock;
    return true;
  }
  void stop() {
    systick::CTRL() = 0;
    handler_ = nullptr;
  }
  void on_interrupt() {
    if (handler_ != nullptr) handler_(context_);
  }

 private:
  uint32_t cpu_hz_;
  hal::TickHandler handler_ = nullptr;
  void* context_ = nullptr;
};
static_assert(hal::ControlTimer<SysTickControlTimer>);

// SysTick's clock in instructions: counts of a spin loop of known length (2 instructions per
// iteration) under -icount shift=0, where one instruction is one nanosecond. Returns Hz.
inline uint32_t measure_systick_hz_under_icount() {
  systick::CTRL() = 0;
  systick::LOAD() = 0x00FF'FFFFu;
  systick::VAL() = 0;
  systick::CTRL() = systick::kEnable | systick::kCpuClock;
  const uint32_t before = systick::VAL();
  uint32_t n = 100'000;
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
  const uint32_t counts = (before - systick::VAL()) & 0x00FF'FFFFu;  // counts down
  systick::CTRL() = 0;
  // counts per 200000 ns -> Hz, rounded to 1 MHz (the loop's setup adds a few instructions)
  const uint64_t hz = static_cast<uint64_t>(counts) * 5'000u;
  return static_cast<uint32_t>((hz + 500'000u) / 1'000'000u * 1'000'000u);
}

}  // namespace tjc::target
