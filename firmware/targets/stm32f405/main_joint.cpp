// The joint MCU's image: clock tree, watchdog, drivers, the Joint application ticked by TIM3 at
// 1 kHz, CAN through the bxCAN driver and the CanEndpoint, boot and fault report on USART1.
//
// Contexts: TIM3 interrupt (priority 1) = Joint::tick(); CAN1 RX0/SCE interrupts (priority 2) =
// the driver's frame/event rings; main loop = CanEndpoint::service_rx (-> Joint's command
// queue), telemetry publishing, watchdog, reports. The watchdog is fed only when the tick ran, so
// a stalled control interrupt resets the MCU.
//
// The QEMU self-test image (tjc_joint_stm32f405_qemu) is this main with the self-test's hooks
// (selftest.hpp: before the tick starts and after each tick) and what QEMU forces to differ,
// chosen from board::kQemu (board_variant.hpp): the tick from SysTick (selftest.cpp), TIM2-5's
// clock, a busy wait for WFI, the tick counter and the encoder's timer (board.hpp).
//
// Parameters (docs/FIRMWARE.md, "Parameter storage"): loaded at boot from flash sectors 10/11
// before the joint is configured; store_parameters runs in the main loop through
// app::ParamStoreFlow with the drive off only (every erase stalls the CPU, the tick included, for
// up to 2 s on this single-bank flash) and the watchdog widened for it (store_watchdog.hpp).
//
// Update (docs/FIRMWARE.md, "Firmware update over CAN"): the bootloader in sector 0 started this
// image from the slot; after the first heartbeat is on the bus the image confirms itself (ends
// its trial boot), and update_command reset / enter_bootloader (answered by the endpoint, drive
// off only) restart the MCU here, the latter through the bootloader's request word.
#include <cstdint>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "app/paper_config.hpp"
#include "app/param_persistence.hpp"
#include "app/param_store_flow.hpp"
#include "board.hpp"
#include "board_variant.hpp"
#include "boot/bootloader.hpp"
#include "boot_request.hpp"
#include "console_names.hpp"
#include "cortex_m.hpp"
#include "hal/stm32f4/flash.hpp"
#include "image.hpp"
#include "selftest.hpp"
#include "store_watchdog.hpp"
#include "text.hpp"

namespace f4 = tjc::hal::stm32f4;
namespace board = tjc::board;
using tjc::target::Text;

static_assert(f4::plan_pll(TJC_HSE_HZ).valid,
              "TJC_HSE_HZ: no 1..2 MHz PLL input and 336 MHz VCO from this crystal (clock.hpp)");

