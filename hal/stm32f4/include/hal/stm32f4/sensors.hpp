// The joint's sensor and actuator drivers (RM0090 13 ADC, 17 TIM1 PWM, 28 SPI): the link's
// absolute encoder on SPI, the torque sensor's bridge amplifier on the ADC, and the motor drive
// commanded by TIM1 PWM. All reads are bounded: a sensor that does not answer keeps its last value
// and counts the miss (the application's plausibility checks see a stale value, never a hang).
#pragma once

#include <cmath>
#include <cstdint>

#include "hal/joint_hal.hpp"
#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// Absolute link encoder with an SSI-style serial output read as two 16-bit SPI frames (mode 1:
// CPOL 0, CPHA 1, MSB first): one leading start bit, `bits` data bits (1..30), then status bits,
// the last one an error flag (1 = the encoder reports a fault: bad magnet, signal loss). Chip
// select is a GPIO driven through BSRR. hal::LinkEncoder.
template <class Spi, class Gpio>
class SpiAbsoluteEncoder {
 public:
  SpiAbsoluteEncoder(Spi& spi, Gpio& cs_port, uint32_t cs_pin, uint32_t bits) noexcept
      : spi_(spi),
        cs_(cs_port),
        select_(1u << (cs_pin + 16u)),  // BSRR BR: CS low
        deselect_(1u << cs_pin),        // BSRR BS: CS high
        shift_(32u - bits) {}

  // `baud_div_code`: BR field, f_PCLK / 2^(code+1) (code 2: 84 MHz / 8 = 10.5 MHz on SPI1).
  void init(uint32_t baud_div_code = 2) noexcept {
    cs_.BSRR.write(deselect_);
    spi_.CR1.write(0);
    spi_.CR2.write(0);
    spi_.CR1.write(spi::kCr1Mstr | spi::kCr1Ssm | spi::kCr1Ssi | spi::kCr1Dff16 | spi::kCr1Cpha |
                   ((baud_div_code & 0x7u) << spi::kCr1BrShift));
    spi_.CR1.write(spi_.CR1.read() | spi::kCr1Spe);
  }

  // No TXE waits (RM0090 28.3.5: TXE is set when the Tx buffer moves to the shift register, at the
  // start of a frame): the SPI is idle when a read starts (the last one ended on RXNE, or
  // timed_out() drained it), and RXNE of frame 1 comes after frame 1 left the Tx buffer, so both
  // DR writes find it empty. Members are copied to locals first: the volatile accesses could alias
  // them, which would force reloads.
  uint32_t read_code() noexcept {
    Spi& spi = spi_;
    Gpio& cs = cs_;
    const uint32_t select = select_;
    const uint32_t deselect = deselect_;
    const uint32_t shift = shift_;
    cs.BSRR.write(select);
    spi.DR.write(0);
    if (rx_ready(spi)) [[likely]] {
      const uint32_t hi = spi.DR.read();
      spi.DR.write(0);
      if (rx_ready(spi)) [[likely]] {
        // DR[31:16] are reserved and read 0 (RM0090 28.5.4): no mask on the low frame.
        const uint32_t lo = spi.DR.read();
        cs.BSRR.write(deselect);
        if ((lo & 1u) == 0) [[likely]] {  // bit 0: the encoder's own error flag
          // << 1 drops the start bit, >> (32 - bits) the status bits below the code.
          code_ = (((hi << 16) | lo) << 1) >> shift;
        } else {
          ++errors_;
        }
        return code_;
      }
    }
    return timed_out();
  }
  uint32_t counts_per_rev() const noexcept { return 1u << (32u - shift_); }
  uint32_t timeouts() const noexcept { return timeouts_; }
  uint32_t errors() const noexcept { return errors_; }

 private:
  static constexpr uint32_t kBudget = 200;  // polls; one 16-bit frame at 10.5 MHz is ~1.5 us

