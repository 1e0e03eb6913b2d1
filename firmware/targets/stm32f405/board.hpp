// The joint board around the STM32F405: pin map, peripheral choice and the HAL bundle the
// application is instantiated with (hal::JointHal). One place to change for another board.
//
//   motor encoder  TIM2 encoder mode (32 bit), CH1 PA0 / CH2 PA1 (AF1) hal::MotorEncoder
//   link encoder   SPI1 SCK PA5 / MISO PA6 (pull-up) / MOSI PA7 (AF5),  hal::LinkEncoder (19 bit)
//                  CS PA4 (high before it is an output)
//   torque sensor  ADC1 channel 10 on PC0 (bridge amplifier, mid-rail) hal::TorqueSensor,
//                  converted on TIM3's TRGO, adc_trigger_lead_us() before each tick
//   motor drive    TIM1 CH1 PA8 (AF1) PWM set value 2 kHz, enable PB0   hal::MotorDrive
//   CAN            CAN1 RX PB8 / TX PB9 (AF9), 1 Mbit/s                hal::CanPort
//   control tick   TIM3 update interrupt, 1 kHz
//   tick counter   DWT CYCCNT (CPU cycles); the QEMU self-test: TIM2, PSC 0, free running,
//                  its instruction counter, and the encoder on TIM8 (unmodelled there, reads 0)
//   clock          TIM5, 1 MHz, free running (hal::Clock)
//   console        USART1 TX PA9 / RX PA10 (AF7), 115200 8N1
#pragma once

#include <cstdint>
#include <type_traits>

#include "board_variant.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/clock.hpp"
#include "hal/stm32f4/registers.hpp"
#include "hal/stm32f4/sensors.hpp"
#include "hal/stm32f4/system.hpp"
#include "hal/stm32f4/timers.hpp"

