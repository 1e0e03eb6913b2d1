// The control interrupt for the SIL: the firmware registers its tick handler exactly as with the
// MCU's timer (hal/control_timer.hpp), and the simulation loop fires it once per simulated
// period. No threads, no wall clock: runs are reproducible and as fast as the host allows.
#pragma once

#include <cstdint>

#include "hal/control_timer.hpp"

namespace tjc::sim {

class DeterministicTimer {
 public:
  bool start(uint32_t period_us, hal::TickHandler handler, void* context) {
    if (period_us == 0 || handler == nullptr) return false;
    period_us_ = period_us;
    handler_ = handler;
    context_ = context;
    return true;
  }
  void stop() { handler_ = nullptr; }

  // One interrupt: calls the handler if the timer runs. Returns whether it fired.
  bool fire() {
    if (handler_ == nullptr) return false;
    handler_(context_);
    ++fired_;
    return true;
  }
  uint64_t fired() const { return fired_; }
  uint32_t period_us() const { return period_us_; }

 private:
  hal::TickHandler handler_ = nullptr;
  void* context_ = nullptr;
  uint32_t period_us_ = 0;
  uint64_t fired_ = 0;
};

static_assert(hal::ControlTimer<DeterministicTimer>);

}  // namespace tjc::sim
