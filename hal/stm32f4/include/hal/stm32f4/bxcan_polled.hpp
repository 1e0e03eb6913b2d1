// bxCAN without interrupts (the bootloader's loop): a hal::CanPort over a BxCan driver whose
// receive() first moves what FIFO 0 holds into the driver's ring, the RX interrupt's work done
// in the loop. So the 3-message hardware FIFO is emptied before every frame the caller handles,
// not once per pass of a loop that may handle several frames, each stalling the CPU for its
// flash programs (docs/FIRMWARE.md, "CAN flow on bxCAN"). FOVR is counted by the driver
// (stats().rx_dropped, an rx_overflow event) as with the interrupt.
#pragma once

#include <cstdint>
#include <span>

#include "hal/can_port.hpp"

namespace tjc::hal::stm32f4 {

template <class Driver>
class PolledBxCan {
 public:
  explicit PolledBxCan(Driver& driver) noexcept : d_(driver) {}

  // The receive timestamp of what the next receive() drains.
  void set_time(uint64_t now_us) noexcept { now_us_ = now_us; }

  CanStatus send(const CanFrame& f) noexcept { return d_.send(f); }
  CanStatus receive(CanFrame& f) noexcept {
    d_.on_rx_interrupt(now_us_);
    return d_.receive(f);
  }
  bool set_filters(std::span<const CanFilter> filters) noexcept { return d_.set_filters(filters); }
  CanBusState state() const noexcept { return d_.state(); }
  CanErrorCounters error_counters() const noexcept { return d_.error_counters(); }
  bool poll_event(CanEvent& e) noexcept { return d_.poll_event(e); }
  CanPortStats stats() const noexcept { return d_.stats(); }
  bool fd_enabled() const noexcept { return false; }

 private:
  Driver& d_;
  uint64_t now_us_ = 0;
};

}  // namespace tjc::hal::stm32f4
