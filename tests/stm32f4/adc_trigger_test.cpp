// The torque sample is fresh: the control timer pulses TRGO shortly before each update and the
// ADC converts on it, so the tick reads the conversion of its own period, not the previous one
// (issue 25: a software start at the end of each read gave the tick a sample one period old).
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "fake_registers.hpp"
#include "hal/stm32f4/sensors.hpp"
#include "hal/stm32f4/timers.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::test::FakeBus;
using tjc::test::FakeReg;

namespace {

using Tim = f4::TimBlock<FakeReg>;
using TorqueAdc = f4::AdcTorqueSensor<f4::AdcBlock<FakeReg>, f4::AdcCommonBlock<FakeReg>>;

// TIM3 and ADC1 with the hardware's part played: the amplifier's output `signal` (raw code) is
// what a conversion latches into DR, setting EOC. A conversion starts on a SWSTART write, or on
// TIM3's TRGO when CR2 selects it (ADON, EXTEN rising, EXTSEL TIM3_TRGO). run_period() counts
// TIM3 through one period: at CNT == CCR1 with MMS = compare pulse it pulses TRGO, at the
// overflow the update interrupt runs the driver's handler (the tick).
struct Fixture {
  FakeBus bus;
  Tim tim{};
  f4::AdcBlock<FakeReg> adc{};
  f4::AdcCommonBlock<FakeReg> common{};
  uint32_t signal = 2048;
  int conversions = 0;

