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
// record survives the reset and is reported by the next boot, and ends with TJC_DONE. Before the
// tick starts it runs one parameter store (QEMU: the flash is ROM and its controller reads 0, so
// the store ends in blank_check_failed), and with the drive on it checks a store is refused.
//
// Parameters (docs/FIRMWARE.md, "Parameter storage"): loaded at boot from flash sectors 10/11
// before the joint is configured; store_parameters runs in the main loop with the drive off only
// (every erase stalls the CPU, the tick included, for up to 2 s on this single-bank flash) and
// with the watchdog widened to 16 s for the store.
#include <bit>
#include <cstdint>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "app/param_persistence.hpp"
#include "board.hpp"
#include "hal/stm32f4/flash.hpp"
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

// Banks A and B: the last two 128 KiB sectors, far above the image (stm32f405.ld asserts the
// image ends below bank A). Not sectors 1-3: the image and its vector table start at sector 0.
constexpr uint32_t kParamBankA = 10, kParamBankB = 11;
// The watchdog during a store: /128, reload 4095: 16.4 s nominal, 11.2 s with the LSI at its
// fastest (47 kHz, DS8626), above the worst 128 KiB erase (2 s at x32) plus ~100 words at
// <= 100 us. Back to 100 ms (/4, 799) after.
constexpr uint32_t kStoreWdgPrescaler = 5, kStoreWdgReload = 4095;
constexpr uint32_t kRunWdgPrescaler = 0, kRunWdgReload = 799;

using FlashT = f4::F4SectorFlash<f4::FlashBlock<f4::MmioReg>>;
using PersistenceT = tjc::app::ParamPersistence<FlashT>;
using WatchdogT = f4::Watchdog<f4::IwdgBlock<f4::MmioReg>>;

void say_load(Text& t, const tjc::app::PersistenceLoad& l) {
  using tjc::app::ParamLoadStatus;
  t << "params: ";
  switch (l.status) {
    case ParamLoadStatus::loaded:
      t << "loaded bank " << tjc::storage::to_string(l.store.bank) << " seq " << l.store.sequence
        << " (" << static_cast<uint32_t>(l.store.applied) << " applied, "
        << static_cast<uint32_t>(l.store.missing) << " defaults)";
      break;
    case ParamLoadStatus::no_record:
      t << "no record (defaults)";
      break;
    case ParamLoadStatus::no_valid_record:
      t << "no valid record (defaults): bank A " << tjc::storage::to_string(l.store.bank_a)
        << ", bank B " << tjc::storage::to_string(l.store.bank_b);
      break;
    case ParamLoadStatus::rejected:
      t << "rejected (defaults): ";
      if (l.rejected_id != 0) {
        t << "parameter " << static_cast<uint32_t>(l.rejected_id);
      } else {
        t << (l.config_error.field != nullptr ? l.config_error.field : "configuration");
      }
      break;
    case ParamLoadStatus::bad_config:
      t << "bad bank configuration (defaults)";
      break;
    case ParamLoadStatus::no_storage:
      t << "no storage";
      break;
  }
  say(t);
}

