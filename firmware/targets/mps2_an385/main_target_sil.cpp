// Target-SIL image for the Cortex-M3 (QEMU mps2-an385, no FPU): the paper scenario with the
// Q16.16 fixed-point controller (Joint<Hal, Fixed<16>>), ticked by the CMSDK TIMER0 interrupt at
// 1 kHz, results via semihosting. The AN385 has no STM32 timers: the instruction count comes from
// the CMSDK TIMER1 free-running at the 25 MHz system clock, calibrated against a loop of known
// length. Under `-icount shift=0` it advances once per 40 instructions (a single tick's count has
// a resolution of 40); the qemu tests run this image with `shift=6` (64 ns per instruction), where
// it advances 1.6 times per instruction: every tick counted to the instruction.
#include <cstdint>

#include "control/fixed_point.hpp"
#include "cortex_m.hpp"
#include "hal/control_timer.hpp"
#include "paper_run.hpp"
#include "semihosting.hpp"

namespace {

namespace cmsdk {
// CMSDK APB timer (ARM DDI 0479, 4.4): CTRL bit 0 enable, bit 3 interrupt enable; RELOAD; INTCLEAR.
struct Timer {
  volatile uint32_t CTRL, VALUE, RELOAD, INTSTATUS;
};
inline Timer& timer0() {
  return *reinterpret_cast<Timer*>(0x4000'0000);
}
inline Timer& timer1() {
  return *reinterpret_cast<Timer*>(0x4000'1000);
}
constexpr uint32_t kSysclkHz = 25'000'000;  // AN385 (QEMU's mps2 SYSCLK)
constexpr uint32_t kIrqTimer0 = 8;
}  // namespace cmsdk

tjc::hal::TickHandler g_handler = nullptr;
void* g_context = nullptr;
uint32_t g_instr_per_count_q16 = 40u << 16;  // instructions per TIMER1 count, calibrated in main

uint32_t timer1_now() {
  return 0xFFFF'FFFFu - cmsdk::timer1().VALUE;
}  // counts up, wraps at 2^32

struct Board {
  const char* name() const { return "cortex-m3 (mps2-an385)"; }
  void start_tick(tjc::hal::TickHandler h, void* ctx) {
    g_handler = h;
    g_context = ctx;
    auto& t = cmsdk::timer0();
    t.CTRL = 0;
    t.RELOAD = cmsdk::kSysclkHz / 1000u - 1u;
    t.VALUE = t.RELOAD;
    t.INTSTATUS = 1;  // INTCLEAR
    tjc::target::nvic::set_priority(cmsdk::kIrqTimer0, 1);
    tjc::target::nvic::enable(cmsdk::kIrqTimer0);
    t.CTRL = (1u << 0) | (1u << 3);
  }
  void stop_tick() {
    cmsdk::timer0().CTRL = 0;
    tjc::target::nvic::disable(cmsdk::kIrqTimer0);
  }
  uint32_t counter() const { return timer1_now(); }
  // TIMER1 counts times the calibrated ratio, rounded.
  uint32_t instructions(uint32_t counts) const {
    return static_cast<uint32_t>((uint64_t{counts} * g_instr_per_count_q16 + 0x8000u) >> 16);
  }
  void print(const char* s) {
    tjc::target::semihosting::write0(s);
    tjc::target::semihosting::write0("\n");
  }
};

// A loop of exactly 2 instructions per iteration (subs + bne), for the SysTick calibration.
__attribute__((noinline)) void spin(uint32_t n) {
  asm volatile(
      "1: subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(n)
      :
      : "cc");
}

}  // namespace

extern "C" void TIMER0_IRQHandler() {
  cmsdk::timer0().INTSTATUS = 1;  // INTCLEAR
  if (g_handler != nullptr) g_handler(g_context);
}

extern "C" int tjc_board_main() {
  auto& t1 = cmsdk::timer1();
  t1.CTRL = 0;
  t1.RELOAD = 0xFFFF'FFFFu;
  t1.VALUE = 0xFFFF'FFFFu;
  t1.CTRL = 1u << 0;
  Board board;
  constexpr uint32_t kSpin = 200'000;
  const uint32_t c0 = timer1_now();
  spin(kSpin);
  const uint32_t counts = timer1_now() - c0;
  g_instr_per_count_q16 =
      counts > 0 ? static_cast<uint32_t>(((uint64_t{2 * kSpin} << 16) + counts / 2) / counts) : 1u;
  tjc::target::Text t;
  t << "timer1: " << counts << " counts per " << 2 * kSpin << " instructions (x"
    << g_instr_per_count_q16 << " / 65536)";
  board.print(t.c_str());
  const bool ok = tjc::target::run_paper_target_sil<tjc::control::Fixed<16>>(
      board, tjc::control::Compensation::dob, "q16");
  board.print(ok ? "TJC_DONE ok" : "TJC_DONE failed");
  tjc::target::semihosting::exit(ok ? 0 : 1);
}
