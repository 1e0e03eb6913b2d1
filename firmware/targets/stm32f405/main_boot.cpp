// The joint board's bootloader (flash sector 0, stm32f405_boot.ld; docs/FIRMWARE.md "Firmware
// update over CAN"). At reset, on the reset clock (HSI 16 MHz, nothing else touched): the boot
// decision of firmware/boot over the flash driver (magic, format, header CRC, board id, load
// address, size, image CRC; a trial word programmed for an unconfirmed image). Then either
//   jump: the IWDG started (an image that hangs before its main loop resets: one trial used),
//         VTOR and MSP from the application's vector table, its Reset_Handler;
//   stay: the 168 MHz clock, the IWDG widened past the longest erase and fed by the loop, CAN1 at
//         1 Mbit/s on the node id of the stored parameters, and the update session
//         (boot::BootloaderNode: update_status every 100 ms with why it stays, update_command and
//         update_data answered) until a reset or boot request, which resets the MCU.
// No interrupts: the loop polls bxCAN's FIFO (PolledBxCan: the driver's receive handler before
// every frame taken), so the jump leaves no interrupt enabled behind it. The filters pass only
// this node's update_command and update_data, so the 3-message FIFO holds nothing else
// (docs/FIRMWARE.md, "CAN flow on bxCAN"). USART1 (115200 8N1) says what it decided.
#include <array>
#include <cstdint>

#include "app/param_persistence.hpp"
#include "boot/bootloader.hpp"
#include "boot/bootloader_node.hpp"
#include "boot_request.hpp"
#include "cortex_m.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/bxcan_polled.hpp"
#include "hal/stm32f4/clock.hpp"
#include "hal/stm32f4/flash.hpp"
#include "hal/stm32f4/system.hpp"
#include "hal/stm32f4/timers.hpp"
#include "storage/param_store.hpp"
#include "store_watchdog.hpp"
#include "text.hpp"

namespace f4 = tjc::hal::stm32f4;
namespace boot = tjc::boot;
namespace protocol = tjc::protocol;
using tjc::target::Text;

static_assert(f4::plan_pll(TJC_HSE_HZ).valid, "TJC_HSE_HZ: see main_joint.cpp");

