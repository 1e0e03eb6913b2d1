// Target-SIL image for the STM32F405 (QEMU netduinoplus2): the paper scenario under a 1 kHz
// interrupt (SysTick: QEMU's TIM model cannot make a periodic interrupt, systick_timer.hpp),
// TIM2 (PSC = 0) as the instruction counter, results via semihosting.
// A test image: it uses semihosting and the simulated plant, and is never flashed.
#include <cstdint>

#include "control/scalar.hpp"
#include "cortex_m.hpp"
#include "hal/stm32f4/clock.hpp"
#include "hal/stm32f4/registers.hpp"
#include "hal/stm32f4/timers.hpp"
#include "paper_run.hpp"
#include "semihosting.hpp"
#include "systick_timer.hpp"

namespace f4 = tjc::hal::stm32f4;
using Tim = f4::TimBlock<f4::MmioReg>;

namespace {

tjc::target::SysTickControlTimer* g_timer = nullptr;

struct Board {
  tjc::target::SysTickControlTimer timer{tjc::target::measure_systick_hz_under_icount()};
  f4::FreeRunningCounter<Tim> counter_tim{f4::mmio::tim<f4::addr::kTim2>()};

  const char* name() const { return "stm32f405 (netduinoplus2)"; }
  void start_tick(tjc::hal::TickHandler h, void* ctx) {
    g_timer = &timer;
    timer.start(1000, h, ctx);
  }
  void stop_tick() { timer.stop(); }
  uint32_t counter() const { return counter_tim.now(); }
  uint32_t instructions(uint32_t counts) const { return counts; }  // TIM2: one per instruction
  void print(const char* s) {
    tjc::target::semihosting::write0(s);
    tjc::target::semihosting::write0("\n");
  }
};

}  // namespace

extern "C" void SysTick_Handler() {
  if (g_timer != nullptr) g_timer->on_interrupt();
}

extern "C" int tjc_board_main() {
  auto& rcc = f4::mmio::rcc();
  // The clock tree as the real image sets it (QEMU: times out, stays on HSI).
  const f4::ClockResult clock =
      f4::configure_clock_168mhz(rcc, f4::mmio::flash(), f4::mmio::pwr(), f4::ClockConfig{});
  f4::set_bits(rcc.APB1ENR, f4::rcc::kApb1Tim2);
  Board board;
  board.counter_tim.start();
  tjc::target::Text t;
  t << "clock: " << (clock.source == f4::ClockSource::pll_hse ? "pll_hse" : "hsi")
    << " failure=" << static_cast<uint32_t>(clock.failure)
    << " systick_hz=" << tjc::target::measure_systick_hz_under_icount();
  board.print(t.c_str());
#if defined(TJC_PLANT_DEBUG)
  {
    static tjc::sim::FlexibleJointPlant plant(tjc::sim::PlantParams{}, 1e-3, 10);
    for (int i = 0; i < 100; ++i) plant.step(0.02);
    t.clear();
    t << "th ";
    t.real(plant.state().motor_angle_rad);
    board.print(t.c_str());
    t.clear();
    t << "q ";
    t.real(plant.state().link_angle_rad);
    board.print(t.c_str());
    t.clear();
    t << "tau ";
    t.real(plant.joint_torque_nm());
    board.print(t.c_str());
    tjc::target::semihosting::exit(0);
  }
#endif
#if defined(TJC_TARGET_SIL_FRICTION)
  constexpr auto kCompensation = tjc::control::Compensation::friction;
#else
  constexpr auto kCompensation = tjc::control::Compensation::dob;
#endif
  const bool ok = tjc::target::run_paper_target_sil<float>(board, kCompensation, "float");
  board.print(ok ? "TJC_DONE ok" : "TJC_DONE failed");
  tjc::target::semihosting::exit(ok ? 0 : 1);
}
