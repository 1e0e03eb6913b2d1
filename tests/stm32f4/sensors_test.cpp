// SPI absolute encoder, ADC torque sensor, PWM drive and watchdog against register fakes.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <limits>

#include "fake_registers.hpp"
#include "hal/stm32f4/sensors.hpp"
#include "hal/stm32f4/system.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::test::FakeBus;
using tjc::test::FakeReg;

namespace {

struct SpiFixture {
  FakeBus bus;
  f4::SpiBlock<FakeReg> spi{};
  f4::GpioBlock<FakeReg> gpio{};
  std::deque<uint16_t> words;  // what the encoder shifts out
  bool answers = true;
  SpiFixture() {
    bus.add_block(spi, "SPI");
    bus.add_block(gpio, "GPIO");
    spi.SR.value = f4::spi::kSrTxe;
    bus.on_write(spi.DR, [this](uint32_t) {  // a transfer: RXNE with the next word
      if (!answers) return;
      spi.DR.value = words.empty() ? 0u : words.front();
      if (!words.empty()) words.pop_front();
      spi.SR.value |= f4::spi::kSrRxne;
    });
    bus.on_read(spi.DR, [] {});
    bus.on_read(spi.SR, [] {});
  }
  // Frame: start bit, 19 data bits, 11 status bits, error flag (bit 0).
  void frame(uint32_t code, bool error = false) {
    const uint32_t w = (1u << 31) | (code << 12) | (error ? 1u : 0u);
    words.push_back(static_cast<uint16_t>(w >> 16));
    words.push_back(static_cast<uint16_t>(w & 0xFFFF));
  }
};

TEST(Stm32SpiEncoder, MasterMode1SixteenBitFramesAndChipSelect) {
  SpiFixture f;
  f4::SpiAbsoluteEncoder<f4::SpiBlock<FakeReg>, f4::GpioBlock<FakeReg>> enc(f.spi, f.gpio, 4, 19);
  enc.init(2);
  EXPECT_EQ(f.spi.CR1.value, f4::spi::kCr1Mstr | f4::spi::kCr1Ssm | f4::spi::kCr1Ssi |
                                 f4::spi::kCr1Dff16 | f4::spi::kCr1Cpha | (2u << 3) |
                                 f4::spi::kCr1Spe);
  EXPECT_EQ(enc.counts_per_rev(), 524288u);
  f.bus.on_read(f.spi.DR, [&] { f.spi.SR.value &= ~f4::spi::kSrRxne; });  // reading DR clears RXNE
  f.frame(0x5A5A5);
  f.bus.clear();
  EXPECT_EQ(enc.read_code(), 0x5A5A5u);
  // CS low (BSRR bit 4 + 16), two DR writes, CS high (BSRR bit 4).
  const std::vector<uint32_t> bsrr = f.bus.writes_to("GPIO", 0x18);
  ASSERT_EQ(bsrr.size(), 2u);
  EXPECT_EQ(bsrr[0], 1u << 20);
  EXPECT_EQ(bsrr[1], 1u << 4);
  EXPECT_EQ(f.bus.writes_to("SPI", 0x0C).size(), 2u);
  EXPECT_LT(f.bus.first_write("GPIO", 0x18, 1u << 20, 1u << 20), f.bus.first_write("SPI", 0x0C));
}

TEST(Stm32SpiEncoder, ErrorFlagAndSilenceKeepTheLastCode) {
  SpiFixture f;
  f4::SpiAbsoluteEncoder<f4::SpiBlock<FakeReg>, f4::GpioBlock<FakeReg>> enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.bus.on_read(f.spi.DR, [&] { f.spi.SR.value &= ~f4::spi::kSrRxne; });
  f.frame(1234);
  EXPECT_EQ(enc.read_code(), 1234u);
  f.frame(999, true);
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.errors(), 1u);
  f.answers = false;  // no RXNE: bounded wait, then the last code
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.timeouts(), 1u);
  EXPECT_EQ(f.gpio.BSRR.value, 1u << 4);  // deselected after the timeout too
}

