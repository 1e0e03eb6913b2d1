// Timer drivers (RM0090 17, 18): the control-rate interrupt, the quadrature encoder interface for
// the motor encoder, and the free-running instruction/cycle counter used for tick measurements.
#pragma once

#include <cstdint>

#include "hal/control_timer.hpp"
#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// The periodic control interrupt on a general-purpose timer (TIM2..TIM5): update interrupt every
// period. The board code enables the timer's NVIC line and calls on_interrupt() from its ISR.
// `clock_hz` is the timer kernel clock (ClockResult::tim_apb1_hz on silicon; QEMU clocks its
// timers at 1 GHz whatever RCC says).
template <class Tim>
class ControlTimerDriver {
 public:
  ControlTimerDriver(Tim& tim, uint32_t clock_hz, bool counter_32bit) noexcept
      : tim_(tim), clock_hz_(clock_hz), max_arr_(counter_32bit ? 0xFFFF'FFFFu : 0xFFFFu) {}

  // A TRGO pulse `lead_us` before every update, from a CC1 compare match (OC1 frozen, no pin;
  // MMS = 011 compare pulse, RM0090 18.4.2), to start a converter (ADC EXTSEL = this timer's
  // TRGO) so that its result is ready when the tick reads it: the tick then reads a sample
  // `lead_us` old instead of one period old. Takes effect at the next start(); 0: no trigger.
  void set_trigger_lead_us(uint32_t lead_us) noexcept { lead_us_ = lead_us; }

  // period = (PSC + 1) (ARR + 1) / clock. Picks the smallest prescaler that fits ARR. False, the
  // timer untouched, for a period it cannot make or a trigger lead of not 1 .. ARR counts.
  bool start(uint32_t period_us, TickHandler handler, void* context) noexcept {
    if (period_us == 0 || handler == nullptr) return false;
    const uint64_t ticks = static_cast<uint64_t>(clock_hz_) * period_us / 1'000'000u;
    if (ticks < 2) return false;
    uint64_t psc = (ticks - 1) / (static_cast<uint64_t>(max_arr_) + 1);
    if (psc > 0xFFFF) return false;
    const uint64_t arr = ticks / (psc + 1) - 1;
    const uint64_t lead = static_cast<uint64_t>(clock_hz_) * lead_us_ / 1'000'000u / (psc + 1);
    if (lead_us_ != 0 && (lead == 0 || lead > arr)) return false;
    handler_ = handler;
    context_ = context;
    tim_.CR1.write(0);
    if (lead_us_ != 0) {
      tim_.CCMR1.write(0);  // CC1 output, frozen: the match only sets CC1IF and pulses TRGO
      tim_.CCR1.write(static_cast<uint32_t>(arr + 1 - lead));  // CNT counts 0 .. ARR
      tim_.CR2.write(tim::kCr2MmsComparePulse);
    }
    tim_.PSC.write(static_cast<uint32_t>(psc));
    tim_.ARR.write(static_cast<uint32_t>(arr));
    tim_.CNT.write(0);
    tim_.CR1.write(tim::kCr1Urs);  // UG below must not raise an interrupt
    tim_.EGR.write(tim::kEgrUg);   // load PSC now (it is buffered)
    tim_.SR.write(0);              // rc_w0: clear UIF
    tim_.DIER.write(tim::kDierUie);
    tim_.CR1.write(tim::kCr1Urs | tim::kCr1Arpe | tim::kCr1Cen);
    return true;
  }
  void stop() noexcept {
    tim_.CR1.write(0);
    tim_.DIER.write(0);
    tim_.SR.write(0);
    handler_ = nullptr;
  }
  // From the timer's ISR. Clears UIF first (write 0 to it, 1 elsewhere: rc_w0 bits).
  void on_interrupt() noexcept {
    if ((tim_.SR.read() & tim::kSrUif) == 0) return;
    tim_.SR.write(~tim::kSrUif);
    if (handler_ != nullptr) handler_(context_);
  }

 private:
  Tim& tim_;
  uint32_t clock_hz_;
  uint32_t max_arr_;
  uint32_t lead_us_ = 0;
  TickHandler handler_ = nullptr;
  void* context_ = nullptr;
};

// Quadrature encoder interface (encoder mode 3, x4 counting, RM0090 18.3.12) on a 32-bit timer
// (TIM2 or TIM5): the counter is the free-running 32-bit count hal::MotorEncoder asks for
// (modulo 2^32, differences wrap-safe), so no motion between two reads can wrap it unseen. A
// 16-bit timer extended in software could: it needs a read every 32,768 counts, and the flash
// erase stalls the CPU for up to 2 s (16,384 counts per turn: 2 turns in 2 s were enough).
template <class Tim>
class EncoderTimer {
 public:
  explicit EncoderTimer(Tim& tim) noexcept : tim_(tim) {}

