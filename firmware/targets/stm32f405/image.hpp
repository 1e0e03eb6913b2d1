// The real image's shared objects (defined in image.cpp): the HAL bundle, the Joint, the tick
// handler and its instrumentation.
#pragma once

#include <cstdint>

#include "app/joint.hpp"
#include "board.hpp"

namespace tjc::board {

using JointT = app::Joint<JointHal, float>;

extern volatile uint32_t g_ticks;
// Tick counter counts (board.hpp TickCounter: instructions in QEMU) of Joint::tick() after the
// first, the longest of each kind of tick: control ticks (state, mode and faults as they were: the
// streamed setpoints, the quick stop's ramp ending in the hold), the ticks that latch a fault (its
// reaction included), and those in which a command changed the state or the mode (enable, disable,
// quick stop, mode select, clear faults). `max`: from the start to the actuation and the snapshot
// (Joint::tick's on_actuated); `after_max`: the rest, the commands applied at the end of the tick
// and the sequence count's release. `friction_ff`: every tick that started with the friction
// feed-forward on (issue 18's parameter 60), whatever its kind, apart from the others;
// `reference_ff` likewise with the 2-DOF reference feed-forward on (parameter 74).
struct TickCosts {
  struct Kind {
    uint32_t max = 0;
    uint32_t after_max = 0;
    uint32_t ticks = 0;
  };
  Kind control, fault, command, friction_ff, reference_ff;
  uint32_t last = 0, last_after = 0;  // the last tick's
};
extern TickCosts g_tick_costs;
extern TickCounter g_counter;
extern JointHal g_hal;
extern JointT g_joint;

// The control interrupt's work: Joint::tick(), timed with TIM2.
void on_tick(void*);

}  // namespace tjc::board

// What the tick calls out of line when the state changes (a command, a fault, the drive coming
// on) is instantiated in image.cpp, compiled for speed. Without these declarations the first unit
// that uses one (the board main, compiled for size, through configure()) would instantiate it,
// and the linker keeps the first copy of a template instance it sees. `kind` is `extern` or
// nothing: a keyword cannot be put in parentheses.
// NOLINTBEGIN(bugprone-macro-parentheses)
#define TJC_TICK_PATH_INSTANCES(kind)                                                 \
  kind template void tjc::board::JointT::enter_state(tjc::app::DriveState) noexcept;  \
  kind template void tjc::board::JointT::change_mode(tjc::app::ControlMode) noexcept; \
  kind template void tjc::board::JointT::end_ramp(float) noexcept;                    \
  kind template void tjc::board::JointT::apply_waiting_commands() noexcept;           \
  kind template void tjc::board::JointT::raise_fault(uint16_t) noexcept;              \
  kind template void tjc::board::JointT::raise_fault(uint16_t, float) noexcept;
// NOLINTEND(bugprone-macro-parentheses)
TJC_TICK_PATH_INSTANCES(extern)