  Fixture() {
    bus.add_block(tim, "TIM3");
    bus.add_block(adc, "ADC");
    bus.add_block(common, "ADCC");
    bus.on_write(adc.SR, [this](uint32_t v) { adc.SR.value = bus.old_value & v; });  // rc_w0
    bus.on_read(adc.DR, [this] { adc.SR.value &= ~f4::adc::kSrEoc; });
    bus.on_write(adc.CR2, [this](uint32_t v) {
      if ((v & f4::adc::kCr2Swstart) != 0) convert();
    });
  }
  void convert() {
    ++conversions;
    adc.DR.value = signal;
    adc.SR.value |= f4::adc::kSrEoc;
  }
  void trgo() {
    const uint32_t cr2 = adc.CR2.value;
    const uint32_t want = f4::adc::kCr2Adon | f4::adc::kCr2ExtenRising |
                          (f4::adc::kExtselTim3Trgo << f4::adc::kCr2ExtselShift);
    if ((cr2 & ((0x3Fu << 24) | f4::adc::kCr2Adon)) == want) convert();
  }
  template <class Driver>
  void run_period(Driver& timer) {
    const bool pulses = (tim.CR2.value & (0x7u << 4)) == f4::tim::kCr2MmsComparePulse;
    for (uint32_t cnt = 0; cnt <= tim.ARR.value; ++cnt) {
      if (pulses && cnt == tim.CCR1.value) trgo();
    }
    tim.SR.value |= f4::tim::kSrUif;
    timer.on_interrupt();
  }
};

TEST(Stm32AdcTrigger, ControlTimerPulsesTrgoTheLeadBeforeTheUpdate) {
  Fixture f;
  f4::ControlTimerDriver<Tim> timer(f.tim, 84'000'000, false);
  timer.set_trigger_lead_us(10);
  ASSERT_TRUE(timer.start(
      1000, [](void*) {}, nullptr));
  // PSC 1, ARR 41999: 42 MHz counts, 10 us = 420 counts before the overflow.
  EXPECT_EQ(f.tim.PSC.value, 1u);
  EXPECT_EQ(f.tim.ARR.value, 41'999u);
  EXPECT_EQ(f.tim.CCR1.value, 42'000u - 420u);
  EXPECT_EQ(f.tim.CCMR1.value, 0u);  // CC1 output, frozen: no pin, no interrupt
  EXPECT_EQ(f.tim.CR2.value, f4::tim::kCr2MmsComparePulse);
  EXPECT_EQ(f.tim.DIER.value, f4::tim::kDierUie);  // the CC1 match raises no interrupt
  // Configured while stopped.
  EXPECT_LT(f.bus.first_write("TIM3", 0x04), f.bus.first_write("TIM3", 0x00, 1, 1));

  // QEMU's 1 GHz timer clock: PSC 15, 62.5 MHz counts, 625 counts.
  Fixture q;
  f4::ControlTimerDriver<Tim> qemu(q.tim, 1'000'000'000, false);
  qemu.set_trigger_lead_us(10);
  ASSERT_TRUE(qemu.start(
      1000, [](void*) {}, nullptr));
  EXPECT_EQ(q.tim.CCR1.value, q.tim.ARR.value + 1u - 625u);
}

TEST(Stm32AdcTrigger, LeadsItCannotMakeAreRefusedAndNoLeadLeavesTrgoAlone) {
  Fixture f;
  f4::ControlTimerDriver<Tim> timer(f.tim, 84'000'000, false);
  timer.set_trigger_lead_us(1000);  // a whole period: no compare value before the update
  EXPECT_FALSE(timer.start(
      1000, [](void*) {}, nullptr));
  EXPECT_TRUE(f.bus.writes().empty());                      // untouched
  f4::ControlTimerDriver<Tim> slow(f.tim, 500'000, false);  // 2 us counts: 1 us is 0 counts
  slow.set_trigger_lead_us(1);
  EXPECT_FALSE(slow.start(
      1000, [](void*) {}, nullptr));
  EXPECT_TRUE(f.bus.writes().empty());
  f4::ControlTimerDriver<Tim> plain(f.tim, 84'000'000, false);
  ASSERT_TRUE(plain.start(
      1000, [](void*) {}, nullptr));
  EXPECT_TRUE(f.bus.writes_to("TIM3", 0x04).empty());  // CR2: TRGO stays reset (update)
  EXPECT_TRUE(f.bus.writes_to("TIM3", 0x34).empty());  // CCR1
}

TEST(Stm32AdcTrigger, TheTickReadsTheConversionOfItsOwnPeriod) {
  Fixture f;
  TorqueAdc sensor(f.adc, f.common, 10);
  sensor.init();
  EXPECT_EQ(f.adc.CR2.value, f4::adc::kCr2Adon | f4::adc::kCr2Eocs | f4::adc::kCr2ExtenRising |
                                 (f4::adc::kExtselTim3Trgo << f4::adc::kCr2ExtselShift));
  EXPECT_EQ(f.conversions, 0);  // nothing before the timer runs

  struct Tick {
    TorqueAdc* sensor;
    std::vector<int32_t> read;
  } tick{&sensor, {}};
  f4::ControlTimerDriver<Tim> timer(f.tim, 84'000'000, false);
  timer.set_trigger_lead_us(10);
  ASSERT_TRUE(timer.start(
      1000,
      [](void* c) {
        auto* t = static_cast<Tick*>(c);
        t->read.push_back(t->sensor->read_code());
      },
      &tick));
  for (int k = 0; k < 6; ++k) {
    f.signal = 2048 + 100u * static_cast<uint32_t>(k);  // the torque of period k
    f.run_period(timer);
  }
  // Each tick took its own period's sample (a read that starts the next conversion would lag
  // by one: 0, 0, 100, 200, ...), one conversion per period, none stale.
  EXPECT_EQ(tick.read, (std::vector<int32_t>{0, 100, 200, 300, 400, 500}));
  EXPECT_EQ(f.conversions, 6);
  EXPECT_EQ(sensor.stale(), 0u);
  for (const uint32_t cr2 : f.bus.writes_to("ADC", 0x08)) {
    EXPECT_EQ(cr2 & f4::adc::kCr2Swstart, 0u);  // never a software start
  }
}

TEST(Stm32AdcTrigger, ConversionTimeFromTheAdcClockRoundedUp) {
  // 96 ADC clocks at PCLK2 / 4: 4.57 us at 84 MHz, 24 us at 16 MHz (HSI), 2.74 us at 140 MHz.
  EXPECT_EQ(TorqueAdc::conversion_us(84'000'000), 5u);
  EXPECT_EQ(TorqueAdc::conversion_us(16'000'000), 24u);
  EXPECT_EQ(TorqueAdc::conversion_us(140'000'000), 3u);
  EXPECT_EQ(TorqueAdc::conversion_us(384'000'000), 1u);  // exactly 1 us: not rounded up
}

}  // namespace