  // RXNE already set (QEMU: always) costs a load, a shift and a branch; the bounded loop is out
  // of line (on silicon the first poll of a frame usually misses: ~1.5 us per frame).
  static bool rx_ready(const Spi& spi) noexcept {
    if ((spi.SR.read() & spi::kSrRxne) != 0) [[likely]]
      return true;
    return wait_bits(spi.SR, spi::kSrRxne, spi::kSrRxne, kBudget);
  }

  // A frame that did not end in time: deselect, then leave the SPI idle and empty so the next read
  // starts aligned (a late RXNE would otherwise be taken as the next read's first frame): wait
  // for BSY to clear (bounded), then read DR and SR, which clears RXNE and OVR (RM0090 28.3,
  // error flags).
  [[gnu::noinline, gnu::cold]] uint32_t timed_out() noexcept {
    cs_.BSRR.write(deselect_);
    (void)wait_bits(spi_.SR, spi::kSrBsy, 0u, kBudget);
    (void)spi_.DR.read();
    (void)spi_.SR.read();
    ++timeouts_;
    return code_;
  }

  Spi& spi_;  // spi_..shift_ adjacent, all loaded first by read_code(): LDRD pairs
  Gpio& cs_;
  uint32_t select_;
  uint32_t deselect_;
  uint32_t shift_;  // 32 - bits
  uint32_t code_ = 0;
  uint32_t timeouts_ = 0;
  uint32_t errors_ = 0;
};

// Torque sensor: a bridge amplifier with a mid-rail output on one ADC channel, 12 bits. The
// conversion for the next tick is started at the end of each read, so the tick never waits for
// the converter: it takes the result of the conversion started one period earlier (on silicon it
// finished ~1 us after the start). No fresh result (EOC clear): the last value stays and
// stale() counts it. hal::TorqueSensor: code = raw - 2048, |code| <= 2047.
template <class Adc, class AdcCommon>
class AdcTorqueSensor {
 public:
  static constexpr int32_t kMidCode = 2048;
  AdcTorqueSensor(Adc& adc, AdcCommon& common, uint32_t channel) noexcept
      : adc_(adc), common_(common), channel_(channel) {}

  // 12-bit, right aligned, one regular conversion of `channel`, sample time 84 cycles (code 4).
  void init() noexcept {
    common_.CCR.write(adc::kCcrAdcpreDiv4);
    adc_.CR1.write(0);  // RES = 00: 12 bits
    adc_.CR2.write(0);
    if (channel_ < 10) {
      adc_.SMPR2.write(4u << (3u * channel_));
    } else {
      adc_.SMPR1.write(4u << (3u * (channel_ - 10u)));
    }
    adc_.SQR1.write(0);  // L = 0: one conversion
    adc_.SQR3.write(channel_ & 0x1Fu);
    adc_.CR2.write(adc::kCr2Adon | adc::kCr2Eocs);  // ALIGN = 0: right aligned
    start();
  }

  int32_t read_code() noexcept {
    Adc& adc = adc_;
    const uint32_t sr = adc.SR.read();
    // Both branches assign it; an initialiser would be a dead load in the tick (its budget).
    int32_t code;  // NOLINT(cppcoreguidelines-init-variables)
    if ((sr & adc::kSrEoc) != 0) [[likely]] {
      // 12 bits right aligned: DR[15:12] read 0 (RM0090 13.4 data alignment), no mask. Reading
      // DR clears EOC.
      code = static_cast<int32_t>(adc.DR.read()) - kMidCode;
      code_ = code;
    } else {
      code = code_;
      ++stale_;
    }
    // OVR cleared unconditionally instead of tested: the flags are rc_w0, so 1s leave the others
    // as they are (RM0090 13.13.1 ADC_SR), and clearing OVR then SWSTART is the overrun recovery
    // (13.8 data management). A conversion that ends between the SR read and this write keeps
    // its EOC.
    adc.SR.write(kSrFlags & ~adc::kSrOvr);
    start();
    return code;
  }
  int32_t full_scale_code() const noexcept { return kMidCode - 1; }
  uint32_t stale() const noexcept { return stale_; }

 private:
  static constexpr uint32_t kSrFlags = 0x3Fu;  // AWD EOC JEOC JSTRT STRT OVR; 31:6 reserved
  void start() noexcept { adc_.CR2.write(adc::kCr2Adon | adc::kCr2Eocs | adc::kCr2Swstart); }

