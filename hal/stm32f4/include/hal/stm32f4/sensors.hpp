// The joint's sensor and actuator drivers (RM0090 13 ADC, 17 TIM1 PWM, 28 SPI): the link's
// absolute encoder on SPI, the torque sensor's bridge amplifier on the ADC, and the motor drive
// commanded by TIM1 PWM. All reads are bounded: a sensor that does not answer keeps its last value
// and counts the miss (the application's plausibility checks see a stale value, never a hang).
#pragma once

#include <cstdint>

#include "hal/joint_hal.hpp"
#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// Absolute link encoder with an SSI-style serial output read as two 16-bit SPI frames (mode 1:
// CPOL 0, CPHA 1, MSB first): one leading start bit, `bits` data bits, then status bits, the last
// one an error flag (1 = the encoder reports a fault: bad magnet, signal loss). Chip select is a
// GPIO driven through BSRR. hal::LinkEncoder.
template <class Spi, class Gpio>
class SpiAbsoluteEncoder {
 public:
  SpiAbsoluteEncoder(Spi& spi, Gpio& cs_port, uint32_t cs_pin, uint32_t bits) noexcept
      : spi_(spi), cs_(cs_port), cs_pin_(cs_pin), bits_(bits) {}

  // `baud_div_code`: BR field, f_PCLK / 2^(code+1) (code 2: 84 MHz / 8 = 10.5 MHz on SPI1).
  void init(uint32_t baud_div_code = 2) noexcept {
    cs_.BSRR.write(1u << cs_pin_);  // deselect (high)
    spi_.CR1.write(0);
    spi_.CR2.write(0);
    spi_.CR1.write(spi::kCr1Mstr | spi::kCr1Ssm | spi::kCr1Ssi | spi::kCr1Dff16 | spi::kCr1Cpha |
                   ((baud_div_code & 0x7u) << spi::kCr1BrShift));
    spi_.CR1.write(spi_.CR1.read() | spi::kCr1Spe);
  }

  uint32_t read_code() noexcept {
    cs_.BSRR.write(1u << (cs_pin_ + 16u));  // select (low)
    uint32_t hi = 0, lo = 0;
    const bool ok = transfer(hi) && transfer(lo);
    cs_.BSRR.write(1u << cs_pin_);
    if (!ok) {
      ++timeouts_;
      return code_;
    }
    const uint32_t word = (hi << 16) | lo;
    if ((word & 1u) != 0) {  // the encoder's own error flag
      ++errors_;
      return code_;
    }
    code_ = (word >> (31u - bits_)) & (counts_per_rev() - 1u);
    return code_;
  }
  uint32_t counts_per_rev() const noexcept { return 1u << bits_; }
  uint32_t timeouts() const noexcept { return timeouts_; }
  uint32_t errors() const noexcept { return errors_; }

 private:
  static constexpr uint32_t kBudget = 200;  // polls; one 16-bit frame at 10.5 MHz is ~1.5 us

  bool transfer(uint32_t& rx) noexcept {
    if (!wait_bits(spi_.SR, spi::kSrTxe, spi::kSrTxe, kBudget)) return false;
    spi_.DR.write(0);
    if (!wait_bits(spi_.SR, spi::kSrRxne, spi::kSrRxne, kBudget)) return false;
    rx = spi_.DR.read() & 0xFFFFu;
    return true;
  }

  Spi& spi_;
  Gpio& cs_;
  uint32_t cs_pin_;
  uint32_t bits_;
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
    adc_.CR1.write(0);
    adc_.CR2.write(0);
    if (channel_ < 10) {
      adc_.SMPR2.write(4u << (3u * channel_));
    } else {
      adc_.SMPR1.write(4u << (3u * (channel_ - 10u)));
    }
    adc_.SQR1.write(0);  // L = 0: one conversion
    adc_.SQR3.write(channel_ & 0x1Fu);
    adc_.CR2.write(adc::kCr2Adon | adc::kCr2Eocs);
    start();
  }

  int32_t read_code() noexcept {
    const uint32_t sr = adc_.SR.read();
    if ((sr & adc::kSrEoc) != 0) {
      code_ = static_cast<int32_t>(adc_.DR.read() & 0xFFFu) - kMidCode;  // reading DR clears EOC
    } else {
      ++stale_;
    }
    if ((sr & adc::kSrOvr) != 0) adc_.SR.write(~adc::kSrOvr);  // rc_w0
    start();
    return code_;
  }
  int32_t full_scale_code() const noexcept { return kMidCode - 1; }
  uint32_t stale() const noexcept { return stale_; }

 private:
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
      : tim_(tim), en_(enable_port), en_pin_(enable_pin), max_nm_(max_torque_nm) {}

  // Edge-aligned PWM at clock / pwm_hz on CH1, preloaded, main output enabled (BDTR.MOE: TIM1 is
  // an advanced timer), started at 50 % (zero torque) with the amplifier disabled.
  void init(uint32_t clock_hz, uint32_t pwm_hz) noexcept {
    period_ = clock_hz / pwm_hz;
    en_.BSRR.write(1u << (en_pin_ + 16u));
    tim_.CR1.write(0);
    tim_.PSC.write(0);
    tim_.ARR.write(period_ - 1u);
    tim_.CCR1.write(period_ / 2u);
    tim_.CCMR1.write(tim::kCcmrOc1Pwm1 | tim::kCcmrOc1Pe);
    tim_.CCER.write(tim::kCcerCc1e);
    tim_.BDTR.write(tim::kBdtrMoe);
    tim_.EGR.write(tim::kEgrUg);
    tim_.CR1.write(tim::kCr1Arpe | tim::kCr1Cen);
    scale_ = 0.4f * static_cast<float>(period_) / max_nm_;
    mid_ = 0.5f * static_cast<float>(period_);
  }

  float apply(float torque_nm) noexcept {
    float t = torque_nm;
    if (!(t <= max_nm_)) t = t > max_nm_ ? max_nm_ : 0.0f;  // NaN -> 0
    if (t < -max_nm_) t = -max_nm_;
    tim_.CCR1.write(static_cast<uint32_t>(mid_ + t * scale_ + 0.5f));
    if (!enabled_) {
      en_.BSRR.write(1u << en_pin_);
      enabled_ = true;
    }
    return t;
  }
  void disable() noexcept {
    tim_.CCR1.write(period_ / 2u);
    if (enabled_) {
      en_.BSRR.write(1u << (en_pin_ + 16u));
      enabled_ = false;
    }
  }
  uint32_t period() const noexcept { return period_; }

 private:
  Tim& tim_;
  Gpio& en_;
  uint32_t en_pin_;
  float max_nm_;
  float scale_ = 0;
  float mid_ = 0;
  uint32_t period_ = 0;
  bool enabled_ = false;
};

}  // namespace tjc::hal::stm32f4
