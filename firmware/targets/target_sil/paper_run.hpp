// The target-SIL run of the paper scenario, generic over the board (which provides the 1 kHz
// timer interrupt, the instruction counter and the console). Prints, line by line:
//   target_sil: <board> scalar=<float|q16> controller=<dob|friction>
//   metric <name> <decimal> <IEEE bits>          (the host SIL's summary JSON fields)
//   tick_instructions: <max>  (mean, min over ticks 1..9999; where the max was; first tick)
//     Joint::tick() alone
//   simulation_instructions: <max> (mean)   plant + sensor models + metrics per period
//   late_periods: <n>  stack_used: <bytes> of <bytes>
#pragma once

#include <cstdint>
#include <cstring>

#include "app/joint.hpp"
#include "app/paper_config.hpp"
#include "cortex_m.hpp"
#include "hal/control_timer.hpp"
#include "target_sil.hpp"
#include "text.hpp"

namespace tjc::target {

// Board: start_tick(handler, ctx), stop_tick(), counter() (raw counts, as cheap to read as it
// gets: the reads are inside the measured interval), instructions(counts) (a difference of counts
// in instructions), print(const char*), const char* name().
template <typename S, class Board>
bool run_paper_target_sil(Board& board, control::Compensation compensation, const char* scalar) {
  constexpr double kPeriod = 1e-3;
  constexpr int64_t kTicks = 10'000;  // 10 s, the scenario's default
  static SilBundle sim{SilBundle::Params{}};
  using JointT = app::Joint<SilBundle::Hal, S>;
  static JointT joint(sim.hal);
  Text line;
  line << "target_sil: " << board.name() << " scalar=" << scalar
       << " controller=" << (compensation == control::Compensation::dob ? "dob" : "friction");
  board.print(line.c_str());
  if (const control::ConfigError e = joint.configure(app::paper_joint_config(compensation))) {
    line.clear();
    line << "configure failed: " << e.field;
    board.print(line.c_str());
    return false;
  }

  // Everything of one period runs in the timer interrupt, in the host SIL's order: the plant's
  // soft-float double arithmetic can take longer than a period at hard friction reversals (refined
  // substeps; docs/FIRMWARE.md, "Code generation, as measured", has the counts). In the interrupt
  // a long period only delays the next interrupt (it stays
  // pending), so tick k+1 always follows plant step k; a main-loop plant would be overtaken by
  // the next tick. Such late periods are counted and printed, not hidden.
  struct Run {
    JointT* joint;
    Board* board;
    StreamingMetrics metrics{kPeriod, 1.0};  // metrics_start_s(paper, 10 s) = min(1, 5)
    double true_torque = 0;
    volatile uint32_t done = 0;
    uint32_t tick_first = 0, tick_max = 0, tick_max_at = 0, tick_min = 0xFFFF'FFFFu;
    uint64_t tick_sum = 0;
    uint32_t sim_max = 0;
    uint64_t sim_sum = 0;
    uint32_t late = 0;  // periods whose work ran past the next interrupt's due time
    uint32_t last_start = 0;
    uint32_t interval_max = 0, interval_min = 0xFFFF'FFFFu;

    void submit_setpoint(uint32_t k) {
      const PaperReference r = paper_reference(static_cast<double>(k) * kPeriod);
      app::Command c;
      c.kind = app::Command::Kind::position_setpoint;
      c.sequence = static_cast<uint8_t>(k);
      c.angle_rad = static_cast<float>(r.angle_rad);
      c.velocity_rad_s = static_cast<float>(r.velocity_rad_s);
      joint->submit(c);
    }
    void period() {
      const uint32_t k = done;
      if (k >= static_cast<uint32_t>(kTicks)) return;
      // Only the tick between the two counter reads; the interval bookkeeping after them.
      const uint32_t t0 = board->counter();
      joint->tick();
      const uint32_t t1 = board->counter();
      const uint32_t since = board->instructions(t0 - last_start);  // since the last period
      if (k > 0 && since > 1'500'000u) ++late;
      interval_max = (k > 0 && since > interval_max) ? since : interval_max;
      interval_min = (k > 0 && since < interval_min) ? since : interval_min;
      last_start = t0;
      const uint32_t n = board->instructions(t1 - t0);
      if (k == 0) {
        tick_first = n;  // applies select_mode + enable: not the steady tick
      } else {
        if (n > tick_max) {
          tick_max = n;
          tick_max_at = k;
        }
        tick_min = n < tick_min ? n : tick_min;
        tick_sum += n;
      }
      const app::Telemetry tm = joint->telemetry();
      sim.advance();
      metrics.add(static_cast<double>(k) * kPeriod, static_cast<double>(tm.link_angle_rad),
                  static_cast<double>(tm.angle_ref_rad), static_cast<double>(tm.joint_torque_nm),
                  true_torque, static_cast<double>(tm.torque_ref_nm), tm.status, tm.faults);
      sim.sample_sensors();
      true_torque = sim.plant().joint_torque_nm();
      if (k + 1 < static_cast<uint32_t>(kTicks)) submit_setpoint(k + 1);
      const uint32_t w = board->instructions(board->counter() - t1);
      sim_max = w > sim_max ? w : sim_max;
      sim_sum += w;
      done = k + 1;
    }
  };
  static Run run{&joint, &board};
  auto on_tick = [](void* ctx) { static_cast<Run*>(ctx)->period(); };

  joint.submit({app::Command::Kind::select_mode, app::ControlMode::position});
  joint.submit({app::Command::Kind::enable});
  run.submit_setpoint(0);
  sim.sample_sensors();
  run.true_torque = sim.plant().joint_torque_nm();

  board.start_tick(+on_tick, &run);
  // Busy-wait, not WFI: under `-icount shift=0,sleep=off` QEMU 7.2 loses every other timer
  // interrupt that should wake the CPU from WFI (measured: 2 ms between ticks of a 1 ms timer on
  // both machines); with the CPU executing, the tick comes every 1 M instructions = 1 ms. The
  // loop body is 256 straight-line instructions so QEMU runs it as long translation blocks (a
  // 3-instruction poll loop made a run take minutes); an interrupt is taken at the end of a block.
  while (run.done < static_cast<uint32_t>(kTicks)) {
    tjc::target::busy_256_instructions();
    joint.background();  // the main loop's share of a parameter write (none in this run)
  }
  board.stop_tick();
  StreamingMetrics& metrics = run.metrics;

  metrics.for_each([&](const StreamingMetrics::Field& f) {
    line.clear();
    line << "metric " << f.name << ' ';
    line.real(f.value);
    board.print(line.c_str());
  });
  const auto steady = static_cast<uint64_t>(kTicks - 1);
  line.clear();
  line << "tick_instructions: " << run.tick_max << "  (mean "
       << static_cast<uint32_t>((run.tick_sum + steady / 2) / steady) << ", min " << run.tick_min
       << ", ticks 1.." << static_cast<uint32_t>(kTicks - 1) << "; the max at tick "
       << run.tick_max_at << "; first tick " << run.tick_first << ")";
  board.print(line.c_str());
  line.clear();
  line << "simulation_instructions: " << run.sim_max << "  (mean "
       << static_cast<uint32_t>(run.sim_sum / static_cast<uint64_t>(kTicks)) << ")";
  board.print(line.c_str());
  line.clear();
  line << "late_periods: " << run.late << "  (interval between ticks " << run.interval_min << ".."
       << run.interval_max << " instructions)  stack_used: " << static_cast<uint32_t>(stack_used())
       << " of " << static_cast<uint32_t>(stack_size());
  board.print(line.c_str());
  return true;
}

}  // namespace tjc::target
