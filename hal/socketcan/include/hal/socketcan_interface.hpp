// Interface control for SocketCAN through libsocketcan (netlink): bit rate and sample point,
// restart-ms, start/stop (up/down), restart after bus-off, controller state and error counters.
// Setting anything needs CAP_NET_ADMIN; the bit timing and restart-ms can only change while the
// interface is down (the kernel answers EBUSY otherwise). Virtual interfaces (vcan) have no bit
// timing: those calls fail with "not supported". Every call returns an error value with a message
// (interface missing, not CAN, no permission, not supported by the device, ...).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "hal/can_port.hpp"

namespace tjc::hal {

// The controller's state as the kernel reports it (enum can_state in linux/can/netlink.h).
enum class CanControllerState : uint8_t {
  error_active,
  error_warning,
  error_passive,
  bus_off,
  stopped,  // interface down
  sleeping,
  unknown,  // no state (e.g. vcan) or a value this build does not know
};

const char* to_string(CanControllerState s);

struct CanBitTiming {
  uint32_t bitrate = 0;                // bit/s
  uint32_t sample_point_permille = 0;  // 875 = 87.5 %
  uint32_t tq_ns = 0, prop_seg = 0, phase_seg1 = 0, phase_seg2 = 0, sjw = 0, brp = 0;
};

// Error as a value: empty = success.
struct CanControlError {
  std::string message;
  int error_number = 0;
  explicit operator bool() const { return !message.empty(); }
};

template <class T>
struct CanControlResult {
  std::optional<T> value;
  CanControlError error;
  explicit operator bool() const { return value.has_value(); }
};

class CanInterface {
 public:
  explicit CanInterface(std::string_view name) : name_(name) {}
  const std::string& name() const { return name_; }

  // Checks that the interface exists and is CAN (empty message when it is).
  CanControlError check() const;

  CanControlError set_bitrate(uint32_t bitrate) const;
  // sample_point_permille: 1..999 (875 = 87.5 %); 0 lets the kernel choose (CiA defaults).
  CanControlError set_bitrate(uint32_t bitrate, uint32_t sample_point_permille) const;
  CanControlResult<CanBitTiming> bit_timing() const;
  CanControlError set_restart_ms(uint32_t restart_ms) const;  // 0: no automatic restart
  CanControlResult<uint32_t> restart_ms() const;
  CanControlError start() const;    // up
  CanControlError stop() const;     // down
  CanControlError restart() const;  // after bus-off (only when restart-ms is 0 and it is bus-off)
  CanControlResult<CanControllerState> state() const;
  CanControlResult<CanErrorCounters> error_counters() const;  // can_get_berr_counter
  CanControlResult<bool> is_up() const;

 private:
  CanControlError fail(const char* what, int error_number) const;
  std::string name_;
};

}  // namespace tjc::hal
