// Clock tree and timers against register fakes: the RM0090 sequences, the bounded waits and the
// fallback to HSI when the oscillator or the PLL never reports ready (as in QEMU).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "fake_registers.hpp"
#include "hal/stm32f4/clock.hpp"
#include "hal/stm32f4/timers.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::test::FakeBus;
using tjc::test::FakeReg;

namespace {

struct ClockFixture {
  FakeBus bus;
  f4::RccBlock<FakeReg> rcc{};
  f4::FlashBlock<FakeReg> flash{};
  f4::PwrBlock<FakeReg> pwr{};
  ClockFixture() {
    bus.add_block(rcc, "RCC");
    bus.add_block(flash, "FLASH");
    bus.add_block(pwr, "PWR");
  }
  // A working RCC: ready flags follow their enable bits, SWS follows SW.
  void behave_like_silicon(bool hse_works = true, bool pll_works = true) {
    bus.on_write(rcc.CR, [this, hse_works, pll_works](uint32_t v) {
      uint32_t r = v & ~(f4::rcc::kCrHseRdy | f4::rcc::kCrPllRdy | f4::rcc::kCrHsiRdy);
      if (v & f4::rcc::kCrHsiOn) r |= f4::rcc::kCrHsiRdy;
      if (hse_works && (v & f4::rcc::kCrHseOn)) r |= f4::rcc::kCrHseRdy;
      if (pll_works && (v & f4::rcc::kCrPllOn)) r |= f4::rcc::kCrPllRdy;
      rcc.CR.value = r;
    });
    bus.on_write(rcc.CFGR, [this](uint32_t v) {
      rcc.CFGR.value = (v & ~f4::rcc::kCfgrSwsMask) | ((v & f4::rcc::kCfgrSwMask) << 2);
    });
  }
};

TEST(Stm32Clock, ReachesPll168MHzFromHseInTheManualsOrder) {
  ClockFixture f;
  f.behave_like_silicon();
  f.rcc.CR.value = f4::rcc::kCrHsiOn | f4::rcc::kCrHsiRdy;  // reset state
  const f4::ClockResult r = f4::configure_clock_168mhz(f.rcc, f.flash, f.pwr, f4::ClockConfig{});
  EXPECT_EQ(r.source, f4::ClockSource::pll_hse);
  EXPECT_EQ(r.failure, f4::ClockFailure::none);
  EXPECT_EQ(r.sysclk_hz, 168'000'000u);
  EXPECT_EQ(r.pclk1_hz, 42'000'000u);
  EXPECT_EQ(r.pclk2_hz, 84'000'000u);
  EXPECT_EQ(r.tim_apb1_hz, 84'000'000u);
  // PLLM = 4 (2 MHz VCO input, RM0090's recommendation), PLLN = 168 (336 MHz VCO), PLLP = 2
  // (code 0), PLLQ = 7, source HSE (RM0090 7.3.2).
  EXPECT_EQ(f.rcc.PLLCFGR.value, 4u | (168u << 6) | (0u << 16) | (7u << 24) | (1u << 22));
  EXPECT_EQ(r.tolerance_ppm, f4::ClockConfig{}.hse_tolerance_ppm);
  EXPECT_EQ(f.flash.ACR.value & 0x7u, 5u);
  EXPECT_TRUE(f.flash.ACR.value & (f4::flash::kAcrPrften | f4::flash::kAcrIcen));
  EXPECT_EQ(f.rcc.CFGR.value & f4::rcc::kCfgrPpre1Mask, f4::rcc::kCfgrPpre1Div4);
  EXPECT_EQ(f.rcc.CFGR.value & f4::rcc::kCfgrPpre2Mask, f4::rcc::kCfgrPpre2Div2);
  EXPECT_EQ(f.rcc.CFGR.value & f4::rcc::kCfgrSwMask, f4::rcc::kCfgrSwPll);
  EXPECT_TRUE(f.pwr.CR.value & f4::pwr::kCrVos);
  // Order: PWR clock + VOS, HSE on, PLL configured while off, PLL on, wait states, then SW = PLL.
  const long vos = f.bus.first_write("PWR", 0x00, f4::pwr::kCrVos, f4::pwr::kCrVos);
  const long hse = f.bus.first_write("RCC", 0x00, f4::rcc::kCrHseOn, f4::rcc::kCrHseOn);
  const long pllcfg = f.bus.first_write("RCC", 0x04);
  const long pllon = f.bus.first_write("RCC", 0x00, f4::rcc::kCrPllOn, f4::rcc::kCrPllOn);
  const long acr = f.bus.first_write("FLASH", 0x00, 0x7u, 5u);
  const long sw = f.bus.first_write("RCC", 0x08, f4::rcc::kCfgrSwMask, f4::rcc::kCfgrSwPll);
  ASSERT_GE(vos, 0);
  EXPECT_LT(vos, hse);
  EXPECT_LT(hse, pllcfg);
  EXPECT_LT(pllcfg, pllon);
  EXPECT_LT(pllon, acr);
  EXPECT_LT(acr, sw);
}

// The clock security system goes on once the crystal runs, never before (CSSON with a stopped
// HSE would switch to HSI at once), and is off again on every fallback.
TEST(Stm32Clock, ClockSecuritySystemOnAfterHserdyOnly) {
  ClockFixture f;
  f.behave_like_silicon();
  long hserdy_seen = -1;
  f.bus.on_read(f.rcc.CR, [&] {
    if (hserdy_seen < 0 && (f.rcc.CR.value & f4::rcc::kCrHseRdy) != 0) {
      hserdy_seen = static_cast<long>(f.bus.log.size());
    }
  });
  ASSERT_EQ(f4::configure_clock_168mhz(f.rcc, f.flash, f.pwr, f4::ClockConfig{}).failure,
            f4::ClockFailure::none);
  const long css = f.bus.first_write("RCC", 0x00, f4::rcc::kCrCssOn, f4::rcc::kCrCssOn);
  ASSERT_GE(css, 0);
  ASSERT_GE(hserdy_seen, 0);
  EXPECT_GT(css, hserdy_seen);
  EXPECT_TRUE(f.rcc.CR.value & f4::rcc::kCrCssOn);

  ClockFixture g;
  g.behave_like_silicon(true, false);  // the PLL never locks: back on HSI, CSS off with the HSE
  f4::ClockConfig c;
  c.ready_budget = 100;
  EXPECT_EQ(f4::configure_clock_168mhz(g.rcc, g.flash, g.pwr, c).failure,
            f4::ClockFailure::pll_timeout);
  EXPECT_EQ(g.rcc.CR.value & f4::rcc::kCrCssOn, 0u);
  ClockFixture h;
  h.behave_like_silicon(false, true);
  EXPECT_EQ(f4::configure_clock_168mhz(h.rcc, h.flash, h.pwr, c).failure,
            f4::ClockFailure::hse_timeout);
  EXPECT_EQ(h.bus.first_write("RCC", 0x00, f4::rcc::kCrCssOn, f4::rcc::kCrCssOn), -1);
}

TEST(Stm32Clock, CssInterruptIsClearedByCssc) {
  ClockFixture f;
  f.rcc.CIR.value = f4::rcc::kCirCssf;
  f.bus.on_write(f.rcc.CIR, [&](uint32_t v) {
    f.rcc.CIR.value = (v & f4::rcc::kCirCssc) != 0 ? 0u : f.bus.old_value;
  });
  EXPECT_TRUE(f4::clear_css_interrupt(f.rcc));
  EXPECT_EQ(f.rcc.CIR.value & f4::rcc::kCirCssf, 0u);
  EXPECT_FALSE(f4::clear_css_interrupt(f.rcc));
}

// Every crystal the plan accepts gives a PLL input of 1..2 MHz (2 MHz where it divides), a VCO of
// 100..432 MHz, 168 MHz and 48 MHz; the rest is refused, and the clock setup then leaves the HSE
// and the PLL alone.
TEST(Stm32Clock, PllPlanChecksTheCrystal) {
  for (const uint32_t hse : {4'000'000u, 8'000'000u, 12'000'000u, 16'000'000u, 24'000'000u,
                             25'000'000u, 26'000'000u, 5'000'000u}) {
    const f4::PllPlan p = f4::plan_pll(hse);
    ASSERT_TRUE(p.valid) << hse;
    EXPECT_EQ(p.vco_in_hz, hse % 2'000'000u == 0 ? 2'000'000u : 1'000'000u) << hse;
    EXPECT_EQ(hse / p.m, p.vco_in_hz) << hse;
    EXPECT_EQ(hse % p.m, 0u) << hse;
    EXPECT_EQ(uint64_t{hse} / p.m * p.n / p.p, 168'000'000u) << hse;
    EXPECT_EQ(uint64_t{hse} / p.m * p.n / p.q, 48'000'000u) << hse;
    EXPECT_GE(p.m, 2u);
    EXPECT_LE(p.m, 63u);
  }
  for (const uint32_t hse : {0u, 3'000'000u, 27'000'000u, 8'500'000u, 8'000'001u, 1'000'000u}) {
    EXPECT_FALSE(f4::plan_pll(hse).valid) << hse;
  }
  EXPECT_FALSE(f4::plan_pll(1'000'000u, true).valid);  // an external clock: M would be 1
  EXPECT_EQ(f4::plan_pll(2'000'000u, true).m, 2u);     // 1 MHz input
  EXPECT_TRUE(f4::plan_pll(50'000'000u, true).valid);
  EXPECT_FALSE(f4::plan_pll(50'000'000u).valid);  // a crystal: 26 MHz at most
  static_assert(f4::plan_pll(8'000'000u).m == 4 && f4::plan_pll(8'000'000u).n == 168);

  ClockFixture f;
  f.behave_like_silicon();
  f4::ClockConfig c;
  c.hse_hz = 8'500'000;
  const f4::ClockResult r = f4::configure_clock_168mhz(f.rcc, f.flash, f.pwr, c);
  EXPECT_EQ(r.failure, f4::ClockFailure::bad_crystal);
  EXPECT_EQ(r.source, f4::ClockSource::hsi);
  EXPECT_EQ(r.tolerance_ppm, f4::kHsiTolerancePpm);
  EXPECT_TRUE(f.bus.writes().empty()) << "nothing touched";
}

TEST(Stm32Clock, StubRccTimesOutAndStaysOnHsi) {
  ClockFixture f;  // no hooks: ready flags never set (QEMU's RCC)
  f4::ClockConfig c;
  c.ready_budget = 1000;
  const f4::ClockResult r = f4::configure_clock_168mhz(f.rcc, f.flash, f.pwr, c);
  EXPECT_EQ(r.source, f4::ClockSource::hsi);
  EXPECT_EQ(r.failure, f4::ClockFailure::hse_timeout);
  EXPECT_EQ(r.sysclk_hz, 16'000'000u);
  EXPECT_EQ(r.tim_apb1_hz, 16'000'000u);
  EXPECT_EQ(f.rcc.CR.value & (f4::rcc::kCrHseOn | f4::rcc::kCrPllOn), 0u);  // both off again
  EXPECT_EQ(f.rcc.CFGR.value & f4::rcc::kCfgrSwMask, f4::rcc::kCfgrSwHsi);
  EXPECT_EQ(f.bus.first_write("RCC", 0x04), -1);  // the PLL was never touched
  EXPECT_EQ(f.flash.ACR.value & 0x7u, 0u);        // no wait states for 16 MHz
  // The wait is bounded: about ready_budget polls of CR, not more.
  std::size_t polls = 0;
  for (const auto& a : f.bus.log) polls += (!a.write && a.block == "RCC" && a.offset == 0) ? 1 : 0;
  EXPECT_LT(polls, 1100u + 50'100u);
}

TEST(Stm32Clock, PllThatNeverLocksFallsBack) {
  ClockFixture f;
  f.behave_like_silicon(true, false);
  f4::ClockConfig c;
  c.ready_budget = 100;
  const f4::ClockResult r = f4::configure_clock_168mhz(f.rcc, f.flash, f.pwr, c);
  EXPECT_EQ(r.failure, f4::ClockFailure::pll_timeout);
  EXPECT_EQ(r.source, f4::ClockSource::hsi);
  EXPECT_EQ(f.rcc.CR.value & (f4::rcc::kCrHseOn | f4::rcc::kCrPllOn), 0u);
}

// A pin's mode is written last; an output's level first (BSRR), so a chip select is high before
// the pin drives (the reset ODR is 0: it used to be low, selecting the encoder, until init()).
// The pull goes into PUPDR (MISO's pull-up).
TEST(Stm32Gpio, OutputLevelAndPullBeforeTheMode) {
  FakeBus bus;
  f4::GpioBlock<FakeReg> g{};
  bus.add_block(g, "GPIO");
  using M = f4::gpio::Mode;
  f4::configure_pin(g, 4, M::output, 0, f4::gpio::Pull::none, true);
  const long bsrr = bus.first_write("GPIO", 0x18, ~0u, 1u << 4);
  const long moder = bus.first_write("GPIO", 0x00, 0x3u << 8, 0x1u << 8);
  ASSERT_GE(bsrr, 0);
  ASSERT_GE(moder, 0);
  EXPECT_LT(bsrr, moder);
  bus.clear();
  f4::configure_pin(g, 6, M::alternate, 5, f4::gpio::Pull::up);
  EXPECT_EQ((g.PUPDR.value >> 12) & 0x3u, 0x1u);
  EXPECT_EQ((g.AFR[0].value >> 24) & 0xFu, 5u);
  EXPECT_EQ((g.MODER.value >> 12) & 0x3u, 0x2u);
  EXPECT_LT(bus.first_write("GPIO", 0x0C), bus.first_write("GPIO", 0x00));
  EXPECT_TRUE(bus.writes_to("GPIO", 0x18).empty()) << "no BSRR write for a non-output";
  EXPECT_EQ((g.MODER.value >> 8) & 0x3u, 0x1u) << "pin 4 left as it was";
}

// A debugger halt stops TIM1 (its outputs then disabled: RM0090 17.3.20), the tick and clock
// timers, CAN1 and both watchdogs; never the motor encoder's TIM2 (it would miss motion).
TEST(Stm32Debug, FreezesTheDriveTimersAndWatchdogsOnHalt) {
  FakeBus bus;
  f4::DbgmcuBlock<FakeReg> d{};
  bus.add_block(d, "DBGMCU");
  f4::freeze_on_debug_halt(d);
  EXPECT_EQ(d.APB2_FZ.value & 0x1u, 0x1u);                                        // DBG_TIM1_STOP
  EXPECT_EQ(d.APB1_FZ.value & (1u << 12), 1u << 12);                              // DBG_IWDG_STOP
  EXPECT_EQ(d.APB1_FZ.value & ((1u << 1) | (1u << 25)), (1u << 1) | (1u << 25));  // TIM3, CAN1
  EXPECT_EQ(d.APB1_FZ.value & 1u, 0u);  // DBG_TIM2_STOP clear
}

struct TimFixture {
  FakeBus bus;
  f4::TimBlock<FakeReg> tim{};
  TimFixture() { bus.add_block(tim, "TIM"); }
};

TEST(Stm32ControlTimer, ProgramsOneKilohertzAndClearsUifBeforeTheHandler) {
  TimFixture f;
  f4::ControlTimerDriver<f4::TimBlock<FakeReg>> timer(f.tim, 84'000'000, false);
  static int calls = 0;
  calls = 0;
  ASSERT_TRUE(timer.start(
      1000, [](void*) { ++calls; }, nullptr));
  // 84 MHz / 1 kHz = 84000 = (PSC + 1)(ARR + 1) with ARR <= 0xFFFF: PSC 1, ARR 41999.
  EXPECT_EQ(f.tim.PSC.value, 1u);
  EXPECT_EQ(f.tim.ARR.value, 41'999u);
  EXPECT_EQ(f.tim.DIER.value, f4::tim::kDierUie);
  EXPECT_EQ(f.tim.CR1.value, f4::tim::kCr1Urs | f4::tim::kCr1Arpe | f4::tim::kCr1Cen);
  const std::vector<uint32_t> cr1 = f.bus.writes_to("TIM", 0x00);
  ASSERT_GE(cr1.size(), 2u);
  EXPECT_EQ(cr1.front(), 0u);  // stopped while configured
  EXPECT_LT(f.bus.first_write("TIM", 0x14, 1, 1),
            f.bus.first_write("TIM", 0x00, 1, 1));  // UG first

  f.tim.SR.value = 0;
  timer.on_interrupt();
  EXPECT_EQ(calls, 0);  // not an update: nothing
  f.tim.SR.value = f4::tim::kSrUif;
  f.bus.clear();
  f.bus.on_write(f.tim.SR, [&](uint32_t v) { f.tim.SR.value = f.tim.SR.value & v; });  // rc_w0
  timer.on_interrupt();
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(f.tim.SR.value & f4::tim::kSrUif, 0u);
  timer.stop();
  EXPECT_EQ(f.tim.CR1.value, 0u);
  EXPECT_EQ(f.tim.DIER.value, 0u);
}

TEST(Stm32ControlTimer, RejectsPeriodsItCannotMake) {
  TimFixture f;
  f4::ControlTimerDriver<f4::TimBlock<FakeReg>> timer(f.tim, 84'000'000, false);
  EXPECT_FALSE(timer.start(
      0, [](void*) {}, nullptr));
  EXPECT_FALSE(timer.start(1000, nullptr, nullptr));
  EXPECT_FALSE(timer.start(
      60'000'000, [](void*) {}, nullptr));  // 60 s: PSC would exceed 16 bits
  f4::ControlTimerDriver<f4::TimBlock<FakeReg>> qemu(f.tim, 1'000'000'000, false);
  ASSERT_TRUE(qemu.start(
      1000, [](void*) {}, nullptr));
  EXPECT_EQ((f.tim.PSC.value + 1) * (f.tim.ARR.value + 1), 1'000'000u);
}

TEST(Stm32EncoderTimer, EncoderModeThreeOnTheWhole32BitCounter) {
  TimFixture f;
  f4::EncoderTimer<f4::TimBlock<FakeReg>> enc(f.tim);
  enc.init(3);
  EXPECT_EQ(f.tim.SMCR.value, 3u);  // SMS = 011: both edges of TI1 and TI2
  EXPECT_EQ(f.tim.CCMR1.value, 0x0101u | (3u << 4) | (3u << 12));
  EXPECT_EQ(f.tim.ARR.value, 0xFFFF'FFFFu);  // it used to be a 16-bit timer's 0xFFFF
  EXPECT_EQ(f.tim.CR1.value & f4::tim::kCr1Cen, f4::tim::kCr1Cen);
  EXPECT_EQ(f.bus.writes_to("TIM", 0x00).front(), 0u);
  f.tim.CNT.value = 100;
  EXPECT_EQ(enc.read_counts(), 100);
  f.tim.CNT.value = 0xFFFF'FFFAu;  // backwards through zero
  EXPECT_EQ(enc.read_counts(), -6);
  f.bus.clear();
  EXPECT_EQ(enc.read_counts(), -6);  // one CNT read and nothing else
  ASSERT_EQ(f.bus.log.size(), 1u);
  EXPECT_EQ(f.bus.log[0].offset, 0x24u);
  EXPECT_FALSE(f.bus.log[0].write);
}

// The motion during a flash erase (the CPU stalls up to 2 s, no read meanwhile) is counted
// whole: a 16-bit counter extended in software lost every 65,536 counts of a step and turned a
// step of more than 32,767 into one the other way.
TEST(Stm32EncoderTimer, StepsBeyondSixteenBitsBetweenReadsAreExact) {
  TimFixture f;
  f4::EncoderTimer<f4::TimBlock<FakeReg>> enc(f.tim);
  enc.init(0, true);
  EXPECT_EQ(f.tim.CCER.value, f4::tim::kCcerCc1p);  // inverted direction
  EXPECT_EQ(f.tim.CCMR1.value, 0x0101u);            // no filter
  EXPECT_EQ(f.tim.CNT.value, 0u);
  int32_t total = 0;
  for (int32_t step : {40'000, 32'768, -100'000, 5 * 65'536 + 3, -1, 2'000'000, -2'100'000}) {
    f.tim.CNT.value += static_cast<uint32_t>(step);
    total += step;
    ASSERT_EQ(enc.read_counts(), total) << step;
    ASSERT_EQ(enc.read_counts() - (total - step), step) << step;
  }
  enc.init();
  EXPECT_EQ(enc.read_counts(), 0);
}

// TIM5 as the board's microsecond clock: 1 MHz from any whole-MHz timer clock (84 MHz on the
// board, 16 MHz on HSI, QEMU's 1 GHz), the prescaler loaded by UG before the counter runs.
TEST(Stm32MicrosecondCounter, CountsAtOneMegahertzFromAWholeMegahertzClock) {
  for (const uint32_t hz : {84'000'000u, 16'000'000u, 1'000'000'000u, 1'000'000u}) {
    TimFixture f;
    f4::MicrosecondCounter<f4::TimBlock<FakeReg>> us(f.tim);
    ASSERT_TRUE(us.start(hz));
    EXPECT_EQ(f.tim.PSC.value + 1, hz / 1'000'000u);
    EXPECT_EQ(f.tim.ARR.value, 0xFFFF'FFFFu);
    EXPECT_EQ(f.tim.CR1.value, f4::tim::kCr1Cen);
    EXPECT_LT(f.bus.first_write("TIM", 0x14, 1, 1), f.bus.first_write("TIM", 0x00, 1, 1))
        << "UG (the prescaler) before CEN";
    f.tim.CNT.value = 123456789;
    EXPECT_EQ(us.now_us32(), 123456789u);
  }
}

TEST(Stm32MicrosecondCounter, RefusesClocksItCannotDivideToOneMegahertz) {
  for (const uint32_t hz : {0u, 999'999u, 84'500'000u}) {
    TimFixture f;
    f4::MicrosecondCounter<f4::TimBlock<FakeReg>> us(f.tim);
    EXPECT_FALSE(us.start(hz)) << hz;
    EXPECT_TRUE(f.bus.writes_to("TIM", 0x00).empty()) << "the timer is left alone";
  }
}

// extend_us: the 64-bit time with the counter's low 32 bits nearest the coarse time, across the
// counter's wraps and with the coarse time behind or ahead by up to 35 minutes.
TEST(Stm32MicrosecondCounter, ExtendsTheWrappingCountByACoarseTime) {
  constexpr uint64_t kWrap = uint64_t{1} << 32;
  for (const uint64_t t : {uint64_t{0}, uint64_t{5'000}, kWrap - 1, kWrap, kWrap + 7, 5 * kWrap - 3,
                           uint64_t{1} << 50}) {
    for (const int64_t coarse_lag : {int64_t{0}, int64_t{999}, int64_t{-999}, int64_t{3'000'000},
                                     int64_t{-2'000'000'000}, int64_t{2'000'000'000}}) {
      if (coarse_lag > 0 && static_cast<uint64_t>(coarse_lag) > t) continue;  // before time 0
      const uint64_t coarse = t - static_cast<uint64_t>(coarse_lag);
      EXPECT_EQ(f4::extend_us(coarse, static_cast<uint32_t>(t)), t)
          << "t " << t << " coarse lag " << coarse_lag;
    }
  }
}

}  // namespace
