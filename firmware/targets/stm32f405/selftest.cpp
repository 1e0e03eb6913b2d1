// The QEMU self-test (tjc_joint_stm32f405_qemu only, never flashed; tests/qemu/CMakeLists.txt
// lists the console lines it is checked by). The board main runs as on the board and calls the
// hooks of selftest.hpp; here the self-test
// - before the tick starts, runs one parameter store (QEMU: the flash is ROM and its controller
//   reads 0, so the store ends in blank_check_failed) and asks for position mode and the enable;
// - takes the control tick from SysTick (QEMU's TIM model cannot make a periodic interrupt,
//   systick_timer.hpp);
// - after each tick plays the host (a position setpoint per tick, as it would arrive over CAN,
//   and every state and mode change a host can ask for), writes parameters with the drive off,
//   checks a store is refused with the drive on and that a stall latches control_overrun unless
//   the timing checks are suspended, then clears the faults and runs on with the friction
//   feed-forward on (its ticks timed apart), then likewise with the 2-DOF reference feed-forward
//   on instead; after 2300 ticks prints the tick costs, then raises
//   one UsageFault to check that the fault record survives the reset and is reported by the next
//   boot, and ends with TJC_DONE; then restarts into the bootloader as update_command
//   enter_bootloader does (the bootloader says it stays: `requested`).
#include <bit>
#include <cstdint>

#include "app/param_store_flow.hpp"
#include "console_names.hpp"
#include "cortex_m.hpp"
#include "image.hpp"
#include "selftest.hpp"
#include "systick_timer.hpp"

