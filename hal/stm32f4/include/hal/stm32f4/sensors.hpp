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
// CPOL 0, CPHA 1, MSB first): one leading start bit (1), `bits` data bits (1..30), then status
// bits, the last one an error flag (1 = the encoder reports a fault: bad magnet, signal loss). A
// frame with the flag set or the start bit clear keeps the last code and counts an error; MISO
// has a pull-up (board.hpp), so an unplugged encoder reads all ones: an error, never code 0. The
// encoder gives no CRC in this frame format. Chip select is a GPIO driven through BSRR, set high
// before the pin becomes an output (board.hpp). hal::LinkEncoder.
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
        const uint32_t frame = (hi << 16) | lo;
        // Bit 0 clear (the encoder's error flag) and the start bit (bit 31) set: an open MISO,
        // pulled up, reads all ones and fails the first; a line held low fails the second.
        if ((lo & 1u) == 0 && static_cast<int32_t>(frame) < 0) [[likely]] {
          // << 1 drops the start bit, >> (32 - bits) the status bits below the code.
          code_ = (frame << 1) >> shift;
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
// conversion is started by a timer's TRGO (rising edge) that the control timer pulses shortly
// before each tick (ControlTimerDriver::set_trigger_lead_us): 84 + 12 = 96 ADC clocks at 21 MHz
// is 4.6 us (RM0090 13.5), so with the board's lead (conversion_us() + 5 us, 10 us at 168 MHz)
// the result is ready when the tick reads it, and the tick takes a sample ~10 us old, as fresh as
// the encoders' (a software start at the end of each read, as before, gave the tick the sample of
// the previous tick, 1 ms old). The tick never waits for the converter. No fresh result (EOC clear:
// no trigger came; QEMU never sets EOC): the last value stays and stale() counts it.
// hal::TorqueSensor: code = raw - 2048, |code| <= 2047.
template <class Adc, class AdcCommon>
class AdcTorqueSensor {
 public:
  static constexpr int32_t kMidCode = 2048;
  // 84 sampling + 12 conversion cycles of the ADC clock, PCLK2 / 4 (init()).
  static constexpr uint32_t kConversionAdcClocks = 84 + 12, kAdcPrescaler = 4;
  // One conversion in whole microseconds, rounded up: 5 at PCLK2 84 MHz, 24 on the 16 MHz HSI
  // fallback. The trigger must lead the tick by more than this.
  static constexpr uint32_t conversion_us(uint32_t pclk2_hz) noexcept {
    const uint64_t clocks_x_1e6 = uint64_t{kConversionAdcClocks} * kAdcPrescaler * 1'000'000u;
    return static_cast<uint32_t>((clocks_x_1e6 + pclk2_hz - 1u) / pclk2_hz);
  }
  // `trigger`: the EXTSEL code of the timer TRGO that starts each conversion.
  AdcTorqueSensor(Adc& adc, AdcCommon& common, uint32_t channel,
                  uint32_t trigger = adc::kExtselTim3Trgo) noexcept
      : adc_(adc), common_(common), channel_(channel), trigger_(trigger) {}

  // The ADC's power-up time after the first ADON, before a conversion is started (DS8626, ADC
  // characteristics: t_STAB <= 3 us).
  static constexpr uint32_t kStabUs = 3;

  // 12-bit, right aligned, one regular conversion of `channel`, sample time 84 cycles (code 4),
  // started by the trigger's rising edge. `cpu_hz`: the core clock (ClockResult::hclk_hz), for
  // the t_STAB wait: kStabUs x cpu_hz reads of SR, each at least one cycle.
  void init(uint32_t cpu_hz = 168'000'000) noexcept {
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
    // ALIGN = 0: right aligned. The first trigger normally comes a period after the timer
    // starts, long after t_STAB; the wait keeps that true whatever starts the timer.
    adc_.CR2.write(adc::kCr2Adon | adc::kCr2Eocs | adc::kCr2ExtenRising |
                   ((trigger_ & 0xFu) << adc::kCr2ExtselShift));
    for (uint32_t i = 0, n = kStabUs * (cpu_hz / 1'000'000u); i < n; ++i) (void)adc_.SR.read();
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
    // as they are (RM0090 13.13.1 ADC_SR). An overrun (a trigger while EOC was still set: a tick
    // missed, e.g. in a flash erase stall) stops the regular conversions until OVR is cleared;
    // the next trigger then converts again (13.8.1).
    adc.SR.write(kSrFlags & ~adc::kSrOvr);
    return code;
  }
  int32_t full_scale_code() const noexcept { return kMidCode - 1; }
  uint32_t stale() const noexcept { return stale_; }

 private:
  static constexpr uint32_t kSrFlags = 0x3Fu;  // AWD EOC JEOC JSTRT STRT OVR; 31:6 reserved

  Adc& adc_;
  AdcCommon& common_;
  uint32_t channel_;
  uint32_t trigger_;
  int32_t code_ = 0;
  uint32_t stale_ = 0;
};

// The amplifier's PWM set value input (e.g. a Maxon ESCON: 10 Hz..5 kHz, 10..90 % duty). The
// amplifier measures the duty over each period, to a resolution that is better at a low frequency,
// and a new set value is in force a period after the update that loads it: 2 kHz keeps that
// within half the 1 ms tick. +-max torque is 50 % +- duty_span: 15 %..85 % at 0.35, a margin of
// 5 % to the input's limits (its own duty measurement, the timer's rounding); the amplifier's
// 10 % / 90 % points are then set to -+max x 0.4 / duty_span (docs/FIRMWARE.md).
struct PwmSetValue {
  uint32_t pwm_hz = 2'000;
  float duty_span = 0.35f;
  static constexpr uint32_t kMinHz = 10, kMaxHz = 5'000;
  static constexpr float kMaxSpan = 0.4f;  // 10 %..90 %
};

// Motor drive: a servo amplifier with its own current loop commanded by a PWM set value on TIM1
// CH1 (PwmSetValue: 50 % = 0, above it positive torque, the amplifier's convention), plus an
// enable line on a GPIO. hal::MotorDrive.
template <class Tim, class Gpio>
class PwmTorqueDrive {
 public:
  PwmTorqueDrive(Tim& tim, Gpio& enable_port, uint32_t enable_pin, float max_torque_nm) noexcept
      : tim_(tim),
        en_(enable_port),
        enable_(1u << enable_pin),           // BSRR BS: line high
        disable_(1u << (enable_pin + 16u)),  // BSRR BR: line low
        max_nm_(std::isfinite(max_torque_nm) && max_torque_nm > 0.0f ? max_torque_nm : 0.0f) {
  }  // finite: kReplyAlwaysFinite

  // Edge-aligned PWM on CH1 at pwm.pwm_hz from the timer clock (TIM1: ClockResult::tim_apb2_hz),
  // the prescaler the smallest that fits the period in 16 bits, preloaded, main output enabled
  // (BDTR.MOE: TIM1 is an advanced timer), started at 50 % (zero torque) with the amplifier
  // disabled. False for a frequency or span outside PwmSetValue's limits or a clock that cannot
  // make it: the timer is left stopped and the enable line can never go high (a torque command
  // then writes the line's reset bit).
  bool init(uint32_t clock_hz, const PwmSetValue& pwm) noexcept {
    en_.BSRR.write(disable_);
    const uint32_t ticks = pwm.pwm_hz > 0 ? clock_hz / pwm.pwm_hz : 0u;
    const uint32_t psc = ticks > 0 ? (ticks - 1u) / 0x1'0000u : 0u;
    period_ = ticks / (psc + 1u);
    if (pwm.pwm_hz < PwmSetValue::kMinHz || pwm.pwm_hz > PwmSetValue::kMaxHz ||
        !(pwm.duty_span > 0.0f && pwm.duty_span <= PwmSetValue::kMaxSpan) || period_ < 100u ||
        psc > 0xFFFFu) {
      enable_ = disable_;
      period_ = 0;
      scale_ = 0.0f;
      mid_round_ = 0.5f;
      return false;
    }
    tim_.CR1.write(0);
    tim_.PSC.write(psc);
    tim_.ARR.write(period_ - 1u);
    tim_.CCR1.write(period_ / 2u);
    tim_.CCMR1.write(tim::kCcmrOc1Pwm1 | tim::kCcmrOc1Pe);
    tim_.CCER.write(tim::kCcerCc1e);
    tim_.BDTR.write(tim::kBdtrMoe);
    tim_.EGR.write(tim::kEgrUg);
    tim_.CR1.write(tim::kCr1Arpe | tim::kCr1Cen);
    // 0: no torque
    scale_ = max_nm_ > 0.0f ? pwm.duty_span * static_cast<float>(period_) / max_nm_ : 0.0f;
    mid_round_ = 0.5f * static_cast<float>(period_) + 0.5f;  // + 0.5: VCVT truncates
    return true;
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
