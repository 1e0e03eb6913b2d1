// The QEMU self-test's hooks: the fixed points at which the board main (main_joint.cpp) hands over
// to the self-test (selftest.cpp). Only the QEMU image (board_variant.hpp) links selftest.cpp;
// in the real image every hook is an empty inline function and the self-test is absent.
#pragma once

#include <cstdint>

#include "board_variant.hpp"
#include "hal/control_timer.hpp"
#include "text.hpp"

namespace tjc::board::selftest {

// What the self-test reaches of the board main.
struct Board {
  target::Text& text;
  void (*say)(target::Text&);               // writes the line to the console and clears it
  void (*store_parameters)(target::Text&);  // one store now, the board's rules, reported
  const bool& can_ok;                       // on the bus: the endpoint takes the joint's answers
  uint32_t faults_recorded;                 // the fault record's count at this boot (0: none)
  // update_command enter_bootloader's restart as the board does it (no return): the request
  // word, the reset, the bootloader staying (QEMU has no CAN to carry the command itself).
  void (*restart_into_bootloader)(target::Text&);
};

// Defined in selftest.cpp; called only when kQemu (the real image has no definitions).
namespace qemu {
void before_tick(const Board& board);
void after_tick(const Board& board, uint32_t ticks);
// The QEMU image's 1 kHz tick from SysTick: QEMU's TIM model cannot make a periodic interrupt
// (systick_timer.hpp). main_joint.cpp's start_control_tick calls it in place of TIM3.
bool start_control_tick(hal::TickHandler tick);
}  // namespace qemu

// The boot done, the endpoint up, before the control tick starts.
inline void before_tick(const Board& board) {
  if constexpr (kQemu) qemu::before_tick(board);
}

// Each main-loop pass in which a tick ran (`ticks` of them so far), after the board's own work.
inline void after_tick(const Board& board, uint32_t ticks) {
  if constexpr (kQemu) qemu::after_tick(board, ticks);
}

}  // namespace tjc::board::selftest