  // `filter`: ICxF input filter (0..15), `invert`: count the other way (CC1P).
  void init(uint32_t filter = 3, bool invert = false) noexcept {
    tim_.CR1.write(0);
    tim_.SMCR.write(tim::kSmcrSmsEncoder3);
    tim_.CCMR1.write(tim::kCcmr1Cc1sTi1 | tim::kCcmr1Cc2sTi2 | tim::ccmr1_ic_filters(filter));
    tim_.CCER.write(invert ? tim::kCcerCc1p : 0u);
    tim_.PSC.write(0);
    tim_.ARR.write(0xFFFF'FFFF);
    tim_.CNT.write(0);
    tim_.CR1.write(tim::kCr1Cen);
  }
  int32_t read_counts() noexcept { return static_cast<int32_t>(tim_.CNT.read()); }

 private:
  Tim& tim_;
};

// A free-running up-counter at the timer clock (PSC = 0, ARR = max). Under QEMU's
// `-icount shift=0` TIM2 counts exactly one per executed instruction; on silicon it counts timer
// clock cycles (84 MHz at 168 MHz SYSCLK).
template <class Tim>
class FreeRunningCounter {
 public:
  explicit FreeRunningCounter(Tim& tim) noexcept : tim_(tim) {}
  void start() noexcept {
    tim_.CR1.write(0);
    tim_.PSC.write(0);
    tim_.ARR.write(0xFFFF'FFFF);
    tim_.CNT.write(0);
    tim_.EGR.write(tim::kEgrUg);
    tim_.SR.write(0);
    tim_.CR1.write(tim::kCr1Cen);
  }
  uint32_t now() const noexcept { return tim_.CNT.read(); }

 private:
  Tim& tim_;
};

// A 32-bit timer (TIM2 or TIM5) counting microseconds: PSC = timer clock / 1 MHz - 1, ARR = max.
// The count wraps every 71.6 minutes; differences of it are wrap-safe. extend_us() makes a 64-bit
// time of it.
template <class Tim>
class MicrosecondCounter {
 public:
  explicit MicrosecondCounter(Tim& tim) noexcept : tim_(tim) {}
  // `timer_clock_hz`: a whole number of MHz (the prescaler divides by whole numbers), 1 MHz to
  // 65.536 GHz (16-bit prescaler). False, with the timer untouched, for anything else.
  bool start(uint32_t timer_clock_hz) noexcept {
    if (timer_clock_hz < 1'000'000u || timer_clock_hz % 1'000'000u != 0) return false;
    tim_.CR1.write(0);
    tim_.PSC.write(timer_clock_hz / 1'000'000u - 1u);
    tim_.ARR.write(0xFFFF'FFFF);
    tim_.CNT.write(0);
    tim_.EGR.write(tim::kEgrUg);  // loads the prescaler now, not at the first overflow
    tim_.SR.write(0);
    tim_.CR1.write(tim::kCr1Cen);
    return true;
  }
  uint32_t now_us32() const noexcept { return tim_.CNT.read(); }

 private:
  Tim& tim_;
};

// The 64-bit time whose low 32 bits are `fine_us` and which is nearest to `coarse_us`: a wrapping
// 32-bit microsecond count extended by a coarse 64-bit time within 35 minutes of it (the board:
// the control tick's count times its period). No state and no lock: any context may call it.
constexpr uint64_t extend_us(uint64_t coarse_us, uint32_t fine_us) noexcept {
  const auto ahead = static_cast<int32_t>(fine_us - static_cast<uint32_t>(coarse_us));
  return coarse_us + static_cast<uint64_t>(static_cast<int64_t>(ahead));  // modulo 2^64
}

}  // namespace tjc::hal::stm32f4
