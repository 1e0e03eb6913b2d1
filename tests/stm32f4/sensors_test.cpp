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

// SPI1 in master mode as RM0090 28.3.5 describes it, timed in SR polls: a DR write goes to the Tx
// buffer and on to the shift register at once if that is idle (TXE stays set); a frame takes
// `frame_polls` SR reads, then its word moves to the Rx buffer (RXNE, or OVR if RXNE was still
// set) and a waiting Tx word starts the next frame. BSY is set while a frame shifts. Reading DR
// clears RXNE; reading DR then SR clears OVR. The encoder loads one 32-bit frame per chip select
// and shifts it out 16 bits per SPI frame. The counters flag what the driver must never do.
struct SpiFixture {
  static constexpr int kNever = 1'000'000;
  FakeBus bus;
  f4::SpiBlock<FakeReg> spi{};
  f4::GpioBlock<FakeReg> gpio{};
  std::deque<uint32_t> frames;  // what the encoder sends, one per chip select
  int frame_polls = 0;          // 0: done before the next access (QEMU)
  uint32_t cs_bit = 1u << 4;
  // Model state.
  int shifting = -1;  // SR polls left for the frame in the shift register, -1: idle
  bool tx_waiting = false;
  bool cs_low = false;
  uint32_t encoder_word = 0;
  int encoder_half = 0;
  uint32_t rx = 0;
  bool dr_read_in_ovr = false;
  // Faults.
  int tx_overwrites = 0;        // DR written while TXE was clear
  int overruns = 0;             // a frame ended with RXNE still set
  int frames_without_cs = 0;    // a frame started with CS high
  int deselects_mid_frame = 0;  // CS raised while a frame was shifting
  int sr_polls = 0;

  SpiFixture() {
    bus.add_block(spi, "SPI");
    bus.add_block(gpio, "GPIO");
    spi.SR.value = f4::spi::kSrTxe;
    bus.on_write(spi.DR, [this](uint32_t) {
      if ((spi.SR.value & f4::spi::kSrTxe) == 0) ++tx_overwrites;
      if (shifting < 0) {
        start_frame();
      } else {
        tx_waiting = true;
        spi.SR.value &= ~f4::spi::kSrTxe;
      }
    });
    bus.on_read(spi.SR, [this] {
      ++sr_polls;
      if (dr_read_in_ovr) {
        spi.SR.value &= ~f4::spi::kSrOvr;
        dr_read_in_ovr = false;
      }
      if (shifting > 0 && --shifting == 0) finish_frame();
    });
    bus.on_read(spi.DR, [this] {
      spi.DR.value = rx;
      spi.SR.value &= ~f4::spi::kSrRxne;
      dr_read_in_ovr = (spi.SR.value & f4::spi::kSrOvr) != 0;
    });
    bus.on_write(gpio.BSRR, [this](uint32_t v) {
      if ((v & (cs_bit << 16)) != 0 && !cs_low) {  // select: the encoder latches a new frame
        cs_low = true;
        encoder_word = frames.empty() ? 0u : frames.front();
        if (!frames.empty()) frames.pop_front();
        encoder_half = 0;
      }
      if ((v & cs_bit) != 0) {
        if (shifting >= 0) ++deselects_mid_frame;
        cs_low = false;
      }
    });
  }
  void start_frame() {
    if (!cs_low) ++frames_without_cs;
    spi.SR.value |= f4::spi::kSrBsy;
    shifting = frame_polls;
    if (frame_polls == 0) finish_frame();
  }
  void finish_frame() {
    uint32_t w = 0xFFFF;  // MISO idles high outside a frame
    if (cs_low) {
      w = encoder_half == 0 ? encoder_word >> 16 : encoder_word & 0xFFFFu;
      ++encoder_half;
    }
    if ((spi.SR.value & f4::spi::kSrRxne) != 0) {
      ++overruns;
      spi.SR.value |= f4::spi::kSrOvr;  // the new word is lost
    } else {
      rx = w;
      spi.SR.value |= f4::spi::kSrRxne;
    }
    shifting = -1;
    if (tx_waiting) {
      tx_waiting = false;
      spi.SR.value |= f4::spi::kSrTxe;
      start_frame();
    } else {
      spi.SR.value &= ~f4::spi::kSrBsy;
    }
  }
  // Frame: start bit, `bits` data bits, status bits, error flag (bit 0).
  void frame(uint32_t code, bool error = false, uint32_t bits = 19) {
    frames.push_back((1u << 31) | (code << (31u - bits)) | (error ? 1u : 0u));
  }
  void expect_clean() const {
    EXPECT_EQ(tx_overwrites, 0);
    EXPECT_EQ(overruns, 0);
    EXPECT_EQ(frames_without_cs, 0);
    EXPECT_EQ(deselects_mid_frame, 0);
    EXPECT_FALSE(cs_low);
  }
};
using SpiEncoder = f4::SpiAbsoluteEncoder<f4::SpiBlock<FakeReg>, f4::GpioBlock<FakeReg>>;

