// The image's control-path objects and the tick handler, in their own translation unit compiled
// at -O3 (the rest of the image is -Os for size): the only caller of Joint::tick(), so the -O3
// instantiation is the one linked.
#include "image.hpp"

#include <atomic>

namespace tjc::board {

volatile uint32_t g_ticks = 0;
TickCosts g_tick_costs{};
TickCounter g_counter{};

JointHal g_hal{
    f4::EncoderTimer<Tim>{f4::mmio::tim<kMotorEncoderTim>()},
    f4::SpiAbsoluteEncoder<Spi, Gpio>{f4::mmio::spi<f4::addr::kSpi1>(),
                                      f4::mmio::gpio<f4::addr::kGpioA>(), 4, kLinkEncoderBits},
    f4::AdcTorqueSensor<Adc, AdcCommon>{f4::mmio::adc1(), f4::mmio::adc_common(), 10,
                                        f4::adc::kExtselTim3Trgo},
    f4::PwmTorqueDrive<Tim, Gpio>{f4::mmio::tim<f4::addr::kTim1>(),
                                  f4::mmio::gpio<f4::addr::kGpioB>(), 0, kMaxMotorTorqueNm},
    BoardClock{&g_ticks, 1000, f4::MicrosecondCounter<Tim>{f4::mmio::tim<f4::addr::kTim5>()}},
    TickProbe{}};
JointT g_joint{g_hal};

void on_tick(void*) {
  const app::DriveState state = g_joint.state();
  const app::ControlMode mode = g_joint.mode();
  const uint16_t faults = g_joint.faults();
  const control::ControllerConfig& cc = g_joint.config().control;
  const bool friction_ff = cc.compensation == control::Compensation::dob && cc.friction_ff.enabled;
  const bool reference_ff = cc.reference_ff.enabled;
  // The loads above are the probe's, not the tick's: kept out of the timed window (the
  // compiler would otherwise schedule them after the counter's read).
  std::atomic_signal_fence(std::memory_order_seq_cst);
  const uint32_t t0 = g_counter.now();
  g_joint.tick();
  const uint32_t end = g_counter.now();
  const uint32_t actuated = g_hal.tick_probe.actuated_count;
  TickCosts& c = g_tick_costs;
  c.last = actuated - t0;
  c.last_after = end - actuated;
  if (g_ticks > 0) {  // the first tick also sets the encoders' references (Joint::start)
    TickCosts::Kind& k = reference_ff                                         ? c.reference_ff
                         : friction_ff                                        ? c.friction_ff
                         : g_joint.faults() != faults                         ? c.fault
                         : g_joint.state() != state || g_joint.mode() != mode ? c.command
                                                                              : c.control;
    ++k.ticks;
    if (c.last > k.max) k.max = c.last;
    if (end - actuated > k.after_max) k.after_max = end - actuated;
  }
  g_ticks = g_ticks + 1;
}

}  // namespace tjc::board

TJC_TICK_PATH_INSTANCES()