  Adc& adc_;
  AdcCommon& common_;
  uint32_t channel_;
  int32_t code_ = 0;
  uint32_t stale_ = 0;
};

// Motor drive: a servo amplifier with its own current loop (e.g. a Maxon ESCON) commanded by a
// PWM set value on TIM1 CH1: 10 % duty = -max torque, 50 % = 0, 90 % = +max (the amplifier's
// convention), plus an enable line on a GPIO. hal::MotorDrive.
template <class Tim, class Gpio>
class PwmTorqueDrive {
 public:
  PwmTorqueDrive(Tim& tim, Gpio& enable_port, uint32_t enable_pin, float max_torque_nm) noexcept
      : tim_(tim),
        en_(enable_port),
        enable_(1u << enable_pin),           // BSRR BS: line high
        disable_(1u << (enable_pin + 16u)),  // BSRR BR: line low
        max_nm_(std::isfinite(max_torque_nm) && max_torque_nm > 0.0f ? max_torque_nm : 0.0f) {}  // finite: kReplyAlwaysFinite

  // Edge-aligned PWM at clock / pwm_hz on CH1, preloaded, main output enabled (BDTR.MOE: TIM1 is
  // an advanced timer), started at 50 % (zero torque) with the amplifier disabled.
  void init(uint32_t clock_hz, uint32_t pwm_hz) noexcept {
    period_ = clock_hz / pwm_hz;
    en_.BSRR.write(disable_);
    tim_.CR1.write(0);
    tim_.PSC.write(0);
    tim_.ARR.write(period_ - 1u);
    tim_.CCR1.write(period_ / 2u);
    tim_.CCMR1.write(tim::kCcmrOc1Pwm1 | tim::kCcmrOc1Pe);
    tim_.CCER.write(tim::kCcerCc1e);
    tim_.BDTR.write(tim::kBdtrMoe);
    tim_.EGR.write(tim::kEgrUg);
    tim_.CR1.write(tim::kCr1Arpe | tim::kCr1Cen);
    scale_ = max_nm_ > 0.0f ? 0.4f * static_cast<float>(period_) / max_nm_ : 0.0f;  // 0: no torque
    mid_round_ = 0.5f * static_cast<float>(period_) + 0.5f;  // + 0.5: VCVT truncates
  }

  // The reply is torque_nm in range, else the limit on its side, 0 for NaN: always finite.
  static constexpr bool kReplyAlwaysFinite = true;
  // In range (the common case) costs one compare: |t| <= max is false for NaN too. The limited
  // case has its own tail, so the in-range one returns torque_nm as it came.
  float apply(float torque_nm) noexcept {
    if (!(std::fabs(torque_nm) <= max_nm_)) [[unlikely]]
      return apply_limited(torque_nm);
    command(torque_nm);
    return torque_nm;
  }
  void disable() noexcept {
    tim_.CCR1.write(period_ / 2u);
    if (enabled_) {
      en_.BSRR.write(disable_);
      enabled_ = false;
    }
  }
  uint32_t period() const noexcept { return period_; }

 private:
  void command(float t) noexcept {
    tim_.CCR1.write(static_cast<uint32_t>(mid_round_ + t * scale_));
    if (!enabled_) {  // not [[unlikely]]: inline, the test is one CBNZ over it
      en_.BSRR.write(enable_);
      enabled_ = true;
    }
  }
  // |t| > max or NaN: the limit on t's side, 0 for NaN (both compares false).
  float apply_limited(float t) noexcept {
    t = t > 0.0f ? max_nm_ : t < 0.0f ? -max_nm_ : 0.0f;
    command(t);
    return t;
  }

  Tim& tim_;
  Gpio& en_;
  uint32_t enable_;
  uint32_t disable_;
  float max_nm_;
  float scale_ = 0;
  float mid_round_ = 0;
  uint32_t period_ = 0;
  bool enabled_ = false;
};

}  // namespace tjc::hal::stm32f4
