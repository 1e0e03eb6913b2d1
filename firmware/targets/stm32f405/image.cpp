// The image's control-path objects and the tick handler, in their own translation unit compiled
// at -O3 (the rest of the image is -Os for size): the only caller of Joint::tick(), so the -O3
// instantiation is the one linked.
#include "image.hpp"

namespace tjc::board {

volatile uint32_t g_ticks = 0;
uint32_t g_tick_max = 0;
uint32_t g_tick_last = 0;
uint32_t g_transition_tick_max = 0;
uint32_t g_transition_ticks = 0;
f4::FreeRunningCounter<Tim> g_counter{f4::mmio::tim<f4::addr::kTim2>()};

JointHal g_hal{
    f4::EncoderTimer<Tim>{f4::mmio::tim<f4::addr::kTim8>()},
    f4::SpiAbsoluteEncoder<Spi, Gpio>{f4::mmio::spi<f4::addr::kSpi1>(),
                                      f4::mmio::gpio<f4::addr::kGpioA>(), 4, kLinkEncoderBits},
    f4::AdcTorqueSensor<Adc, AdcCommon>{f4::mmio::adc1(), f4::mmio::adc_common(), 10},
    f4::PwmTorqueDrive<Tim, Gpio>{f4::mmio::tim<f4::addr::kTim1>(),
                                  f4::mmio::gpio<f4::addr::kGpioB>(), 0, kMaxMotorTorqueNm},
    TickClock{&g_ticks, 1000}};
JointT g_joint{g_hal};

void on_tick(void*) {
  const app::DriveState before = g_joint.state();
  const uint32_t t0 = g_counter.now();
  g_joint.tick();
  const uint32_t n = g_counter.now() - t0;
  g_tick_last = n;
  if (g_ticks > 0) {
    if (g_joint.state() == before) {
      if (n > g_tick_max) g_tick_max = n;
    } else {
      ++g_transition_ticks;
      if (n > g_transition_tick_max) g_transition_tick_max = n;
    }
  }
  g_ticks = g_ticks + 1;
}

}  // namespace tjc::board