// One store with the board's rules: refused unless the drive is off; the watchdog widened for the
// erase (the main loop, which feeds it, is inside the store) and restored after. The tick stalls
// with the CPU during the erase: its timing checks are suspended meanwhile, so the joint sees no
// overrun and no late tick (nor a timeout: they count ticks); only what the sensors moved
// meanwhile shows up, as one tick's increment (the drive is off: a joint at rest has not moved).
tjc::protocol::ParamStatus store_parameters(PersistenceT& persistence, WatchdogT& watchdog,
                                            const tjc::app::CanEndpoint<CanT, JointT>& endpoint,
                                            Text& t) {
  if (!tjc::app::store_allowed(g_joint.state())) {
    t << "params_store: refused (drive on: disable first)";
    say(t);
    return tjc::protocol::ParamStatus::refused;
  }
  if (!watchdog.set_timeout(kStoreWdgPrescaler, kStoreWdgReload)) {
    (void)watchdog.set_timeout(kRunWdgPrescaler, kRunWdgReload);
    t << "params_store: failed (watchdog timeout not changed: not erasing)";
    say(t);
    return tjc::protocol::ParamStatus::storage_error;
  }
  g_joint.suspend_timing_checks();
  const tjc::storage::StoreResult r = persistence.save(g_joint.config(), endpoint);
  g_joint.resume_timing_checks();
  const bool wdg_back = watchdog.set_timeout(kRunWdgPrescaler, kRunWdgReload);
  if (r.ok()) {
    t << "params_store: ok bank " << tjc::storage::to_string(r.bank) << " seq " << r.sequence;
  } else {
    t << "params_store: failed " << tjc::storage::to_string(r.status)
      << " (flash: " << tjc::hal::to_string(r.flash) << ", bank "
      << tjc::storage::to_string(r.bank) << ")";
  }
  if (!wdg_back) t << " watchdog_restore_failed";
  say(t);
  return r.ok() ? tjc::protocol::ParamStatus::ok : tjc::protocol::ParamStatus::storage_error;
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

#if defined(TJC_QEMU_SELFTEST)
namespace {
void selftest_write(tjc::protocol::ParamId id, float value) {
  tjc::app::Command w{tjc::app::Command::Kind::write_parameter};
  w.param_id = static_cast<uint16_t>(id);
  w.param_type = tjc::protocol::ParamType::float32;
  w.param_bits = std::bit_cast<uint32_t>(value);
  g_joint.submit(w);
}
// The last tick's costs, in the main loop right after it (the tick that applied the write).
void selftest_report(Text& t, bool can_ok, const char* what) {
  const tjc::board::TickCosts& c = tjc::board::g_tick_costs;
  tjc::app::ParamResult r;
  const bool answered = !can_ok && g_joint.take_param_result(r);  // else the endpoint's
  t << "selftest: parameter write with the drive off (" << what << "): "
    << (answered ? (r.status == tjc::protocol::ParamStatus::ok ? "ok" : "failed") : "sent")
    << ", its tick " << c.last << " instructions to the actuation and " << c.last_after
    << " after it";
  say(t);
}
// About `ms` of QEMU's virtual time (under -icount shift=0 an instruction is 1 ns) with the
// interrupts masked: the tick due meanwhile comes late.
void selftest_stall_masked(uint32_t ms) {
  tjc::target::disable_irq();
  for (uint32_t i = 0; i < ms * (1'000'000u / 258u); ++i) {
    tjc::target::busy_256_instructions();
  }
  tjc::target::enable_irq();
}
}  // namespace
#endif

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

  WatchdogT watchdog{f4::mmio::iwdg()};
  (void)fault_count;  // used by the self-test
  t << "watchdog: " << (watchdog.start(kRunWdgPrescaler, kRunWdgReload) ? "100 ms" : "start timeout");
  say(t);

  // Every BSY wait at most ~3 s (a poll takes >= 4 cycles): past the worst erase, below the
  // store's watchdog.
  static FlashT flash{f4::mmio::flash(), {}, clock.sysclk_hz / 4u * 3u};
  static PersistenceT persistence{flash, {.bank_a_sector = kParamBankA,
                                          .bank_b_sector = kParamBankB}};

  tjc::board::g_counter.start();
#if defined(TJC_QEMU_SELFTEST)
  constexpr uint32_t kTimerClockHz = 1'000'000'000;  // QEMU clocks TIM2-5 at 1 GHz, whatever RCC says
#else
  const uint32_t kTimerClockHz = clock.tim_apb1_hz;
#endif
  if (!g_hal.clock.counter.start(kTimerClockHz)) {
    t << "clock: TIM5 cannot count microseconds at " << kTimerClockHz << " Hz";
    say(t);
  }
  g_hal.motor_encoder.init();
  g_hal.link_encoder.init();
  g_hal.torque_sensor.init();
  g_hal.drive.init(clock.tim_apb2_hz, board::kPwmHz);
  const tjc::target::SensorResolution res{board::kMotorCountsPerRev,
                                          static_cast<int>(board::kLinkEncoderBits),
                                          board::kTorqueRangeNm, 12};
  // The paper configuration is the default; the stored parameters go over it.
  tjc::app::JointConfig joint_config = tjc::target::paper_joint_config(
      tjc::control::Compensation::dob, res, board::kMaxMotorTorqueNm);
  tjc::app::CanEndpointConfig endpoint_config{};
  endpoint_config.storage_available = true;
  const tjc::app::PersistenceLoad load = persistence.load(joint_config, endpoint_config);
  say_load(t, load);
  if (const tjc::control::ConfigError e = g_joint.configure(joint_config)) {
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
  static tjc::app::CanEndpoint<CanT, JointT> endpoint(can, g_joint, endpoint_config);
  endpoint.set_param_load_status(load.status);
  if (can_ok) {
    g_can = &can;
    tjc::target::nvic::set_priority(board::kIrqCan1Rx0, 2);
    tjc::target::nvic::set_priority(board::kIrqCan1Sce, 2);
    tjc::target::nvic::enable(board::kIrqCan1Rx0);
    tjc::target::nvic::enable(board::kIrqCan1Sce);
  }

#if defined(TJC_QEMU_SELFTEST)
  // A store with the drive off, before the tick runs (QEMU: ends in a failed status, see above).
  (void)store_parameters(persistence, watchdog, endpoint, t);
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
#if defined(TJC_QEMU_SELFTEST)
    // Busy, not WFI: under -icount QEMU 7.2 loses every other timer interrupt that should wake
    // the CPU (2 ms between ticks: the TIM5 clock saw each as an overrun).
    tjc::target::busy_256_instructions();
#else
    tjc::target::wait_for_interrupt();
#endif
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
      // Frames arriving during an erase beyond the 3-deep FIFO are lost: the host waits for the
      // store's answer before it sends more.
      if (endpoint.take_store_request()) {
        endpoint.complete_store(store_parameters(persistence, watchdog, endpoint, t));
      }
    }
    g_joint.background();  // a parameter write's preparation, off the interrupt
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
    // Every kind of change the host can ask for, so that command_tick_instructions covers them:
    // a mode change each way, a quick stop (its ramp ends at once on QEMU's still joint: the
    // hold) and the enable out of it, a disable and the enable that restarts the torque loop.
    using Kind = tjc::app::Command::Kind;
    static const float tau = static_cast<float>(g_joint.config().control.dob.filter_time_constant_s);
    switch (now) {
      case 10: g_joint.submit({Kind::select_mode, tjc::app::ControlMode::torque}); break;
      case 12: g_joint.submit({Kind::select_mode, tjc::app::ControlMode::position}); break;
      case 15: g_joint.submit({Kind::quick_stop}); break;
      case 20: g_joint.submit({Kind::enable}); break;
      case 25: g_joint.submit({Kind::disable}); break;
      // Parameter writes with the drive off, each applied after its tick's actuation: the
      // observer's filter (a redesign: the longest write and the deepest stack), back, and one the
      // observer does not depend on (it keeps its design).
      case 26: selftest_write(tjc::protocol::ParamId::dob_filter_time_constant_s, tau + 0.001f); break;
      // Each write: handed over by the next tick, prepared by the main loop, installed and
      // answered by the tick after.
      case 28:
        selftest_report(t, can_ok, "the observer's filter");
        selftest_write(tjc::protocol::ParamId::dob_filter_time_constant_s, tau);
        break;
      case 30:
        selftest_report(t, can_ok, "the observer's filter back");
        selftest_write(tjc::protocol::ParamId::command_timeout_s, 0.05f);
        break;
      case 32: selftest_report(t, can_ok, "a timeout"); break;
      case 34: g_joint.submit({Kind::enable}); break;
      case 36: {
        const tjc::app::Telemetry tm = g_joint.telemetry();
        t << "selftest: after the mode changes, quick stop, disable and enable: state="
          << static_cast<uint32_t>(tm.state) << " mode=" << static_cast<uint32_t>(tm.mode)
          << " faults=" << static_cast<uint32_t>(tm.faults);
        say(t);
        const tjc::app::TickTiming& timing = g_joint.timing();
        t << "selftest: tick timing (TIM5): jitter max " << timing.jitter_max_us << " us, last "
          << timing.jitter_last_us << " us, overruns " << timing.overruns;
        say(t);
        break;
      }
      default: break;
    }
    // The tick's clock is time (TIM5), not a tick count: a 3 ms stall with the interrupts masked
    // makes the next tick an overrun (a fault); the same stall with the timing checks suspended,
    // as the board does around a flash erase, does not.
    static uint32_t overruns_before = 0, stalled_at = 0;
    if (stalled_at != 0 && now > stalled_at) {  // the tick after the stall has run
      const bool suspended = stalled_at == 1500;
      if (suspended) g_joint.resume_timing_checks();
      t << "selftest: a 3 ms stall" << (suspended ? " with the timing checks suspended" : "")
        << ": overruns +" << g_joint.timing().overruns - overruns_before << ", control_overrun "
        << ((g_joint.faults() & tjc::app::kFaultControlOverrun) != 0 ? "latched" : "not latched");
      say(t);
      stalled_at = 0;
    }
    if (now == 1500 || now == 1600) {  // suspended first: the second stall latches the fault
      if (now == 1500) g_joint.suspend_timing_checks();
      overruns_before = g_joint.timing().overruns;
      selftest_stall_masked(3);
      stalled_at = now;
    }
    if (now == 1000) {
      t << "selftest: store with the drive " << (tjc::app::store_allowed(g_joint.state()) ? "off" : "on");
      say(t);
      (void)store_parameters(persistence, watchdog, endpoint, t);
    }
    if (now == 2000) {
      const tjc::app::Telemetry tm = g_joint.telemetry();
      t << "ticks: " << now << " state=" << static_cast<uint32_t>(tm.state)
        << " mode=" << static_cast<uint32_t>(tm.mode)
        << " faults=" << static_cast<uint32_t>(tm.faults);
      say(t);
      const tjc::board::TickCosts& c = tjc::board::g_tick_costs;
      t << "tick_instructions: " << c.control.max << "  (" << c.control.ticks
        << " control ticks: state, mode and faults unchanged; last " << c.last << ")";
      say(t);
      t << "fault_tick_instructions: " << c.fault.max << "  (" << c.fault.ticks
        << " ticks that latched a fault)";
      say(t);
      t << "command_tick_instructions: " << c.command.max << "  (" << c.command.ticks
        << " ticks in which a command changed the state or the mode)";
      say(t);
      // What the ticks do after the actuation: the state, mode and parameter commands (the
      // parameter write is a control tick: it changes neither the state nor the mode).
      t << "after_actuation_instructions: " << c.command.after_max << " in command ticks, "
        << c.control.after_max << " in control ticks (the parameter write's), " << c.fault.after_max
        << " in fault ticks";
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