TEST(Stm32SpiEncoder, MasterMode1SixteenBitFramesAndChipSelect) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init(2);
  EXPECT_EQ(f.spi.CR1.value, f4::spi::kCr1Mstr | f4::spi::kCr1Ssm | f4::spi::kCr1Ssi |
                                 f4::spi::kCr1Dff16 | f4::spi::kCr1Cpha | (2u << 3) |
                                 f4::spi::kCr1Spe);
  EXPECT_EQ(f.gpio.BSRR.value, 1u << 4);  // deselected from the start
  EXPECT_EQ(enc.counts_per_rev(), 524288u);
  f.frame(0x5A5A5);
  f.bus.clear();
  EXPECT_EQ(enc.read_code(), 0x5A5A5u);
  // The whole sequence: CS low, frame 1 (write DR, RXNE, read DR), frame 2, CS high. No TXE polls:
  // the SPI is idle at the start, and frame 1's RXNE means its word left the Tx buffer long ago.
  using tjc::test::Access;
  const uint32_t word = (1u << 31) | (0x5A5A5u << 12);
  const uint32_t sr = f4::spi::kSrTxe | f4::spi::kSrRxne;
  const std::vector<Access> expected = {
      {"GPIO", 0x18, true, 1u << 20},       {"SPI", 0x0C, true, 0},       {"SPI", 0x08, false, sr},
      {"SPI", 0x0C, false, word >> 16},     {"SPI", 0x0C, true, 0},       {"SPI", 0x08, false, sr},
      {"SPI", 0x0C, false, word & 0xFFFFu}, {"GPIO", 0x18, true, 1u << 4}};
  EXPECT_EQ(f.bus.log, expected);
  f.expect_clean();
}

TEST(Stm32SpiEncoder, SiliconTimingNeverOverwritesTxOrOverrunsRx) {
  SpiFixture f;
  f.frame_polls = 25;  // RXNE a while after the write, as at 10.5 MHz
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  for (uint32_t code : {0u, 1u, 0x7FFFFu, 0x40000u, 12345u}) {
    f.frame(code);
    EXPECT_EQ(enc.read_code(), code);
  }
  EXPECT_EQ(enc.timeouts(), 0u);
  EXPECT_EQ(enc.errors(), 0u);
  EXPECT_EQ(f.spi.SR.value & (f4::spi::kSrBsy | f4::spi::kSrRxne), 0u);  // idle and empty
  f.expect_clean();
}

TEST(Stm32SpiEncoder, ErrorFlagKeepsTheLastCodeAndCountsIt) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.frame(1234);
  EXPECT_EQ(enc.read_code(), 1234u);
  f.frame(999, true);
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.errors(), 1u);
  EXPECT_EQ(enc.timeouts(), 0u);
  f.frame(4321);
  EXPECT_EQ(enc.read_code(), 4321u);  // the next good frame is taken again
  EXPECT_EQ(enc.errors(), 1u);
  f.expect_clean();
}

