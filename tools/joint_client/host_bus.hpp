// What the host library talks through: a CAN port with a clock and a way to wait. Implemented
// over SocketCAN (the wall clock, poll) and over the in-process SIL bus (a virtual clock that the
// wait moves forward, so the simulated joints run while the host waits).
#pragma once

#include <cstdint>
#include <string>

#include "hal/can_port.hpp"

namespace tjc::client {

class HostBus {
 public:
  virtual ~HostBus() = default;
  // False if the frame could not be queued (the reason in last_error()).
  virtual bool send(const hal::CanFrame& frame) = 0;
  // Non-blocking; false when nothing is waiting. frame.timestamp_us is on now_us()'s clock.
  virtual bool receive(hal::CanFrame& frame) = 0;
  virtual uint64_t now_us() = 0;
  // Returns when a frame may be waiting or at `deadline_us`, whichever comes first.
  virtual void wait_until(uint64_t deadline_us) = 0;
  virtual bool fd() const = 0;
  virtual std::string last_error() const { return {}; }
};

}  // namespace tjc::client