namespace {

using CanT = f4::BxCan<board::Can, 16, 8>;
using tjc::board::g_hal;
using tjc::board::g_joint;
using tjc::board::g_ticks;
using tjc::board::JointT;
using tjc::board::on_tick;

f4::DebugUart<f4::UsartBlock<f4::MmioReg>> g_console{f4::mmio::usart<f4::addr::kUsart1>()};
f4::ControlTimerDriver<board::Tim>* g_timer = nullptr;
CanT* g_can = nullptr;

void say(Text& t) {
  g_console.write(t.view());
  g_console.write("\r\n");
  t.clear();
}

// What a boot leaves for the next one to report (.noinit, like the fault record): a run without
// the crystal (on the HSI, off the CAN bus) is told at its own boot and at the next.
struct BootNote {
  static constexpr uint32_t kMagic = 0xB007'0C1Cu;
  uint32_t magic;
  uint32_t no_crystal;     // 1: the last boot ran on the HSI, CAN off the bus
  uint32_t clock_failure;  // its f4::ClockFailure
};
__attribute__((section(".noinit"))) BootNote g_boot_note;

// CAN open attempts after a failed one (INAK timeout: a bus stuck dominant, no transceiver
// power): one per second from the main loop. A failing attempt polls MSR for at most
// 2 x 100,000 x ~12 cycles = ~14 ms at 168 MHz, well inside the 100 ms watchdog.
constexpr uint32_t kCanRetryTicks = 1000;

// Banks A and B: the last two 128 KiB sectors, far above the image (stm32f405.ld asserts the
// image ends below bank A). Not sectors 1-3: the image and its vector table start at sector 0.
constexpr uint32_t kParamBankA = 10, kParamBankB = 11;
// The running watchdog: /4, 799: 100 ms nominal. A store widens it (store_watchdog.hpp).
constexpr uint32_t kRunWdgPrescaler = 0, kRunWdgReload = 799;

using FlashT = f4::F4SectorFlash<f4::FlashBlock<f4::MmioReg>>;
using PersistenceT = tjc::app::ParamPersistence<FlashT>;
using WatchdogT = f4::Watchdog<f4::IwdgBlock<f4::MmioReg>>;
using StoreWatchdogT = tjc::board::F4StoreWatchdog<WatchdogT>;
using StoreFlowT = tjc::app::ParamStoreFlow<PersistenceT, StoreWatchdogT>;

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

void say_store(Text& t, const tjc::app::StoreReport& r) {
  using tjc::app::StoreOutcome;
  t << "params_store: ";
  switch (r.outcome) {
    case StoreOutcome::stored:
      t << "ok bank " << tjc::storage::to_string(r.store.bank) << " seq " << r.store.sequence;
      break;
    case StoreOutcome::flash_failed:
      t << "failed " << tjc::storage::to_string(r.store.status)
        << " (flash: " << tjc::hal::to_string(r.store.flash) << ", bank "
        << tjc::storage::to_string(r.store.bank) << ")";
      break;
    case StoreOutcome::watchdog_not_widened:
      t << "failed (watchdog timeout not changed: not erasing)";
      break;
    case StoreOutcome::drive_on:
      t << "refused (drive on: disable first)";
      break;
    case StoreOutcome::no_tick:
      t << "refused (no tick drained the command queue)";
      break;
  }
  if (!r.watchdog_restored) t << " watchdog_restore_failed";
  say(t);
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

// The last run's fault record, reported and cleared: its count of faults since power-on, or 0.
uint32_t report_fault_record(Text& t) {
  const tjc::target::FaultRecord* f = tjc::target::last_fault();
  if (f == nullptr) {
    t << "fault_record: none";
    say(t);
    return 0;
  }
  const uint32_t count = f->count;
  t << "fault_record: exception=" << f->exception << " pc=";
  t.hex(f->pc, 8) << " lr=";
  t.hex(f->lr, 8) << " cfsr=";
  t.hex(f->cfsr, 8) << " hfsr=";
  t.hex(f->hfsr, 8) << " bfar=";
  t.hex(f->bfar, 8) << " count=" << f->count;
  if (f->exception == 2) t << " (NMI: the clock security system, the crystal stopped)";
  say(t);
  tjc::target::clear_fault_record();
  return count;
}

// After update_command reset / enter_bootloader was answered: the answer out of its TX mailbox
// (bounded: ~10 ms at 168 MHz), then the reset; the bootloader decides again.
[[noreturn]] void restart(Text& t, tjc::app::RestartRequest r) {
  if (r == tjc::app::RestartRequest::bootloader) board::request_bootloader();
  (void)f4::wait_bits(f4::mmio::can<f4::addr::kCan1>().TSR, f4::can::kTsrTmeAll,
                      f4::can::kTsrTmeAll, 100'000);
  t << "restart: " << (r == tjc::app::RestartRequest::bootloader ? "into the bootloader" : "reset");
  say(t);
  (void)f4::wait_bits(f4::mmio::usart<f4::addr::kUsart1>().SR, f4::usart::kSrTc, f4::usart::kSrTc,
                      100'000);
  tjc::target::system_reset();
}

// The 1 kHz control tick: TIM3's update interrupt, which also starts the torque conversion
// (board::adc_trigger_lead_us). QEMU's TIM model cannot make a periodic interrupt: its image
// ticks from SysTick (selftest.cpp).
bool start_control_tick(const f4::ClockResult& clock) {
  if constexpr (board::kQemu) {
    return tjc::board::selftest::qemu::start_control_tick(on_tick);
  } else {
    static f4::ControlTimerDriver<board::Tim> timer{f4::mmio::tim<f4::addr::kTim3>(),
                                                    clock.tim_apb1_hz, false};
    g_timer = &timer;
    timer.set_trigger_lead_us(board::adc_trigger_lead_us(clock.pclk2_hz));
    tjc::target::nvic::set_priority(board::kIrqTim3, 1);
    tjc::target::nvic::enable(board::kIrqTim3);
    return timer.start(1000, on_tick, nullptr);
  }
}

}  // namespace

// Clock security system (RM0090 7.2.7): the crystal stopped while running; the MCU is on the HSI
// already, the CAN bit timing and every timer 10x off. Clear CSSF (the NMI would re-enter), the
// drive off, then the fault path: the fault record (exception 2, reported by the next boot) and a
// reset. The NMI cannot be masked: it comes even in the tick.
extern "C" __attribute__((used)) void tjc_css_drive_off() {
  (void)f4::clear_css_interrupt(f4::mmio::rcc());
  g_hal.drive.disable();
}
extern "C" __attribute__((naked)) void NMI_Handler() {
  asm volatile(
      "push {r0, lr}\n"
      "bl tjc_css_drive_off\n"
      "pop {r0, lr}\n"
      "b tjc_fault_handler\n");
}

extern "C" void TIM3_IRQHandler() {
  if (g_timer != nullptr) g_timer->on_interrupt();
}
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
  // A debugger halt stops TIM1's set value, the timers, CAN and the watchdogs.
  f4::freeze_on_debug_halt(f4::mmio::dbgmcu());
  // Once per board: before the watchdog runs (its bound: ~1 s of BSY polls at the fastest poll).
  const f4::OptionStatus bor =
      f4::program_bor_level3(f4::mmio::flash(), clock.sysclk_hz / f4::kPollCyclesMin);
  board::enable_peripherals();
  g_console.init(clock.pclk2_hz, 115200);
  Text t;
  t << "tjc joint " << TJC_BOARD_NAME << " boot";
  say(t);
  t << "reset: " << reset_cause(csr);
  say(t);
  t << "clock: " << (clock.source == f4::ClockSource::pll_hse ? "pll_hse" : "hsi")
    << " sysclk_hz=" << clock.sysclk_hz << " failure=" << f4::clock_failure_name(clock.failure)
    << (clock.failure != f4::ClockFailure::none ? " (fallback to HSI)" : "");
  say(t);
  t << "vtor: ";
  t.hex(tjc::target::scb::VTOR(), 8) << " brown_out_level3: " << f4::to_string(bor);
  say(t);
  const BootNote previous = g_boot_note;
  if (previous.magic == BootNote::kMagic && previous.no_crystal != 0) {
    t << "previous boot: no crystal ("
      << f4::clock_failure_name(static_cast<f4::ClockFailure>(previous.clock_failure))
      << "), ran on the HSI off the CAN bus";
    say(t);
  }
  g_boot_note = {BootNote::kMagic, clock.source == f4::ClockSource::hsi ? 1u : 0u,
                 static_cast<uint32_t>(clock.failure)};
  const uint32_t faults_recorded = report_fault_record(t);

  WatchdogT watchdog{f4::mmio::iwdg()};
  t << "watchdog: "
    << (watchdog.start(kRunWdgPrescaler, kRunWdgReload) ? "100 ms" : "start timeout");
  say(t);

  // Every BSY wait bounded past the worst erase at the fastest poll, and under the store's
  // watchdog at the slowest (store_watchdog.hpp).
  static_assert(tjc::board::kFlashBusyLongestMs <
                tjc::board::iwdg_timeout_ms(tjc::board::kStoreIwdg, tjc::board::kLsiMaxHz));
  static FlashT flash{f4::mmio::flash(),
                      {},
                      clock.sysclk_hz / f4::kPollCyclesMin / 1000u * tjc::board::kFlashBusyBoundMs};
  static PersistenceT persistence{flash,
                                  {.bank_a_sector = kParamBankA, .bank_b_sector = kParamBankB}};
  static StoreWatchdogT store_watchdog{watchdog, {kRunWdgPrescaler, kRunWdgReload}};
  static StoreFlowT store_flow{persistence, store_watchdog, tjc::board::kF405StoreTiming};

  tjc::board::g_counter.start();
  const uint32_t timer_clock_hz = board::apb1_timer_clock_hz(clock);
  if (!g_hal.clock.counter.start(timer_clock_hz)) {
    t << "clock: TIM5 cannot count microseconds at " << timer_clock_hz << " Hz";
    say(t);
  }
  g_hal.motor_encoder.init();
  g_hal.link_encoder.init();
  g_hal.torque_sensor.init(clock.hclk_hz);
  if (!g_hal.drive.init(clock.tim_apb2_hz, board::kPwmSetValue)) {
    t << "drive: PWM set value " << board::kPwmSetValue.pwm_hz
      << " Hz not achievable: the enable line stays low";
    say(t);
  }
  const tjc::app::SensorResolution res{board::kMotorCountsPerRev,
                                       static_cast<int>(board::kLinkEncoderBits),
                                       board::kTorqueRangeNm, 12};
  // The paper configuration is the default; the stored parameters go over it.
  tjc::app::JointConfig joint_config =
      tjc::app::paper_joint_config(tjc::control::Compensation::dob, res, board::kMaxMotorTorqueNm);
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
  g_joint.report_reset_cause((csr & (r::kCsrIwdgRstf | r::kCsrWwdgRstf)) != 0
                                 ? tjc::app::ResetCause::watchdog
                             : (csr & r::kCsrPorRstf) != 0 ? tjc::app::ResetCause::power_on
                                                           : tjc::app::ResetCause::other);

  // The bit timing from the clock that runs; without the crystal the node keeps off the bus (the
  // controller is never opened: its TX pin stays recessive).
  static CanT can{f4::mmio::can<f4::addr::kCan1>()};
  const f4::BxCanClockPlan can_plan = f4::plan_can_for_clock(clock, board::kCanBitrate);
  bool can_ok = false;
  const auto open_can = [&] {
    can_ok = can.open(can_plan.config) == tjc::hal::CanStatus::ok;
    if (!can_ok) return;
    g_can = &can;
    tjc::target::nvic::set_priority(board::kIrqCan1Rx0, 2);
    tjc::target::nvic::set_priority(board::kIrqCan1Sce, 2);
    tjc::target::nvic::enable(board::kIrqCan1Rx0);
    tjc::target::nvic::enable(board::kIrqCan1Sce);
  };
  if (can_plan.on_bus) {
    open_can();
    t << "can: " << (can_ok ? "on the bus at " : "init timeout (no bus, or stuck dominant), ")
      << board::kCanBitrate << " bit/s" << (can_ok ? "" : ": retried every second");
  } else {
    t << "can: off the bus: fault no_crystal: the clock's +-" << can_plan.clock_ppm
      << " ppm exceeds the +-" << can_plan.needed_ppm << " ppm the bit timing tolerates at "
      << board::kCanBitrate << " bit/s";
  }
  say(t);
  static tjc::app::CanEndpoint<CanT, JointT> endpoint(can, g_joint, endpoint_config);
  endpoint.set_param_load_status(load.status);
  endpoint.set_board_id(tjc::boot::kStm32f405Slot.board_id);
  endpoint.enable_restart();
  bool confirmed = false;  // the slot's image confirmed (after the first heartbeat)

  const board::selftest::Board selftest{
      t,
      say,
      [](Text& text) { say_store(text, store_flow.store_now(g_joint, endpoint.parameters())); },
      can_ok,
      faults_recorded,
      [](Text& text) { restart(text, tjc::app::RestartRequest::bootloader); }};
  board::selftest::before_tick(selftest);
  if (!start_control_tick(clock)) {
    t << "control timer: 1 kHz not achievable";
    say(t);
  }
  t << "main_loop: entered";
  say(t);

  uint32_t seen = 0;
  tjc::board::StatusLine status_line;  // state, mode and faults by name when they change
  for (;;) {
    board::wait_for_interrupt();
    const uint32_t now = g_ticks;
    if (now == seen) continue;
    seen = now;
    watchdog.feed();
    if (!can_ok && can_plan.on_bus && now % kCanRetryTicks == 0) {
      open_can();
      if (can_ok) {
        t << "can: on the bus at " << board::kCanBitrate << " bit/s (retry)";
        say(t);
      }
    }
    if (can_ok) {
      endpoint.service_rx(g_hal.clock.now_us());
      const tjc::app::Telemetry telemetry = g_joint.telemetry();
      endpoint.publish(telemetry);
      if (!confirmed && endpoint.heartbeats_sent() > 0) {
        confirmed = true;  // one attempt: a failed program is said, and the next boot is a trial
        t << "update image: "
          << (tjc::boot::confirm_image(flash, tjc::boot::kStm32f405Slot) ? "confirmed"
                                                                         : "confirm failed");
        say(t);
      }
      if (const tjc::app::RestartRequest r = endpoint.take_restart_request();
          r != tjc::app::RestartRequest::none) {
        restart(t, r);
      }
      tjc::hal::CanEvent ev;
      while (can.poll_event(ev)) {
      }
      // Frames arriving during an erase beyond the 3-deep FIFO are lost: the host waits for the
      // store's answer before it sends more.
      if (store_flow.service(endpoint, g_joint)) say_store(t, store_flow.last());
    }
    g_joint.background();  // a parameter write's preparation, off the interrupt
    if (const tjc::app::Telemetry tm = g_joint.telemetry(); status_line.changed(tm)) {
      t << "joint: ";
      say(tjc::board::put_joint_status(t, tm));
    }
    board::selftest::after_tick(selftest, now);
  }
}
