// bxCAN (RM0090 32) and flash programming (RM0090 3.6) against register fakes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <map>

#include "fake_bxcan.hpp"
#include "fake_registers.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/flash.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::hal::CanFrame;
using tjc::hal::CanStatus;
using tjc::test::FakeBus;
using tjc::test::FakeReg;
using CanRegs = f4::CanBlock<FakeReg>;

namespace {

static_assert(tjc::hal::CanPort<f4::BxCan<CanRegs>>);
static_assert(tjc::hal::RecoverableCanPort<f4::BxCan<CanRegs>>);

struct CanFixture : tjc::test::FakeBxCan {
  CanFixture() {
    can.MCR.value = f4::can::kMcrSleep;  // reset value: sleep
    can.MSR.value = f4::can::kMsrSlak;
  }
};

TEST(Stm32BxCan, OpenEntersInitSetsBitTimingFiltersAndLeaves) {
  CanFixture f;
  f4::BxCan<CanRegs> port(f.can);
  EXPECT_EQ(port.send(CanFrame{}), CanStatus::not_open);
  ASSERT_EQ(port.open(f4::BxCanConfig{}), CanStatus::ok);
  // 1 Mbit/s at 42 MHz: BRP 3 (code 2), TS1 11 (code 10), TS2 2 (code 1), SJW 1 (code 0).
  EXPECT_EQ(f.can.BTR.value, 0x001A'0002u);
  EXPECT_EQ(f.can.MCR.value & (f4::can::kMcrInrq | f4::can::kMcrSleep), 0u);
  EXPECT_TRUE(f.can.MCR.value & f4::can::kMcrTxfp);  // chronological TX order
  EXPECT_EQ(f.can.IER.value & f4::can::kIerFmpie0, f4::can::kIerFmpie0);
  // Accept-all filter: bank 0, mask 0, 32-bit, FIFO 0, active; filter init left.
  EXPECT_EQ(f.can.FA1R.value, 1u);
  EXPECT_EQ(f.can.FS1R.value & 1u, 1u);
  EXPECT_EQ(f.can.FB[0].FR2.value, 0u);
  EXPECT_EQ(f.can.FMR.value & f4::can::kFmrFinit, 0u);
  // Sequence: INRQ set before BTR, BTR before INRQ cleared.
  const long inrq = f.bus.first_write("CAN", 0x000, f4::can::kMcrInrq, f4::can::kMcrInrq);
  const long btr = f.bus.first_write("CAN", 0x01C);
  const long leave =
      f.bus.first_write("CAN", 0x000, f4::can::kMcrInrq | f4::can::kMcrTxfp, f4::can::kMcrTxfp);
  EXPECT_LT(inrq, btr);
  EXPECT_LT(btr, leave);
}

TEST(Stm32BxCan, OpenFailsCleanlyWithoutAcknowledge) {
  CanFixture f;
  f.acknowledges = false;  // QEMU: bxCAN registers read 0
  f4::BxCan<CanRegs> port(f.can);
  f4::BxCanConfig c;
  c.init_budget = 100;
  EXPECT_EQ(port.open(c), CanStatus::io_error);
  EXPECT_EQ(port.send(CanFrame{}), CanStatus::not_open);
}

// A bus stuck dominant at boot (INAK never follows): the port stays closed, and a later open()
// (the board retries) joins the bus once it is free.
TEST(Stm32BxCan, OpenCanBeRetriedAfterAnInitTimeout) {
  CanFixture f;
  f.acknowledges = false;
  f4::BxCan<CanRegs> port(f.can);
  f4::BxCanConfig c;
  c.init_budget = 100;
  ASSERT_EQ(port.open(c), CanStatus::io_error);
  f.acknowledges = true;
  ASSERT_EQ(port.open(c), CanStatus::ok);
  EXPECT_EQ(f.can.MCR.value & f4::can::kMcrInrq, 0u);
  EXPECT_EQ(port.send(CanFrame{}), CanStatus::ok);
}

// The bit timing follows the clock that runs: 42 MHz APB1 (crystal) gives the 1 + 11 + 2 at
// prescaler 3; the HSI's 16 MHz would give 1 + 13 + 2 at prescaler 1, but its +-1 % is outside
// the ~0.36 % the timing tolerates at 1 Mbit/s: off the bus. The fallback's timing used to be
// the 42 MHz one (~381 kbit/s at 16 MHz).
TEST(Stm32BxCan, BitTimingFromTheRunningClockAndOffTheBusWithoutACrystal) {
  const f4::BxCanTimingPlan t42 = f4::plan_can_timing(42'000'000, 1'000'000);
  ASSERT_TRUE(t42.valid);
  EXPECT_EQ(t42.timing.prescaler, 3u);
  EXPECT_EQ(t42.timing.ts1, 11u);
  EXPECT_EQ(t42.timing.ts2, 2u);
  EXPECT_EQ(t42.timing.sjw, 1u);
  EXPECT_EQ(t42.tolerance_ppm, 3571u);  // SJW / (20 x 14 tq)
  const f4::BxCanTimingPlan t16 = f4::plan_can_timing(16'000'000, 1'000'000);
  ASSERT_TRUE(t16.valid);
  EXPECT_EQ(t16.timing.prescaler, 1u);
  EXPECT_EQ(t16.timing.ts1, 13u);
  EXPECT_EQ(t16.timing.ts2, 2u);
  const f4::BxCanTimingPlan t500 = f4::plan_can_timing(42'000'000, 500'000);
  ASSERT_TRUE(t500.valid);
  EXPECT_EQ(42'000'000u / (t500.timing.prescaler * (1 + t500.timing.ts1 + t500.timing.ts2)),
            500'000u);
  EXPECT_FALSE(f4::plan_can_timing(7'000'000, 1'000'000).valid);  // 7 tq per bit at most
  EXPECT_FALSE(f4::plan_can_timing(42'000'000, 0).valid);

  f4::ClockResult crystal;
  crystal.source = f4::ClockSource::pll_hse;
  crystal.pclk1_hz = 42'000'000;
  crystal.tolerance_ppm = 100;
  const f4::BxCanClockPlan on = f4::plan_can_for_clock(crystal, 1'000'000);
  ASSERT_TRUE(on.on_bus);
  CanFixture f;
  f4::BxCan<CanRegs> port(f.can);
  ASSERT_EQ(port.open(on.config), CanStatus::ok);
  EXPECT_EQ(f.can.BTR.value, 0x001A'0002u);

  const f4::ClockResult hsi{};  // the fallback: 16 MHz, +-1 %
  const f4::BxCanClockPlan off = f4::plan_can_for_clock(hsi, 1'000'000);
  EXPECT_FALSE(off.on_bus);
  EXPECT_EQ(off.config.timing.prescaler, 1u);  // the timing it would have: 16 MHz, 16 tq
  EXPECT_EQ(off.clock_ppm, f4::kHsiTolerancePpm);
  EXPECT_LT(off.needed_ppm, off.clock_ppm);
  // At 125 kbit/s the HSI's timing is wider but still not +-1 %: still off.
  EXPECT_FALSE(f4::plan_can_for_clock(hsi, 125'000).on_bus);
}

TEST(Stm32BxCan, SendLoadsTheFreeMailboxWithTxrqLast) {
  CanFixture f;
  f4::BxCan<CanRegs> port(f.can);
  ASSERT_EQ(port.open(f4::BxCanConfig{}), CanStatus::ok);
  CanFrame fr;
  fr.id = 0x123;
  fr.length = 6;
  for (uint8_t i = 0; i < 6; ++i) fr.data[i] = static_cast<uint8_t>(0x10 + i);
  f.can.TSR.value = f4::can::tsr_tme(1) | f4::can::tsr_tme(2) | (1u << f4::can::kTsrCodeShift);
  f.bus.clear();
  ASSERT_EQ(port.send(fr), CanStatus::ok);
  auto& mb = f.can.TX[1];
  EXPECT_EQ(mb.TDTR.value, 6u);
  EXPECT_EQ(mb.TDLR.value, 0x1312'1110u);
  EXPECT_EQ(mb.TDHR.value, 0x0000'1514u);
  EXPECT_EQ(mb.TIR.value, (0x123u << 21) | f4::can::kIrTxrq);
  const auto w = f.bus.writes();
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w.back().offset, 0x180u + 0x10u);  // TIR of mailbox 1, the last write
  fr.extended = true;
  fr.id = 0x1ABC'DEF0;
  f.can.TSR.value = f4::can::tsr_tme(0);
  ASSERT_EQ(port.send(fr), CanStatus::ok);
  EXPECT_EQ(f.can.TX[0].TIR.value, (0x1ABC'DEF0u << 3) | f4::can::kIrIde | f4::can::kIrTxrq);
  f.can.TSR.value = 0;  // no empty mailbox
  EXPECT_EQ(port.send(fr), CanStatus::would_block);
  fr.extended = false;
  fr.id = 0x800;  // 12 bits: not a standard identifier
  f.can.TSR.value = f4::can::kTsrTmeAll;
  EXPECT_EQ(port.send(fr), CanStatus::invalid_frame);
  fr.id = 1;
  fr.fd = true;
  fr.length = 12;
  EXPECT_EQ(port.send(fr), CanStatus::invalid_frame);  // no FD on bxCAN
  f.can.ESR.value = f4::can::kEsrBoff;
  fr.fd = false;
  fr.length = 1;
  EXPECT_EQ(port.send(fr), CanStatus::bus_off);
  EXPECT_EQ(port.stats().tx_frames, 2u);
}

TEST(Stm32BxCan, RxInterruptDrainsFifoIntoTheRingAndReleasesMailboxes) {
  CanFixture f;
  f4::BxCan<CanRegs, 4> port(f.can);
  ASSERT_EQ(port.open(f4::BxCanConfig{}), CanStatus::ok);
  // A two-message FIFO behind the output mailbox; RFOM releases one.
  std::vector<std::array<uint32_t, 4>> fifo = {
      {(0x321u << 21), 3u, 0x00CC'BBAAu, 0},
      {(0x1234'5678u << 3) | f4::can::kIrIde | f4::can::kIrRtr, 2u, 0, 0}};
  auto load = [&] {
    f.can.RF0R.value = static_cast<uint32_t>(std::min<std::size_t>(fifo.size(), 3));  // 3 deep
    if (!fifo.empty()) {
      f.can.RX[0].RIR.value = fifo[0][0];
      f.can.RX[0].RDTR.value = fifo[0][1];
      f.can.RX[0].RDLR.value = fifo[0][2];
      f.can.RX[0].RDHR.value = fifo[0][3];
    }
  };
  f.bus.on_write(f.can.RF0R, [&](uint32_t v) {
    if (v & f4::can::kRfrRfom) fifo.erase(fifo.begin());
    load();
  });
  load();
  port.on_rx_interrupt(777);
  EXPECT_EQ(f.bus.writes_to("CAN", 0x00C).size(), 2u);  // two RFOM0
  CanFrame fr;
  ASSERT_EQ(port.receive(fr), CanStatus::ok);
  EXPECT_EQ(fr.id, 0x321u);
  EXPECT_FALSE(fr.extended);
  EXPECT_EQ(fr.length, 3);
  EXPECT_EQ(fr.data[0], 0xAA);
  EXPECT_EQ(fr.data[2], 0xCC);
  EXPECT_EQ(fr.timestamp_us, 777u);
  ASSERT_EQ(port.receive(fr), CanStatus::ok);
  EXPECT_EQ(fr.id, 0x1234'5678u);
  EXPECT_TRUE(fr.extended);
  EXPECT_TRUE(fr.remote);
  EXPECT_EQ(port.receive(fr), CanStatus::would_block);
  // Ring full: counted as dropped, reported as rx_overflow.
  for (int i = 0; i < 6; ++i) fifo.push_back({(0x10u << 21), 0, 0, 0});
  load();
  port.on_rx_interrupt();  // takes 3 (the FIFO depth per interrupt)
  port.on_rx_interrupt();  // 3 more: the ring (4) overflows by 2
  EXPECT_EQ(port.stats().rx_frames, 6u);
  EXPECT_EQ(port.stats().rx_dropped, 2u);
  tjc::hal::CanEvent ev;
  ASSERT_TRUE(port.poll_event(ev));
  EXPECT_EQ(ev.kind, tjc::hal::CanEventKind::rx_overflow);
}

TEST(Stm32BxCan, FiltersAreMaskModeBanksWithIdeCompared) {
  CanFixture f;
  f4::BxCan<CanRegs> port(f.can);
  ASSERT_EQ(port.open(f4::BxCanConfig{}), CanStatus::ok);
  const std::array<tjc::hal::CanFilter, 2> filters{
      {{0x100, 0x700, false}, {0x18FF'0000, 0x1FFF'0000, true}}};
  ASSERT_TRUE(port.set_filters(filters));
  EXPECT_EQ(f.can.FB[0].FR1.value, 0x100u << 21);
  EXPECT_EQ(f.can.FB[0].FR2.value, (0x700u << 21) | f4::can::kIrIde);
  EXPECT_EQ(f.can.FB[1].FR1.value, (0x18FF'0000u << 3) | f4::can::kIrIde);
  EXPECT_EQ(f.can.FB[1].FR2.value, (0x1FFF'0000u << 3) | f4::can::kIrIde);
  EXPECT_EQ(f.can.FA1R.value, 0x3u);
  EXPECT_EQ(f.can.FS1R.value & 0x3u, 0x3u);
  EXPECT_EQ(f.can.FM1R.value & 0x3u, 0u);
  EXPECT_EQ(f.can.FFA1R.value & 0x3u, 0u);
  // FINIT set before the banks are written, cleared after FA1R.
  const long finit = f.bus.first_write("CAN", 0x200, 1, 1);
  const long bank = f.bus.first_write("CAN", 0x240);
  EXPECT_LT(finit, f.bus.first_write("CAN", 0x240 + 4 * 2));
  (void)bank;
  EXPECT_EQ(f.can.FMR.value & 1u, 0u);
  std::array<tjc::hal::CanFilter, 15> many{};
  EXPECT_FALSE(port.set_filters(many));  // more than the 14 banks of CAN1
  const std::array<tjc::hal::CanFilter, 1> bad{{{0x800, 0x7FF, false}}};
  EXPECT_FALSE(port.set_filters(bad));
  EXPECT_EQ(f.can.FA1R.value, 0x3u);  // the previous list stays
}

TEST(Stm32BxCan, ErrorInterruptReportsLecAndStateChanges) {
  CanFixture f;
  f4::BxCan<CanRegs> port(f.can);
  ASSERT_EQ(port.open(f4::BxCanConfig{}), CanStatus::ok);
  // Only LEC is writable in ESR (RM0090 32.9.2): the fake keeps the rest.
  f.bus.on_write(f.can.ESR, [&](uint32_t v) {
    f.can.ESR.value = (f.bus.old_value & ~f4::can::kEsrLecMask) | (v & f4::can::kEsrLecMask);
  });
  f.can.ESR.value = (3u << 4) | (130u << 16) | f4::can::kEsrEpvf | f4::can::kEsrEwgf;  // ACK
  port.on_error_interrupt(5);
  tjc::hal::CanEvent ev;
  ASSERT_TRUE(port.poll_event(ev));
  EXPECT_EQ(ev.kind, tjc::hal::CanEventKind::bus_error);
  EXPECT_EQ(ev.error, tjc::hal::CanErrorType::ack);
  EXPECT_EQ(ev.counters.tx, 130u);
  ASSERT_TRUE(port.poll_event(ev));
  EXPECT_EQ(ev.kind, tjc::hal::CanEventKind::state_changed);
  EXPECT_EQ(ev.state, tjc::hal::CanBusState::error_passive);
  EXPECT_EQ(f.bus.writes_to("CAN", 0x004).back(), f4::can::kMsrErri);
  f.can.ESR.value = f4::can::kEsrBoff;
  EXPECT_EQ(port.state(), tjc::hal::CanBusState::bus_off);
  f.bus.clear();
  EXPECT_TRUE(port.recover());  // via initialisation mode
  EXPECT_GE(f.bus.first_write("CAN", 0x000, f4::can::kMcrInrq, f4::can::kMcrInrq), 0);
}

// Flash: a fake controller with BSY for a few polls and a fake memory.
struct FlashFixture {
  FakeBus bus;
  f4::FlashBlock<FakeReg> fl{};
  int busy_polls = 0;
  FlashFixture() {
    bus.add_block(fl, "FLASH");
    fl.CR.value = f4::flash::kCrLock;
    bus.on_write(fl.KEYR, [this](uint32_t v) {
      static uint32_t last = 0;
      if (last == f4::flash::kKey1 && v == f4::flash::kKey2) fl.CR.value &= ~f4::flash::kCrLock;
      last = v;
    });
    bus.on_write(fl.CR, [this](uint32_t v) {
      if (v & f4::flash::kCrStrt) {
        busy_polls = 3;
        fl.SR.value |= f4::flash::kSrBsy;
      }
    });
    bus.on_write(fl.SR, [this](uint32_t v) { fl.SR.value = bus.old_value & ~v; });  // rc_w1
    bus.on_read(fl.SR, [this] {
      if (busy_polls > 0 && --busy_polls == 0) fl.SR.value &= ~f4::flash::kSrBsy;
    });
  }
};
struct FakeMemory {
  std::map<uint32_t, uint32_t>* cells;
  void write32(uint32_t a, uint32_t v) { (*cells)[a] = v; }
  uint32_t read32(uint32_t a) const {
    auto it = cells->find(a);
    return it == cells->end() ? 0xFFFF'FFFFu : it->second;
  }
};

TEST(Stm32Flash, UnlockEraseProgramLock) {
  FlashFixture f;
  std::map<uint32_t, uint32_t> mem;
  f4::FlashSectors<f4::FlashBlock<FakeReg>, FakeMemory> flash(f.fl, FakeMemory{&mem}, 1000);
  EXPECT_EQ(flash.erase_sector(5), f4::FlashStatus::locked);
  ASSERT_EQ(flash.unlock(), f4::FlashStatus::ok);
  const std::vector<uint32_t> keys = f.bus.writes_to("FLASH", 0x04);
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0], 0x4567'0123u);
  EXPECT_EQ(keys[1], 0xCDEF'89ABu);
  f.bus.clear();
  ASSERT_EQ(flash.erase_sector(5), f4::FlashStatus::ok);
  const std::vector<uint32_t> cr = f.bus.writes_to("FLASH", 0x10);
  ASSERT_GE(cr.size(), 3u);
  EXPECT_EQ(cr[0], f4::flash::kCrSer | (5u << 3) | f4::flash::kCrPsizeX32);
  EXPECT_EQ(cr[1], cr[0] | f4::flash::kCrStrt);
  EXPECT_EQ(cr.back() & (f4::flash::kCrSer | f4::flash::kCrSnbMask), 0u);
  EXPECT_EQ(f4::flash_sector_address(5), 0x0802'0000u);
  EXPECT_EQ(f4::flash_sector_address(4), 0x0801'0000u);
  EXPECT_EQ(f4::flash_sector_size(11), 0x2'0000u);
  f.bus.clear();
  const std::array<uint32_t, 3> words{0x11111111u, 0x22222222u, 0xDEADBEEFu};
  ASSERT_EQ(flash.program(0x0802'0000, words), f4::FlashStatus::ok);
  EXPECT_EQ(mem[0x0802'0008], 0xDEADBEEFu);
  EXPECT_EQ(f.bus.writes_to("FLASH", 0x10).front(), f4::flash::kCrPg | f4::flash::kCrPsizeX32);
  EXPECT_EQ(f.fl.CR.value & f4::flash::kCrPg, 0u);
  EXPECT_EQ(flash.program(0x0802'0002, words), f4::FlashStatus::bad_address);
  EXPECT_EQ(flash.program(0x2000'0000, words), f4::FlashStatus::bad_address);
  EXPECT_EQ(flash.erase_sector(12), f4::FlashStatus::bad_sector);
  // The controller raises a programming sequence error during the erase.
  f.bus.on_write(f.fl.CR, [&](uint32_t v) {
    if (v & f4::flash::kCrStrt) f.fl.SR.value |= f4::flash::kSrPgserr;
  });
  EXPECT_EQ(flash.erase_sector(6), f4::FlashStatus::error);
  flash.lock();
  EXPECT_TRUE(f.fl.CR.value & f4::flash::kCrLock);
}

TEST(Stm32Flash, BusyForeverTimesOut) {
  FlashFixture f;
  std::map<uint32_t, uint32_t> mem;
  f4::FlashSectors<f4::FlashBlock<FakeReg>, FakeMemory> flash(f.fl, FakeMemory{&mem}, 50);
  ASSERT_EQ(flash.unlock(), f4::FlashStatus::ok);
  f.fl.SR.value = f4::flash::kSrBsy;
  f.bus.on_read(f.fl.SR, [] {});
  EXPECT_EQ(flash.erase_sector(5), f4::FlashStatus::busy_timeout);
}

}  // namespace