// An unplugged encoder: with MISO pulled up the frames read all ones (the error flag), with the
// line held low all zeros (no start bit). Both keep the last code and count; a code 0 frame with
// its start bit is still a good one. Before the start bit was checked, the all-zeros frame was
// taken as code 0.
TEST(Stm32SpiEncoder, OpenOrGroundedLineIsAnErrorNotCodeZero) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.frame(77'777);
  ASSERT_EQ(enc.read_code(), 77'777u);
  f.frames.push_back(0xFFFF'FFFFu);  // open line, pull-up
  EXPECT_EQ(enc.read_code(), 77'777u);
  EXPECT_EQ(enc.errors(), 1u);
  f.frames.push_back(0u);  // held low
  EXPECT_EQ(enc.read_code(), 77'777u);
  EXPECT_EQ(enc.errors(), 2u);
  f.frames.push_back(0x7FFF'FFFEu);  // everything but the start bit
  EXPECT_EQ(enc.read_code(), 77'777u);
  EXPECT_EQ(enc.errors(), 3u);
  f.frame(0);
  EXPECT_EQ(enc.read_code(), 0u);
  EXPECT_EQ(enc.errors(), 3u);
  EXPECT_EQ(enc.timeouts(), 0u);
  f.expect_clean();
}

TEST(Stm32SpiEncoder, NoAnswerTimesOutBoundedKeepsTheLastCodeAndDeselects) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.frame(1234);
  EXPECT_EQ(enc.read_code(), 1234u);
  f.frame_polls = SpiFixture::kNever;  // the SPI never finishes a frame (stopped clock)
  f.frame(777);
  f.bus.clear();
  f.sr_polls = 0;
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.timeouts(), 1u);
  EXPECT_EQ(enc.errors(), 0u);
  EXPECT_EQ(f.gpio.BSRR.value, 1u << 4);  // deselected after the timeout too
  EXPECT_FALSE(f.cs_low);
  EXPECT_EQ(f.bus.writes_to("SPI", 0x0C).size(), 1u);  // frame 2 never started
  // Bounded: the first test and 201 polls for RXNE, 201 for BSY, the SR read that clears OVR.
  EXPECT_LE(f.sr_polls, 1 + 201 + 201 + 1);
  EXPECT_GT(f.sr_polls, 200);
  EXPECT_EQ(f.tx_overwrites, 0);
}

TEST(Stm32SpiEncoder, SecondFrameTimeoutAlsoCounted) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.frame(1234);
  EXPECT_EQ(enc.read_code(), 1234u);
  f.frame(55);
  f.bus.on_read(f.spi.DR, [&] {  // the clock stops after frame 1
    f.spi.DR.value = f.rx;
    f.spi.SR.value &= ~f4::spi::kSrRxne;
    f.frame_polls = SpiFixture::kNever;
  });
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.timeouts(), 1u);
  EXPECT_FALSE(f.cs_low);
}

// A frame that ends after the budget (a slow clock, a long interrupt): the driver waits for BSY,
// drains DR and OVR, so the late word is not taken as the next read's first frame.
TEST(Stm32SpiEncoder, LateFrameAfterATimeoutDoesNotShiftTheNextRead) {
  SpiFixture f;
  SpiEncoder enc(f.spi, f.gpio, 4, 19);
  enc.init();
  f.frame(1234);
  EXPECT_EQ(enc.read_code(), 1234u);
  f.frame_polls = 300;  // past the RXNE budget (201 polls), within the BSY one
  f.frame(4444);
  EXPECT_EQ(enc.read_code(), 1234u);
  EXPECT_EQ(enc.timeouts(), 1u);
  EXPECT_EQ(f.spi.SR.value & (f4::spi::kSrBsy | f4::spi::kSrRxne | f4::spi::kSrOvr), 0u);
  f.frame_polls = 25;
  f.tx_overwrites = f.overruns = f.deselects_mid_frame = f.frames_without_cs = 0;
  for (uint32_t code : {100u, 200u, 300u}) {
    f.frame(code);
    EXPECT_EQ(enc.read_code(), code);
  }
  EXPECT_EQ(enc.timeouts(), 1u);
  f.expect_clean();
}

TEST(Stm32SpiEncoder, CodeWidthsAndChipSelectPins) {
  {
    SpiFixture f;
    f.cs_bit = 1u << 15;
    SpiEncoder enc(f.spi, f.gpio, 15, 12);
    enc.init();
    EXPECT_EQ(f.gpio.BSRR.value, 1u << 15);
    EXPECT_EQ(enc.counts_per_rev(), 4096u);
    f.frame(0xABC, false, 12);
    f.frames.back() |= 0x7FFEu;  // status bits set: not part of the code
    f.bus.clear();
    EXPECT_EQ(enc.read_code(), 0xABCu);
    EXPECT_EQ(f.bus.writes_to("GPIO", 0x18), (std::vector<uint32_t>{1u << 31, 1u << 15}));
    f.expect_clean();
  }
  {
    SpiFixture f;
    f.cs_bit = 1u << 0;
    SpiEncoder enc(f.spi, f.gpio, 0, 30);  // start bit + 30 bits + error flag: all 32 bits
    enc.init();
    EXPECT_EQ(enc.counts_per_rev(), 1u << 30);
    f.frame((1u << 30) - 1u, false, 30);
    EXPECT_EQ(enc.read_code(), (1u << 30) - 1u);
    f.frame(0x2AAAAAAAu, false, 30);
    EXPECT_EQ(enc.read_code(), 0x2AAAAAAAu);
    f.expect_clean();
  }
}

struct AdcFixture {
  FakeBus bus;
  f4::AdcBlock<FakeReg> adc{};
  f4::AdcCommonBlock<FakeReg> common{};
  AdcFixture() {
    bus.add_block(adc, "ADC");
    bus.add_block(common, "ADCC");
    // SR flags are rc_w0 (RM0090 13.13.1): a 0 clears, a 1 leaves the flag as it is.
    bus.on_write(adc.SR, [this](uint32_t v) { adc.SR.value = bus.old_value & v; });
    bus.on_read(adc.DR, [this] { adc.SR.value &= ~f4::adc::kSrEoc; });  // reading DR clears EOC
  }
};
constexpr uint32_t kAdcSrStrt = 1u << 4;
using TorqueAdc = f4::AdcTorqueSensor<f4::AdcBlock<FakeReg>, f4::AdcCommonBlock<FakeReg>>;
// Converted on TIM3's TRGO (rising edge), never started by software (adc_trigger_test.cpp).
constexpr uint32_t kAdcTriggered = f4::adc::kCr2Adon | f4::adc::kCr2Eocs |
                                   f4::adc::kCr2ExtenRising |
                                   (f4::adc::kExtselTim3Trgo << f4::adc::kCr2ExtselShift);

// After the first ADON the converter needs t_STAB (<= 3 us) before a conversion starts: init()
// returns (and the timer that triggers the conversions can start) only after at least
// 3 us x f_CPU one-cycle reads following ADON (they used to follow each other at once).
TEST(Stm32AdcTorque, InitWaitsTheStabilisationTimeAfterAdon) {
  for (const uint32_t cpu_hz : {168'000'000u, 16'000'000u}) {
    AdcFixture f;
    TorqueAdc s(f.adc, f.common, 10);
    s.init(cpu_hz);
    const long adon = f.bus.first_write("ADC", 0x08, f4::adc::kCr2Adon, f4::adc::kCr2Adon);
    ASSERT_GE(adon, 0);
    long reads = 0;
    for (long i = adon + 1; i < static_cast<long>(f.bus.log.size()); ++i) {
      reads += f.bus.log[i].write ? 0 : 1;
    }
    EXPECT_GE(reads, static_cast<long>(TorqueAdc::kStabUs * (cpu_hz / 1'000'000u))) << cpu_hz;
    EXPECT_LT(f.bus.first_write("ADC", 0x08, f4::adc::kCr2Swstart, f4::adc::kCr2Swstart), 0);
  }
}

TEST(Stm32AdcTorque, TakesTheFinishedConversion) {
  AdcFixture f;
  TorqueAdc s(f.adc, f.common, 10);
  s.init();
  EXPECT_EQ(f.common.CCR.value, f4::adc::kCcrAdcpreDiv4);
  EXPECT_EQ(f.adc.CR1.value, 0u);  // 12 bits
  EXPECT_EQ(f.adc.SQR3.value, 10u);
  EXPECT_EQ(f.adc.SQR1.value, 0u);
  EXPECT_EQ(f.adc.SMPR1.value, 4u);  // channel 10: SMP10 in SMPR1 bits 2:0
  EXPECT_EQ(f.adc.CR2.value, kAdcTriggered);
  EXPECT_EQ(s.full_scale_code(), 2047);
  f.adc.SR.value = f4::adc::kSrEoc | kAdcSrStrt;
  f.adc.DR.value = 2048 + 300;
  f.bus.clear();
  EXPECT_EQ(s.read_code(), 300);
  // SR, DR, OVR cleared (1s elsewhere: no effect on the rc_w0 flags); the trigger starts the next.
  using tjc::test::Access;
  const std::vector<Access> expected = {{"ADC", 0x00, false, f4::adc::kSrEoc | kAdcSrStrt},
                                        {"ADC", 0x4C, false, 2048 + 300},
                                        {"ADC", 0x00, true, 0x1Fu}};
  EXPECT_EQ(f.bus.log, expected);
  EXPECT_EQ(f.adc.SR.value, kAdcSrStrt);  // the write left STRT alone
  EXPECT_EQ(s.stale(), 0u);
  f.adc.SR.value = f4::adc::kSrEoc;
  f.adc.DR.value = 0;
  EXPECT_EQ(s.read_code(), -2048);
  f.adc.SR.value = f4::adc::kSrEoc;
  f.adc.DR.value = 4095;
  EXPECT_EQ(s.read_code(), 2047);
}

TEST(Stm32AdcTorque, NoFreshConversionKeepsTheLastValueCountedStale) {
  AdcFixture f;
  TorqueAdc s(f.adc, f.common, 3);
  s.init();
  EXPECT_EQ(f.adc.SMPR2.value, 4u << 9);  // channel 3: SMP3 in SMPR2 bits 11:9
  f.adc.SR.value = f4::adc::kSrEoc;
  f.adc.DR.value = 2048 - 77;
  EXPECT_EQ(s.read_code(), -77);
  f.adc.SR.value = 0;  // conversion not finished (QEMU: never): the last value, counted stale
  f.adc.DR.value = 1;
  f.bus.clear();
  EXPECT_EQ(s.read_code(), -77);
  EXPECT_EQ(s.read_code(), -77);
  EXPECT_EQ(s.stale(), 2u);
  EXPECT_EQ(f.bus.first_write("ADC", 0x4C), -1);
  for (const auto& a : f.bus.log) EXPECT_FALSE(!a.write && a.offset == 0x4C);  // DR not read
  EXPECT_TRUE(f.bus.writes_to("ADC", 0x08).empty());  // no software start either
}

TEST(Stm32AdcTorque, OverrunClearedForTheNextTriggerAndALateEocKept) {
  AdcFixture f;
  TorqueAdc s(f.adc, f.common, 10);
  s.init();
  f.adc.SR.value = f4::adc::kSrEoc | f4::adc::kSrOvr;
  f.adc.DR.value = 100;
  f.bus.clear();
  EXPECT_EQ(s.read_code(), 100 - 2048);
  EXPECT_EQ(f.adc.SR.value & f4::adc::kSrOvr, 0u);  // OVR cleared (rc_w0)
  // Overrun without EOC: cleared too, the last value kept.
  f.adc.SR.value = f4::adc::kSrOvr;
  EXPECT_EQ(s.read_code(), 100 - 2048);
  EXPECT_EQ(f.adc.SR.value & f4::adc::kSrOvr, 0u);
  EXPECT_EQ(s.stale(), 1u);
  // A conversion that ends between the SR read and the SR write keeps its EOC for the next read.
  f.adc.SR.value = 0;
  f.bus.on_write(f.adc.SR,
                 [&](uint32_t v) { f.adc.SR.value = (f.bus.old_value | f4::adc::kSrEoc) & v; });
  EXPECT_EQ(s.read_code(), 100 - 2048);
  EXPECT_EQ(f.adc.SR.value & f4::adc::kSrEoc, f4::adc::kSrEoc);
  f.bus.on_write(f.adc.SR, [&](uint32_t v) { f.adc.SR.value = f.bus.old_value & v; });
  f.adc.DR.value = 2048 + 5;
  EXPECT_EQ(s.read_code(), 5);
}

struct PwmFixture {
  FakeBus bus;
  f4::TimBlock<FakeReg> tim{};
  f4::GpioBlock<FakeReg> gpio{};
  f4::PwmTorqueDrive<f4::TimBlock<FakeReg>, f4::GpioBlock<FakeReg>> d{tim, gpio, 0, 0.3f};
  PwmFixture() {
    bus.add_block(tim, "TIM1");
    bus.add_block(gpio, "GPIO");
    EXPECT_TRUE(d.init(168'000'000, f4::PwmSetValue{}));
  }
};

// 2 kHz from TIM1's 168 MHz: 84,000 counts, more than 16 bits: prescaler 2, 42,000 per period
// (it used to be 20 kHz, four times the amplifier input's 5 kHz). +-max is 15 %/85 %, 5 % inside
// the input's 10..90 %.
TEST(Stm32PwmDrive, SetValueInsideTheAmplifiersFrequencyAndDutyRange) {
  PwmFixture f;
  EXPECT_EQ(f.tim.PSC.value, 1u);
  EXPECT_EQ(f.tim.ARR.value, 41'999u);
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  EXPECT_EQ(168'000'000u / ((f.tim.PSC.value + 1) * (f.tim.ARR.value + 1)), 2'000u);
  EXPECT_EQ(f.tim.CCMR1.value, f4::tim::kCcmrOc1Pwm1 | f4::tim::kCcmrOc1Pe);
  EXPECT_EQ(f.tim.CCER.value, f4::tim::kCcerCc1e);
  EXPECT_EQ(f.tim.BDTR.value & f4::tim::kBdtrMoe, f4::tim::kBdtrMoe);
  EXPECT_EQ(f.tim.CR1.value, f4::tim::kCr1Arpe | f4::tim::kCr1Cen);
  EXPECT_EQ(f.gpio.BSRR.value, 1u << 16);  // amplifier disabled at start
  EXPECT_EQ(f.d.period(), 42'000u);
  f.bus.clear();
  EXPECT_FLOAT_EQ(f.d.apply(0.3f), 0.3f);
  EXPECT_EQ(f.tim.CCR1.value, 35'700u);  // 85 %
  EXPECT_EQ(f.gpio.BSRR.value, 1u);      // enabled with the first command, after its set value
  EXPECT_LT(f.bus.first_write("TIM1", 0x34), f.bus.first_write("GPIO", 0x18));
  EXPECT_FLOAT_EQ(f.d.apply(-0.3f), -0.3f);
  EXPECT_EQ(f.tim.CCR1.value, 6'300u);  // 15 %
  EXPECT_FLOAT_EQ(f.d.apply(0.15f), 0.15f);
  EXPECT_EQ(f.tim.CCR1.value, 28'350u);  // 67.5 %
  EXPECT_FLOAT_EQ(f.d.apply(0.0f), 0.0f);
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  EXPECT_EQ(f.bus.writes_to("GPIO", 0x18).size(), 1u);  // enable written once
}

// Both board parameters are checked; a drive whose init failed never raises its enable line.
TEST(Stm32PwmDrive, FrequencyAndSpanOutsideTheInputsRangeAreRefused) {
  struct Case {
    uint32_t clock, hz;
    float span;
  };
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (const Case c : {Case{168'000'000, 20'000, 0.35f}, Case{168'000'000, 5'001, 0.35f},
                       Case{168'000'000, 9, 0.35f}, Case{168'000'000, 0, 0.35f},
                       Case{168'000'000, 2'000, 0.41f}, Case{168'000'000, 2'000, 0.0f},
                       Case{168'000'000, 2'000, nan}, Case{100'000, 5'000, 0.35f}}) {
    FakeBus bus;
    f4::TimBlock<FakeReg> tim{};
    f4::GpioBlock<FakeReg> gpio{};
    bus.add_block(tim, "TIM1");
    bus.add_block(gpio, "GPIO");
    f4::PwmTorqueDrive<f4::TimBlock<FakeReg>, f4::GpioBlock<FakeReg>> d{tim, gpio, 0, 0.3f};
    EXPECT_FALSE(d.init(c.clock, {c.hz, c.span})) << c.hz << " " << c.span;
    EXPECT_EQ(tim.CR1.value & f4::tim::kCr1Cen, 0u) << "timer left stopped";
    d.apply(0.2f);
    EXPECT_EQ(gpio.BSRR.value, 1u << 16) << "the enable line stays low";
  }
  for (const Case c : {Case{168'000'000, 10, 0.35f}, Case{168'000'000, 5'000, 0.4f},
                       Case{16'000'000, 2'000, 0.35f}}) {  // the HSI fallback too
    FakeBus bus;
    f4::TimBlock<FakeReg> tim{};
    f4::GpioBlock<FakeReg> gpio{};
    f4::PwmTorqueDrive<f4::TimBlock<FakeReg>, f4::GpioBlock<FakeReg>> d{tim, gpio, 0, 0.3f};
    ASSERT_TRUE(d.init(c.clock, {c.hz, c.span})) << c.hz;
    EXPECT_EQ(c.clock / ((tim.PSC.value + 1) * (tim.ARR.value + 1)), c.hz);
    EXPECT_LE(tim.ARR.value, 0xFFFFu);
  }
}

TEST(Stm32PwmDrive, NanIsZeroAndTheLimitClampsBothWays) {
  PwmFixture f;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    float in, out;
    uint32_t ccr;
  };
  for (const Case c : {Case{nan, 0.0f, 21000}, Case{-nan, 0.0f, 21000}, Case{1.0f, 0.3f, 35700},
                       Case{-1.0f, -0.3f, 6300}, Case{inf, 0.3f, 35700}, Case{-inf, -0.3f, 6300},
                       Case{0.3000001f, 0.3f, 35700}, Case{-0.3000001f, -0.3f, 6300},
                       Case{-0.0f, 0.0f, 21000}, Case{0.2999999f, 0.2999999f, 35700}}) {
    f.tim.CCR1.value = 0;
    const float r = f.d.apply(c.in);
    EXPECT_FALSE(std::isnan(r)) << c.in;
    EXPECT_EQ(r, c.out) << c.in;  // the torque commanded, exactly
    EXPECT_EQ(f.tim.CCR1.value, c.ccr) << c.in;
  }
}

// The drive declares its reply always finite (the application then skips its test of the
// reply): that holds for every input, and for a limit that is not a finite positive number (the
// drive then commands zero).
TEST(Stm32PwmDrive, TheReplyIsFiniteForEveryInputAndEveryLimit) {
  static_assert(tjc::hal::FiniteReplyDrive<decltype(PwmFixture{}.d)>);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (const float limit : {0.3f, inf, -inf, nan, 0.0f, -0.3f}) {
    FakeBus bus;
    f4::TimBlock<FakeReg> tim{};
    f4::GpioBlock<FakeReg> gpio{};
    bus.add_block(tim, "TIM1");
    bus.add_block(gpio, "GPIO");
    f4::PwmTorqueDrive<f4::TimBlock<FakeReg>, f4::GpioBlock<FakeReg>> d{tim, gpio, 0, limit};
    d.init(168'000'000, f4::PwmSetValue{});
    for (const float in : {nan, inf, -inf, 1e30f, -1e30f, 0.1f, -0.0f}) {
      const float r = d.apply(in);
      EXPECT_TRUE(std::isfinite(r)) << "limit " << limit << " in " << in;
      EXPECT_LE(tim.CCR1.value, 42'000u) << "limit " << limit << " in " << in;
      if (!(limit > 0.0f && std::isfinite(limit))) {
        EXPECT_EQ(r, 0.0f) << "limit " << limit << " in " << in;
        EXPECT_EQ(tim.CCR1.value, 21'000u) << "limit " << limit << " in " << in;
      }
    }
  }
}

TEST(Stm32PwmDrive, SetValueRoundsToTheNearestCount) {
  PwmFixture f;
  const float count = 0.3f / 14'700.0f;  // torque per timer count
  EXPECT_FLOAT_EQ(f.d.apply(0.6f * count), 0.6f * count);
  EXPECT_EQ(f.tim.CCR1.value, 21'001u);
  f.d.apply(0.4f * count);
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  f.d.apply(-0.4f * count);
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  f.d.apply(-0.6f * count);
  EXPECT_EQ(f.tim.CCR1.value, 20'999u);
}

TEST(Stm32PwmDrive, DisableRemovesTorqueAndTheNextApplyEnablesAgain) {
  PwmFixture f;
  f.bus.clear();
  f.d.disable();  // never enabled: zero torque, the line stays low, not rewritten
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  EXPECT_TRUE(f.bus.writes_to("GPIO", 0x18).empty());
  f.d.apply(0.1f);
  f.d.apply(0.2f);
  f.d.disable();
  EXPECT_EQ(f.tim.CCR1.value, 21'000u);
  EXPECT_EQ(f.gpio.BSRR.value, 1u << 16);
  f.d.disable();
  f.d.apply(-0.1f);
  EXPECT_EQ(f.gpio.BSRR.value, 1u);
  EXPECT_EQ(f.bus.writes_to("GPIO", 0x18), (std::vector<uint32_t>{1u, 1u << 16, 1u}));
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