namespace {

using FlashT = f4::F4SectorFlash<f4::FlashBlock<f4::MmioReg>>;
using BxCanT = f4::BxCan<f4::CanBlock<f4::MmioReg>, 8, 4>;
using CanT = f4::PolledBxCan<BxCanT>;
using WatchdogT = f4::Watchdog<f4::IwdgBlock<f4::MmioReg>>;

constexpr uint32_t kResetClockHz = 16'000'000;          // the HSI, what the MCU starts on
constexpr uint32_t kCanBitrate = 1'000'000;             // as the application (board.hpp)
constexpr uint32_t kParamBankA = 10, kParamBankB = 11;  // as main_joint.cpp
// Before the jump: long enough for the application's boot up to its own watchdog start (the
// clock's bounded waits, ~0.1 s, and the one-time option-byte program, bounded at ~1 s), short
// enough that a hung image is reset soon: /32, 4096 counts = 2.8 s at the fastest LSI.
constexpr tjc::board::IwdgSetting kJumpIwdg{3, 4095};
static_assert(tjc::board::iwdg_timeout_ms(kJumpIwdg, tjc::board::kLsiMaxHz) >= 2000);
// While it stays: past the flash driver's longest BSY wait (an erase), as the parameter store.
static_assert(tjc::board::kFlashBusyLongestMs <
              tjc::board::iwdg_timeout_ms(tjc::board::kStoreIwdg, tjc::board::kLsiMaxHz));
constexpr uint32_t kCanRetryUs = 1'000'000;

f4::DebugUart<f4::UsartBlock<f4::MmioReg>> g_console{f4::mmio::usart<f4::addr::kUsart1>()};

void say(Text& t) {
  g_console.write(t.view());
  g_console.write("\r\n");
  t.clear();
}

// The last character out of the shift register (a jump or reset re-initialises USART1).
void drain_console() {
  (void)f4::wait_bits(f4::mmio::usart<f4::addr::kUsart1>().SR, f4::usart::kSrTc, f4::usart::kSrTc,
                      100'000);
}

const char* reason_name(protocol::UpdateResult r) {
  using protocol::UpdateResult;
  switch (r) {
    case UpdateResult::requested:
      return "requested";
    case UpdateResult::no_image:
      return "no_image";
    case UpdateResult::bad_header:
      return "bad_header";
    case UpdateResult::bad_crc:
      return "bad_crc";
    case UpdateResult::wrong_board:
      return "wrong_board";
    case UpdateResult::trial_failed:
      return "trial_failed";
    case UpdateResult::too_large:
      return "too_large";
    case UpdateResult::flash_error:
      return "flash_error";
    default:
      break;
  }
  return "other";
}

// Flash polls for the driver's BSY bound at `sysclk_hz` (store_watchdog.hpp).
constexpr uint32_t busy_polls(uint32_t sysclk_hz) {
  return sysclk_hz / f4::kPollCyclesMin / 1000u * tjc::board::kFlashBusyBoundMs;
}

// The node id of the stored parameters (the application's, sectors 10/11), 1 without a record.
uint8_t stored_node(FlashT& flash) {
  static tjc::storage::ParamStore<FlashT> store{flash,
                                                {.bank_a_sector = kParamBankA,
                                                 .bank_b_sector = kParamBankB,
                                                 .schema_version = tjc::app::kParamSchemaVersion}};
  std::array<tjc::storage::ParamEntry, 1> node{
      {{static_cast<uint16_t>(protocol::ParamId::node_id), 1u}}};
  if (store.load(node).status != tjc::storage::LoadStatus::ok) return 1;
  return node[0].value >= 1 && node[0].value <= 63 ? static_cast<uint8_t>(node[0].value) : 1;
}

// The application's vector table as a jump needs it: the stack pointer in SRAM, the reset
// handler a Thumb address inside the image.
bool vectors_plausible(const boot::ImageHeader& h, uint32_t sp, uint32_t pc) {
  const uint32_t end = h.load_address + h.image_size;
  return sp > 0x2000'0000u && sp <= 0x2002'0000u && (sp & 7u) == 0 && (pc & 1u) != 0 &&
         pc > h.load_address && pc < end;
}

[[noreturn]] void jump(uint32_t vectors, uint32_t sp, uint32_t pc) {
  tjc::target::scb::VTOR() = vectors;
  asm volatile("dsb\n isb" ::: "memory");
  asm volatile(
      "msr msp, %0\n"
      "bx %1\n" ::"r"(sp),
      "r"(pc)
      : "memory");
  __builtin_unreachable();
}

[[noreturn]] void stay(Text& t, protocol::UpdateResult reason) {
  auto& rcc = f4::mmio::rcc();
  const f4::ClockResult clock = f4::configure_clock_168mhz(rcc, f4::mmio::flash(), f4::mmio::pwr(),
                                                           f4::ClockConfig{TJC_HSE_HZ});
  g_console.init(clock.pclk2_hz, 115200);
  WatchdogT watchdog{f4::mmio::iwdg()};
  const bool wdg =
      watchdog.start(tjc::board::kStoreIwdg.prescaler_code, tjc::board::kStoreIwdg.reload);
  static FlashT flash{f4::mmio::flash(), {}, busy_polls(clock.sysclk_hz)};
  const uint8_t node_id = stored_node(flash);
  t << "boot: staying in the bootloader: " << reason_name(reason) << " (clock "
    << (clock.source == f4::ClockSource::pll_hse ? "pll_hse" : "hsi") << ", node "
    << static_cast<uint32_t>(node_id) << (wdg ? "" : ", watchdog start timeout") << ")";
  say(t);

  f4::set_bits(rcc.APB1ENR, f4::rcc::kApb1Can1 | f4::rcc::kApb1Tim5);
  auto& gpio_b = f4::mmio::gpio<f4::addr::kGpioB>();
  f4::configure_pin(gpio_b, 8, f4::gpio::Mode::alternate, 9);  // CAN1 RX
  f4::configure_pin(gpio_b, 9, f4::gpio::Mode::alternate, 9);  // CAN1 TX
  f4::MicrosecondCounter<f4::TimBlock<f4::MmioReg>> us{f4::mmio::tim<f4::addr::kTim5>()};
  (void)us.start(clock.tim_apb1_hz);
  static BxCanT bxcan{f4::mmio::can<f4::addr::kCan1>()};
  static CanT can{bxcan};
  const f4::BxCanClockPlan plan = f4::plan_can_for_clock(clock, kCanBitrate);
  const std::array<tjc::hal::CanFilter, 2> filters{
      {{protocol::UpdateCommand::can_id(node_id), tjc::hal::kCanStdIdMax, false},
       {protocol::UpdateData::can_id(node_id), tjc::hal::kCanStdIdMax, false}}};
  const auto open = [&] {
    return bxcan.open(plan.config) == tjc::hal::CanStatus::ok && can.set_filters(filters);
  };
  bool can_ok = plan.on_bus && open();
  if (plan.on_bus) {
    t << "can: " << (can_ok ? "on the bus" : "init timeout, retried every second");
  } else {
    t << "can: off the bus: fault no_crystal (+-" << plan.clock_ppm
      << " ppm, the bit timing takes +-" << plan.needed_ppm << ")";
  }
  say(t);
  static boot::BootloaderNode<FlashT, CanT> loader{flash, can, boot::kStm32f405Slot, node_id,
                                                   reason};
  t << "bootloader: waiting for an update";
  say(t);

  uint64_t now_us = 0;
  uint32_t last = us.now_us32();
  uint64_t retry_at = kCanRetryUs;
  for (;;) {
    watchdog.feed();
    const uint32_t n = us.now_us32();
    now_us += n - last;
    last = n;
    if (!can_ok) {
      if (plan.on_bus && now_us >= retry_at) {
        retry_at = now_us + kCanRetryUs;
        can_ok = open();
      }
      continue;
    }
    can.set_time(now_us);
    if (loader.service(now_us) == boot::BootAction::none) continue;
    // reset or boot (a verified image): the answers out of the queue and their mailboxes, then
    // the decision again.
    const uint32_t flush_start = us.now_us32();
    while (!loader.flush() && us.now_us32() - flush_start < 50'000u) {  // 11 frames: 1.5 ms
    }
    (void)f4::wait_bits(f4::mmio::can<f4::addr::kCan1>().TSR, f4::can::kTsrTmeAll,
                        f4::can::kTsrTmeAll, 100'000);
    t << "bootloader: reset (rx overruns " << static_cast<uint32_t>(can.stats().rx_dropped)
      << ", answers lost " << loader.tx_failures() << ")";
    say(t);
    drain_console();
    tjc::target::system_reset();
  }
}

}  // namespace

extern "C" int tjc_board_main() {
  const bool asked = tjc::board::take_boot_request();
  auto& rcc = f4::mmio::rcc();
  f4::set_bits(rcc.AHB1ENR, f4::rcc::kAhb1GpioA | f4::rcc::kAhb1GpioB);
  f4::set_bits(rcc.APB2ENR, f4::rcc::kApb2Usart1);
  f4::configure_pin(f4::mmio::gpio<f4::addr::kGpioA>(), 9, f4::gpio::Mode::alternate, 7);
  g_console.init(kResetClockHz, 115200);
  Text t;
  t << "tjc bootloader stm32f405";
  say(t);

  static FlashT flash{f4::mmio::flash(), {}, busy_polls(kResetClockHz)};
  const boot::BootDecision d = boot::decide_boot(flash, boot::kStm32f405Slot, asked);
  if (!d.jump) stay(t, d.reason);
  const uint32_t vectors = d.header.load_address;
  const uint32_t sp = f4::MmioMemory::read32(vectors);
  const uint32_t pc = f4::MmioMemory::read32(vectors + 4u);
  if (!vectors_plausible(d.header, sp, pc)) stay(t, protocol::UpdateResult::bad_header);
  t << "boot: application at ";
  t.hex(vectors, 8) << " firmware " << (d.header.firmware_version >> 16) << '.'
                    << ((d.header.firmware_version >> 8) & 0xFFu) << '.'
                    << (d.header.firmware_version & 0xFFu);
  if (d.trial != 0) {
    t << " (trial " << d.trial << " of " << boot::field::kTrialWords << ")";
  } else {
    t << " (confirmed)";
  }
  say(t);
  drain_console();
  WatchdogT watchdog{f4::mmio::iwdg()};
  (void)watchdog.start(kJumpIwdg.prescaler_code, kJumpIwdg.reload);
  jump(vectors, sp, pc);
}
