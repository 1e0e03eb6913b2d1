// The joint MCU's image: clock tree, watchdog, drivers, the Joint application ticked by TIM3 at
// 1 kHz, CAN through the bxCAN driver and the CanEndpoint, boot and fault report on USART1.
//
// Contexts: TIM3 interrupt (priority 1) = Joint::tick(); CAN1 RX0/SCE interrupts (priority 2) =
// the driver's frame/event rings; main loop = CanEndpoint::service_rx (-> Joint's command
// queue), telemetry publishing, watchdog, reports. The watchdog is fed only when the tick ran, so
// a stalled control interrupt resets the MCU.
//
// TJC_QEMU_SELFTEST (the tjc_joint_stm32f405_qemu variant, never flashed): the tick comes from
// SysTick (QEMU's TIM model cannot make a periodic interrupt, systick_timer.hpp); the main loop
// plays the host (mode, enable, a position setpoint per tick, as they would arrive over CAN),
// prints `tick_instructions` after 2000 ticks, then raises one UsageFault to check that the fault
// record survives the reset and is reported by the next boot, and ends with TJC_DONE.
#include <cstdint>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "board.hpp"
#include "cortex_m.hpp"
#include "image.hpp"
#include "paper_config.hpp"
#include "systick_timer.hpp"
#include "text.hpp"

namespace f4 = tjc::hal::stm32f4;
namespace board = tjc::board;
using tjc::target::Text;

namespace {

using CanT = f4::BxCan<board::Can, 16, 8>;
using tjc::board::g_hal;
using tjc::board::g_joint;
using tjc::board::g_tick_last;
using tjc::board::g_tick_max;
using tjc::board::g_ticks;
using tjc::board::JointT;
using tjc::board::on_tick;

f4::DebugUart<f4::UsartBlock<f4::MmioReg>> g_console{f4::mmio::usart<f4::addr::kUsart1>()};
f4::ControlTimerDriver<board::Tim>* g_timer = nullptr;
#if defined(TJC_QEMU_SELFTEST)
tjc::target::SysTickControlTimer* g_systick = nullptr;
#endif
CanT* g_can = nullptr;

void say(Text& t) {
  g_console.write(t.view());
  g_console.write("\r\n");
  t.clear();
}

const char* reset_cause(uint32_t csr) {
  namespace r = f4::rcc;
  if (csr & r::kCsrIwdgRstf) return "watchdog";
  if (csr & r::kCsrWwdgRstf) return "window-watchdog";
  if (csr & r::kCsrSftRstf) return "software";
  if (csr & r::kCsrPorRstf) return "power-on";
  if (csr & r::kCsrBorRstf) return "brown-out";
  if (csr & r::kCsrPinRstf) return "pin";
  if (csr & r::kCsrLpwrRstf) return "low-power";
  return "none";
}

}  // namespace

extern "C" void TIM3_IRQHandler() {
  if (g_timer != nullptr) g_timer->on_interrupt();
}
#if defined(TJC_QEMU_SELFTEST)
extern "C" void SysTick_Handler() {
  if (g_systick != nullptr) g_systick->on_interrupt();
}
#endif
extern "C" void CAN1_RX0_IRQHandler() {
  if (g_can != nullptr) g_can->on_rx_interrupt(g_hal.clock.now_us());
}
extern "C" void CAN1_SCE_IRQHandler() {
  if (g_can != nullptr) g_can->on_error_interrupt(g_hal.clock.now_us());
}