TEST(Stm32AdcTorque, TakesTheFinishedConversionAndStartsTheNext) {
  FakeBus bus;
  f4::AdcBlock<FakeReg> adc{};
  f4::AdcCommonBlock<FakeReg> common{};
  bus.add_block(adc, "ADC");
  bus.add_block(common, "ADCC");
  f4::AdcTorqueSensor<f4::AdcBlock<FakeReg>, f4::AdcCommonBlock<FakeReg>> s(adc, common, 10);
  s.init();
  EXPECT_EQ(common.CCR.value, f4::adc::kCcrAdcpreDiv4);
  EXPECT_EQ(adc.SQR3.value, 10u);
  EXPECT_EQ(adc.SQR1.value, 0u);
  EXPECT_EQ(adc.SMPR1.value, 4u);  // channel 10: SMP10 in SMPR1 bits 2:0
  EXPECT_EQ(adc.CR2.value, f4::adc::kCr2Adon | f4::adc::kCr2Eocs | f4::adc::kCr2Swstart);
  EXPECT_EQ(s.full_scale_code(), 2047);
  adc.SR.value = f4::adc::kSrEoc;
  adc.DR.value = 2048 + 300;
  bus.clear();
  EXPECT_EQ(s.read_code(), 300);
  EXPECT_EQ(bus.writes_to("ADC", 0x08).back(),
            f4::adc::kCr2Adon | f4::adc::kCr2Eocs | f4::adc::kCr2Swstart);
  adc.SR.value = 0;  // conversion not finished (QEMU: never): the last value, counted stale
  adc.DR.value = 0;
  EXPECT_EQ(s.read_code(), 300);
  EXPECT_EQ(s.stale(), 1u);
  adc.SR.value = f4::adc::kSrEoc | f4::adc::kSrOvr;
  adc.DR.value = 100;
  EXPECT_EQ(s.read_code(), 100 - 2048);
  EXPECT_EQ(bus.writes_to("ADC", 0x00).back(), ~f4::adc::kSrOvr);  // OVR cleared (rc_w0)
}

TEST(Stm32PwmDrive, TenToNinetyPercentSetValueAndEnableLine) {
  FakeBus bus;
  f4::TimBlock<FakeReg> tim{};
  f4::GpioBlock<FakeReg> gpio{};
  bus.add_block(tim, "TIM1");
  bus.add_block(gpio, "GPIO");
  f4::PwmTorqueDrive<f4::TimBlock<FakeReg>, f4::GpioBlock<FakeReg>> d(tim, gpio, 0, 0.3f);
  d.init(168'000'000, 20'000);
  EXPECT_EQ(tim.ARR.value, 8399u);
  EXPECT_EQ(tim.CCR1.value, 4200u);
  EXPECT_EQ(tim.CCMR1.value, f4::tim::kCcmrOc1Pwm1 | f4::tim::kCcmrOc1Pe);
  EXPECT_EQ(tim.CCER.value, f4::tim::kCcerCc1e);
  EXPECT_EQ(tim.BDTR.value & f4::tim::kBdtrMoe, f4::tim::kBdtrMoe);
  EXPECT_EQ(tim.CR1.value, f4::tim::kCr1Arpe | f4::tim::kCr1Cen);
  EXPECT_EQ(gpio.BSRR.value, 1u << 16);  // amplifier disabled at start
  EXPECT_FLOAT_EQ(d.apply(0.3f), 0.3f);
  EXPECT_EQ(tim.CCR1.value, 7560u);  // 90 %
  EXPECT_EQ(gpio.BSRR.value, 1u);    // enabled with the first command
  EXPECT_FLOAT_EQ(d.apply(-1.0f), -0.3f);
  EXPECT_EQ(tim.CCR1.value, 840u);  // 10 %
  EXPECT_FLOAT_EQ(d.apply(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  EXPECT_EQ(tim.CCR1.value, 4200u);
  EXPECT_EQ(bus.writes_to("GPIO", 0x18).size(), 2u);  // enable written once
  d.disable();
  EXPECT_EQ(tim.CCR1.value, 4200u);
  EXPECT_EQ(gpio.BSRR.value, 1u << 16);
}

TEST(Stm32Watchdog, KeySequence) {
  FakeBus bus;
  f4::IwdgBlock<FakeReg> w{};
  bus.add_block(w, "IWDG");
  f4::Watchdog<f4::IwdgBlock<FakeReg>> wd(w);
  ASSERT_TRUE(wd.start(0, 799));
  const std::vector<uint32_t> kr = bus.writes_to("IWDG", 0x00);
  ASSERT_EQ(kr.size(), 3u);
  EXPECT_EQ(kr[0], 0xCCCCu);
  EXPECT_EQ(kr[1], 0x5555u);
  EXPECT_EQ(kr[2], 0xAAAAu);
  EXPECT_EQ(w.PR.value, 0u);
  EXPECT_EQ(w.RLR.value, 799u);
  EXPECT_LT(bus.first_write("IWDG", 0x08), bus.first_write("IWDG", 0x00, 0xFFFF, 0xAAAA));
  w.SR.value = f4::iwdg::kSrPvu;  // a prescaler update that never completes: reported
  EXPECT_FALSE(wd.start(0, 799));
}

}  // namespace