namespace tjc::board {

namespace f4 = hal::stm32f4;
using Tim = f4::TimBlock<f4::MmioReg>;
using Gpio = f4::GpioBlock<f4::MmioReg>;
using Spi = f4::SpiBlock<f4::MmioReg>;
using Adc = f4::AdcBlock<f4::MmioReg>;
using AdcCommon = f4::AdcCommonBlock<f4::MmioReg>;
using Can = f4::CanBlock<f4::MmioReg>;

inline constexpr uint32_t kIrqCan1Rx0 = 20, kIrqCan1Sce = 22, kIrqTim3 = 29;
inline constexpr uint32_t kLinkEncoderBits = 19;
inline constexpr uint32_t kMotorCountsPerRev = 16384;  // 4096-line encoder, x4
inline constexpr double kTorqueRangeNm = 50.0;         // +-2047 codes over +-50 Nm
inline constexpr float kMaxMotorTorqueNm = 0.3f;       // the amplifier's current limit x kt
// The amplifier's set value input (sensors.hpp PwmSetValue): 2 kHz inside its 10 Hz..5 kHz,
// +-max torque on 15 %/85 % inside its 10..90 %.
inline constexpr f4::PwmSetValue kPwmSetValue{2'000, 0.35f};
inline constexpr uint32_t kCanBitrate = 1'000'000;
// TIM3 pulses TRGO this long before each tick to start the torque conversion: the conversion
// (4.6 us at PCLK2 84 MHz, 24 us on the HSI fallback) and 5 us for the interrupt entry and the
// tick's first reads. The tick reads a sample this old: 10 us at 168 MHz (the SIL's
// torque_sensor.delay_ticks = 0 models it).
inline constexpr uint32_t adc_trigger_lead_us(uint32_t pclk2_hz) {
  return f4::AdcTorqueSensor<Adc, AdcCommon>::conversion_us(pclk2_hz) + 5u;
}
static_assert(adc_trigger_lead_us(84'000'000) == 10);

// Monotonic microseconds (hal::LowWordClock): TIM5 counting at 1 MHz, extended to 64 bits by the
// control tick's count (its 32 bits wrap every 71.6 minutes; the ticks are within a few ms of it).
// The tick reads the 32 bits alone: the interval it checks for jitter and overrun is time.
// TIM5 starts before the control timer, so the count is never behind the ticks.
struct BoardClock {
  volatile uint32_t* ticks;
  uint32_t period_us;
  f4::MicrosecondCounter<Tim> counter;
  uint32_t now_us32() const noexcept { return counter.now_us32(); }
  uint64_t now_us() const noexcept {
    const uint64_t coarse = static_cast<uint64_t>(*ticks) * period_us;
    return f4::extend_us(coarse, counter.now_us32());
  }
};

// The tick's cost counter. On silicon the core's cycle counter (ARMv7-M DWT CYCCNT, enabled by
// DEMCR.TRCENA), which leaves TIM2 to the motor encoder: the two 32-bit timers are the encoder
// and the microsecond clock. QEMU has no cycle counter, and under -icount TIM2 counts one per
// instruction: the self-test keeps TIM2 as its counter, and its encoder on TIM8 (not modelled
// by QEMU: it reads 0, as a joint at rest; QEMU's TIM2-5 would count at 1 GHz in any mode).
// Both read one word at a fixed address, so the tick's instruction count is the same.
struct DwtCycleCounter {
  static volatile uint32_t& reg(uintptr_t a) {
    // NOLINTNEXTLINE(performance-no-int-to-ptr): the core's debug registers are at fixed addresses
    return *reinterpret_cast<volatile uint32_t*>(a);
  }
  static constexpr uintptr_t kDemcr = 0xE000'EDFC, kDwtCtrl = 0xE000'1000, kDwtCyccnt = 0xE000'1004;
  void start() noexcept {
    reg(kDemcr) = reg(kDemcr) | (1u << 24);  // TRCENA
    reg(kDwtCyccnt) = 0;
    reg(kDwtCtrl) = reg(kDwtCtrl) | 1u;  // CYCCNTENA
  }
  uint32_t now() const noexcept { return reg(kDwtCyccnt); }
};
// QEMU's: TIM2 free running (PSC 0), one count per instruction under -icount shift=0.
struct Tim2InstructionCounter : f4::FreeRunningCounter<Tim> {
  Tim2InstructionCounter() noexcept : FreeRunningCounter(f4::mmio::tim<f4::addr::kTim2>()) {}
};
using TickCounter = std::conditional_t<kQemu, Tim2InstructionCounter, DwtCycleCounter>;
inline constexpr uintptr_t kMotorEncoderTim = kQemu ? f4::addr::kTim8 : f4::addr::kTim2;
inline uint32_t tick_count() noexcept {
  return TickCounter{}.now();
}

// The tick's timing probe (hal::HasTickProbe): the tick counter when the tick has actuated.
struct TickProbe {
  volatile uint32_t actuated_count = 0;
  void actuated() noexcept { actuated_count = tick_count(); }
};

struct JointHal {
  f4::EncoderTimer<Tim> motor_encoder;
  f4::SpiAbsoluteEncoder<Spi, Gpio> link_encoder;
  f4::AdcTorqueSensor<Adc, AdcCommon> torque_sensor;
  f4::PwmTorqueDrive<Tim, Gpio> drive;
  BoardClock clock;
  TickProbe tick_probe;
};
static_assert(hal::JointHal<JointHal>);

// Clocks and pins for everything above (RM0090 7.3.10-7.3.14, 8.3).
inline void enable_peripherals() {
  auto& rcc = f4::mmio::rcc();
  f4::set_bits(rcc.AHB1ENR, f4::rcc::kAhb1GpioA | f4::rcc::kAhb1GpioB | f4::rcc::kAhb1GpioC);
  f4::set_bits(rcc.APB1ENR,
               f4::rcc::kApb1Tim2 | f4::rcc::kApb1Tim3 | f4::rcc::kApb1Tim5 | f4::rcc::kApb1Can1);
  f4::set_bits(rcc.APB2ENR,
               f4::rcc::kApb2Tim1 | f4::rcc::kApb2Usart1 | f4::rcc::kApb2Adc1 | f4::rcc::kApb2Spi1);
  auto& a = f4::mmio::gpio<f4::addr::kGpioA>();
  auto& b = f4::mmio::gpio<f4::addr::kGpioB>();
  auto& c = f4::mmio::gpio<f4::addr::kGpioC>();
  using M = f4::gpio::Mode;
  f4::configure_pin(a, 9, M::alternate, 7);                           // USART1 TX
  f4::configure_pin(a, 10, M::alternate, 7);                          // USART1 RX
  f4::configure_pin(a, 5, M::alternate, 5);                           // SPI1 SCK
  f4::configure_pin(a, 6, M::alternate, 5, f4::gpio::Pull::up);       // SPI1 MISO: open reads 1s
  f4::configure_pin(a, 7, M::alternate, 5);                           // SPI1 MOSI
  f4::configure_pin(a, 4, M::output, 0, f4::gpio::Pull::none, true);  // link encoder CS, high
  f4::configure_pin(a, 8, M::alternate, 1);                           // TIM1 CH1
  f4::configure_pin(b, 0, M::output);                                 // drive enable
  f4::configure_pin(b, 8, M::alternate, 9);                           // CAN1 RX
  f4::configure_pin(b, 9, M::alternate, 9);                           // CAN1 TX
  f4::configure_pin(a, 0, M::alternate, 1);                           // TIM2 CH1 (motor encoder A)
  f4::configure_pin(a, 1, M::alternate, 1);                           // TIM2 CH2 (motor encoder B)
  f4::configure_pin(c, 0, M::analog);                                 // ADC1 IN10
}

}  // namespace tjc::board