namespace tjc::board::selftest {
namespace {

using target::Text;
using Kind = app::Command::Kind;

target::SysTickControlTimer* g_systick = nullptr;

void write_parameter(protocol::ParamId id, float value) {
  app::Command w{Kind::write_parameter};
  w.param_id = static_cast<uint16_t>(id);
  w.param_type = protocol::ParamType::float32;
  w.param_bits = std::bit_cast<uint32_t>(value);
  g_joint.submit(w);
}
void write_parameter(protocol::ParamId id, bool value) {
  app::Command w{Kind::write_parameter};
  w.param_id = static_cast<uint16_t>(id);
  w.param_type = protocol::ParamType::boolean;
  w.param_bits = value ? 1u : 0u;
  g_joint.submit(w);
}

// The last tick's costs, in the main loop right after it (the tick that applied the write).
void report_write(const Board& b, const char* what) {
  const TickCosts& c = g_tick_costs;
  app::ParamResult r;
  const bool answered = !b.can_ok && g_joint.take_param_result(r);  // else the endpoint's
  b.text << "selftest: parameter write with the drive off (" << what
         << "): " << (answered ? (r.status == protocol::ParamStatus::ok ? "ok" : "failed") : "sent")
         << ", its tick " << c.last << " instructions to the actuation and " << c.last_after
         << " after it";
  b.say(b.text);
}

// About `ms` of QEMU's virtual time (under -icount shift=0 an instruction is 1 ns) with the
// interrupts masked: the tick due meanwhile comes late.
void stall_masked(uint32_t ms) {
  target::disable_irq();
  for (uint32_t i = 0; i < ms * (1'000'000u / 258u); ++i) {
    target::busy_256_instructions();
  }
  target::enable_irq();
}

// Every kind of change the host can ask for, so that command_tick_instructions covers them: a
// mode change each way, a quick stop (its ramp ends at once on QEMU's still joint: the hold) and
// the enable out of it, a disable and the enable that restarts the torque loop.
void play_commands(const Board& b, uint32_t now) {
  static const float tau = static_cast<float>(g_joint.config().control.dob.filter_time_constant_s);
  switch (now) {
    case 10:
      g_joint.submit({Kind::select_mode, app::ControlMode::torque});
      break;
    case 12:
      g_joint.submit({Kind::select_mode, app::ControlMode::position});
      break;
    case 15:
      g_joint.submit({Kind::quick_stop});
      break;
    case 20:
      g_joint.submit({Kind::enable});
      break;
    case 25:
      g_joint.submit({Kind::disable});
      break;
    // Parameter writes with the drive off, each installed after a tick's actuation: the
    // observer's filter (a redesign: the longest write and the deepest stack), back, and one the
    // observer does not depend on (it keeps its design).
    case 26:
      write_parameter(protocol::ParamId::dob_filter_time_constant_s, tau + 0.001f);
      break;
    // Each write: handed over by the next tick, prepared by the main loop, installed and
    // answered by the tick after.
    case 28:
      report_write(b, "the observer's filter");
      write_parameter(protocol::ParamId::dob_filter_time_constant_s, tau);
      break;
    case 30:
      report_write(b, "the observer's filter back");
      write_parameter(protocol::ParamId::command_timeout_s, 0.05f);
      break;
    case 32:
      report_write(b, "a timeout");
      break;
    case 34:
      g_joint.submit({Kind::enable});
      break;
    case 36: {
      const app::Telemetry tm = g_joint.telemetry();
      b.text << "selftest: after the mode changes, quick stop, disable and enable: ";
      b.say(put_joint_status(b.text, tm));
      const app::TickTiming& timing = g_joint.timing();
      b.text << "selftest: tick timing (TIM5): jitter max " << timing.jitter_max_us << " us, last "
             << timing.jitter_last_us << " us, overruns " << timing.overruns;
      b.say(b.text);
      break;
    }
    default:
      break;
  }
}

// The tick's clock is time (TIM5), not a tick count: a 3 ms stall with the interrupts masked
// makes the next tick an overrun (a fault); the same stall with the timing checks suspended, as
// the board does around a flash erase, does not.
void play_stalls(const Board& b, uint32_t now) {
  static uint32_t overruns_before = 0, stalled_at = 0;
  if (stalled_at != 0 && now > stalled_at) {  // the tick after the stall has run
    const bool suspended = stalled_at == 1500;
    if (suspended) g_joint.resume_timing_checks();
    b.text << "selftest: a 3 ms stall" << (suspended ? " with the timing checks suspended" : "")
           << ": overruns +" << g_joint.timing().overruns - overruns_before << ", control_overrun "
           << ((g_joint.faults() & app::kFaultControlOverrun) != 0 ? "latched" : "not latched");
    b.say(b.text);
    stalled_at = 0;
  }
  if (now == 1500 || now == 1600) {  // suspended first: the second stall latches the fault
    if (now == 1500) g_joint.suspend_timing_checks();
    overruns_before = g_joint.timing().overruns;
    stall_masked(3);
    stalled_at = now;
  }
}

// The tick with the friction feed-forward on (issue 18: tune chooses it on half the joints), after
// the stalls: the faults cleared (the drive is off), the feed-forward switched on (a write, so
// with the drive off), enabled again in position mode; from there to the end every tick counts
// as friction_ff (image.hpp TickCosts), its control ticks, its commands' and a fault's alike.
void play_friction_ff(const Board& b, uint32_t now) {
  switch (now) {
    case 1700:
      g_joint.submit({Kind::clear_faults});
      write_parameter(protocol::ParamId::friction_feedforward, true);
      break;
    case 1705: {
      app::ParamResult r;
      const bool answered = !b.can_ok && g_joint.take_param_result(r);  // else the endpoint's
      b.text << "selftest: friction feed-forward on (drive off): "
             << (answered ? (r.status == protocol::ParamStatus::ok ? "ok" : "failed") : "sent");
      b.say(b.text);
      g_joint.submit({Kind::enable});
      break;
    }
    default:
      break;
  }
}

// The same with the 2-DOF reference feed-forward (parameter 74) on instead, from tick 2000: the
// faults cleared, the friction feed-forward off and the reference's on, enabled again; every tick
// from there counts as reference_ff.
void play_reference_ff(const Board& b, uint32_t now) {
  switch (now) {
    case 2000:
      g_joint.submit({Kind::clear_faults});
      write_parameter(protocol::ParamId::friction_feedforward, false);
      break;
    case 2003:
      write_parameter(protocol::ParamId::reference_feedforward, true);
      break;
    case 2006: {
      app::ParamResult r;
      bool ok = !b.can_ok;  // else the endpoint answers
      for (int i = 0; i < 2 && ok; ++i) {
        ok = g_joint.take_param_result(r) && r.status == protocol::ParamStatus::ok;
      }
      b.text << "selftest: reference feed-forward on (drive off): "
             << (b.can_ok ? "sent" : (ok ? "ok" : "failed"));
      b.say(b.text);
      g_joint.submit({Kind::enable});
      break;
    }
    default:
      break;
  }
}

void report_costs(const Board& b, uint32_t now) {
  Text& t = b.text;
  const app::Telemetry tm = g_joint.telemetry();
  t << "ticks: " << now << ' ';
  b.say(put_joint_status(t, tm));
  const TickCosts& c = g_tick_costs;
  t << "tick_instructions: " << c.control.max << "  (" << c.control.ticks
    << " control ticks: state, mode and faults unchanged; last " << c.last << ")";
  b.say(t);
  t << "fault_tick_instructions: " << c.fault.max << "  (" << c.fault.ticks
    << " ticks that latched a fault)";
  b.say(t);
  t << "command_tick_instructions: " << c.command.max << "  (" << c.command.ticks
    << " ticks in which a command changed the state or the mode)";
  b.say(t);
  // What the ticks do after the actuation: the state, mode and parameter commands (the parameter
  // write is a control tick: it changes neither the state nor the mode).
  t << "after_actuation_instructions: " << c.command.after_max << " in command ticks, "
    << c.control.after_max << " in control ticks (the parameter write's), " << c.fault.after_max
    << " in fault ticks";
  b.say(t);
  t << "friction_ff_tick_instructions: " << c.friction_ff.max << "  (" << c.friction_ff.ticks
    << " ticks with the friction feed-forward on, every kind)";
  b.say(t);
  t << "reference_ff_tick_instructions: " << c.reference_ff.max << "  (" << c.reference_ff.ticks
    << " ticks with the reference feed-forward on, every kind)";
  b.say(t);
  t << "stack_used: " << static_cast<uint32_t>(target::stack_used()) << " of "
    << static_cast<uint32_t>(target::stack_size());
  b.say(t);
}

}  // namespace

void qemu::before_tick(const Board& b) {
  // A store with the drive off, before the tick runs (QEMU: ends in a failed status).
  b.store_parameters(b.text);
  g_joint.submit({Kind::select_mode, app::ControlMode::position});
  g_joint.submit({Kind::enable});
}

bool qemu::start_control_tick(hal::TickHandler tick) {
  static target::SysTickControlTimer timer{target::measure_systick_hz_under_icount()};
  g_systick = &timer;
  return timer.start(1000, tick, nullptr);
}

void qemu::after_tick(const Board& b, uint32_t now) {
  // The host's part: a fresh position setpoint every tick (0.2 rad/s ramp).
  app::Command c;
  c.kind = Kind::position_setpoint;
  c.sequence = static_cast<uint8_t>(now);
  c.angle_rad = 0.0002f * static_cast<float>(now % 1000);
  c.velocity_rad_s = 0.2f;
  g_joint.submit(c);
  play_commands(b, now);
  play_stalls(b, now);
  play_friction_ff(b, now);
  play_reference_ff(b, now);
  if (now == 1000) {
    b.text << "selftest: store with the drive "
           << (app::store_allowed(g_joint.state()) ? "off" : "on");
    b.say(b.text);
    b.store_parameters(b.text);
  }
  if (now == 2300) {
    report_costs(b, now);
    if (b.faults_recorded == 0) {
      b.text << "selftest: raising a UsageFault (undefined instruction)";
      b.say(b.text);
      asm volatile("udf #0");
    }
    b.text << "TJC_DONE";
    b.say(b.text);
    // Last: into the bootloader through the request word; it stays ("requested").
    b.text << "selftest: restart into the bootloader";
    b.say(b.text);
    b.restart_into_bootloader(b.text);
  }
}

}  // namespace tjc::board::selftest

extern "C" void SysTick_Handler() {
  if (tjc::board::selftest::g_systick != nullptr) tjc::board::selftest::g_systick->on_interrupt();
}