extern "C" int tjc_board_main() {
  auto& rcc = f4::mmio::rcc();
  const uint32_t csr = rcc.CSR.read();
  f4::set_bits(rcc.CSR, f4::rcc::kCsrRmvf);
  const f4::ClockResult clock = f4::configure_clock_168mhz(rcc, f4::mmio::flash(), f4::mmio::pwr(),
                                                           f4::ClockConfig{TJC_HSE_HZ});
  board::enable_peripherals();
  g_console.init(clock.pclk2_hz, 115200);
  Text t;
  t << "tjc joint " << TJC_BOARD_NAME << " boot";
  say(t);
  t << "reset: " << reset_cause(csr);
  say(t);
  t << "clock: " << (clock.source == f4::ClockSource::pll_hse ? "pll_hse" : "hsi")
    << " sysclk_hz=" << clock.sysclk_hz << " failure="
    << (clock.failure == f4::ClockFailure::none          ? "none"
        : clock.failure == f4::ClockFailure::hse_timeout ? "hse_timeout (fallback to HSI)"
        : clock.failure == f4::ClockFailure::pll_timeout ? "pll_timeout (fallback to HSI)"
                                                         : "switch_timeout (fallback to HSI)");
  say(t);
  uint32_t fault_count = 0;
  if (const tjc::target::FaultRecord* f = tjc::target::last_fault()) {
    fault_count = f->count;
    t << "fault_record: exception=" << f->exception << " pc=";
    t.hex(f->pc, 8) << " lr=";
    t.hex(f->lr, 8) << " cfsr=";
    t.hex(f->cfsr, 8) << " hfsr=";
    t.hex(f->hfsr, 8) << " bfar=";
    t.hex(f->bfar, 8) << " count=" << f->count;
    say(t);
    tjc::target::clear_fault_record();
  } else {
    t << "fault_record: none";
    say(t);
  }

  f4::Watchdog<f4::IwdgBlock<f4::MmioReg>> watchdog{f4::mmio::iwdg()};
  (void)fault_count;  // used by the self-test
  t << "watchdog: " << (watchdog.start(0, 799) ? "100 ms" : "start timeout");
  say(t);

  tjc::board::g_counter.start();
  g_hal.motor_encoder.init();
  g_hal.link_encoder.init();
  g_hal.torque_sensor.init();
  g_hal.drive.init(clock.tim_apb2_hz, board::kPwmHz);
  const tjc::target::SensorResolution res{board::kMotorCountsPerRev,
                                          static_cast<int>(board::kLinkEncoderBits),
                                          board::kTorqueRangeNm, 12};
  if (const tjc::control::ConfigError e = g_joint.configure(tjc::target::paper_joint_config(
          tjc::control::Compensation::dob, res, board::kMaxMotorTorqueNm))) {
    t << "configure: " << e.field << " rejected";
    say(t);
  }

  // A watchdog reset comes up in fault (watchdog_reset latched at the first tick) until the host
  // clears it: the last run stalled, and it may have left the arm anywhere.
  namespace r = f4::rcc;
  g_joint.report_reset_cause((csr & (r::kCsrIwdgRstf | r::kCsrWwdgRstf)) != 0 ? tjc::app::ResetCause::watchdog
                             : (csr & r::kCsrPorRstf) != 0                   ? tjc::app::ResetCause::power_on
                                                                             : tjc::app::ResetCause::other);

  static CanT can{f4::mmio::can<f4::addr::kCan1>()};
  const tjc::hal::CanStatus can_status = can.open(f4::BxCanConfig{});
  const bool can_ok = can_status == tjc::hal::CanStatus::ok;
  t << "can: "
    << (can_ok ? "1 Mbit/s" : "init timeout (no bus or no controller), running without CAN");
  say(t);
  static tjc::app::CanEndpoint<CanT, JointT> endpoint(can, g_joint, tjc::app::CanEndpointConfig{});
  if (can_ok) {
    g_can = &can;
    tjc::target::nvic::set_priority(board::kIrqCan1Rx0, 2);
    tjc::target::nvic::set_priority(board::kIrqCan1Sce, 2);
    tjc::target::nvic::enable(board::kIrqCan1Rx0);
    tjc::target::nvic::enable(board::kIrqCan1Sce);
  }

#if defined(TJC_QEMU_SELFTEST)
  // QEMU's TIM model cannot make a periodic interrupt (systick_timer.hpp): SysTick ticks here.
  static tjc::target::SysTickControlTimer timer{tjc::target::measure_systick_hz_under_icount()};
  g_systick = &timer;
  g_joint.submit({tjc::app::Command::Kind::select_mode, tjc::app::ControlMode::position});
  g_joint.submit({tjc::app::Command::Kind::enable});
#else
  static f4::ControlTimerDriver<board::Tim> timer{f4::mmio::tim<f4::addr::kTim3>(),
                                                  clock.tim_apb1_hz, false};
  g_timer = &timer;
  tjc::target::nvic::set_priority(board::kIrqTim3, 1);
  tjc::target::nvic::enable(board::kIrqTim3);
#endif
  if (!timer.start(1000, on_tick, nullptr)) {
    t << "control timer: 1 kHz not achievable";
    say(t);
  }
  t << "main_loop: entered";
  say(t);

  uint32_t seen = 0;
  for (;;) {
    tjc::target::wait_for_interrupt();
    const uint32_t now = g_ticks;
    if (now == seen) continue;
    seen = now;
    watchdog.feed();
    if (can_ok) {
      endpoint.service_rx(g_hal.clock.now_us());
      const tjc::app::Telemetry telemetry = g_joint.telemetry();
      endpoint.publish(telemetry);
      tjc::hal::CanEvent ev;
      while (can.poll_event(ev)) {
      }
      if (can.state() == tjc::hal::CanBusState::bus_off) (void)can.recover();
    }
#if defined(TJC_QEMU_SELFTEST)
    {
      // The host's part: a fresh position setpoint every tick (0.2 rad/s ramp).
      tjc::app::Command c;
      c.kind = tjc::app::Command::Kind::position_setpoint;
      c.sequence = static_cast<uint8_t>(now);
      c.angle_rad = 0.0002f * static_cast<float>(now % 1000);
      c.velocity_rad_s = 0.2f;
      g_joint.submit(c);
    }
    if (now == 2000) {
      const tjc::app::Telemetry tm = g_joint.telemetry();
      t << "ticks: " << now << " state=" << static_cast<uint32_t>(tm.state)
        << " mode=" << static_cast<uint32_t>(tm.mode)
        << " faults=" << static_cast<uint32_t>(tm.faults);
      say(t);
      t << "tick_instructions: " << g_tick_max << "  (last " << g_tick_last << ")";
      say(t);
      t << "stack_used: " << static_cast<uint32_t>(tjc::target::stack_used()) << " of "
        << static_cast<uint32_t>(tjc::target::stack_size());
      say(t);
      if (fault_count == 0) {
        t << "selftest: raising a UsageFault (undefined instruction)";
        say(t);
        asm volatile("udf #0");
      }
      t << "TJC_DONE";
      say(t);
    }
#endif
  }
}
