// The real image's shared objects (defined in image.cpp): the HAL bundle, the Joint, the tick
// handler and its instrumentation.
#pragma once

#include <cstdint>

#include "app/joint.hpp"
#include "board.hpp"

namespace tjc::board {

using JointT = app::Joint<JointHal, float>;

extern volatile uint32_t g_ticks;
// TIM2 counts of Joint::tick() after the first: the longest of the ticks that stay in their
// state, the last one, and the longest of those that change the state (a fault raised, enable).
extern uint32_t g_tick_max;
extern uint32_t g_tick_last;
extern uint32_t g_transition_tick_max;
extern uint32_t g_transition_ticks;
extern f4::FreeRunningCounter<Tim> g_counter;
extern JointHal g_hal;
extern JointT g_joint;

// The control interrupt's work: Joint::tick(), timed with TIM2.
void on_tick(void*);

}  // namespace tjc::board
