// Interface control through libsocketcan (hal/socketcan_interface.hpp).
#include "hal/socketcan_interface.hpp"

#include <errno.h>
#include <libsocketcan.h>
#include <linux/can/netlink.h>

#include <cstring>

#include "hal/socketcan_port.hpp"

namespace tjc::hal {

const char* to_string(CanControllerState s) {
  switch (s) {
    case CanControllerState::error_active:
      return "error_active";
    case CanControllerState::error_warning:
      return "error_warning";
    case CanControllerState::error_passive:
      return "error_passive";
    case CanControllerState::bus_off:
      return "bus_off";
    case CanControllerState::stopped:
      return "stopped";
    case CanControllerState::sleeping:
      return "sleeping";
    case CanControllerState::unknown:
      return "unknown";
  }
  return "unknown";
}

CanControlError CanInterface::check() const {
  const std::string error = check_can_interface(name_, /*allow_down=*/true);
  if (!error.empty()) return {error, ENODEV};
  return {};
}

CanControlError CanInterface::fail(const char* what, int error_number) const {
  // The interface may have vanished or never been CAN: say that rather than a netlink errno.
  if (CanControlError e = check()) return e;
  std::string why;
  switch (error_number) {
    case EPERM:
    case EACCES:
      why = "permission denied: needs CAP_NET_ADMIN (run as root)";
      break;
    case EBUSY:
      why =
          "the interface is up: bit timing and restart-ms can only change while it is down "
          "(stop it first)";
      break;
    case EOPNOTSUPP:
      why = "not supported by this device (virtual CAN such as vcan has no bit timing)";
      break;
    case EINVAL:
    case ERANGE:
      why = "the controller cannot do this value (invalid argument)";
      break;
    case EDOM:
      why = "the controller's clock cannot produce this bit rate / sample point";
      break;
    case 0:
      why = "libsocketcan reported a failure without a reason (not supported by this device?)";
      break;
    default:
      why = std::strerror(error_number);
  }
  return {name_ + ": " + what + " failed: " + why, error_number};
}

// libsocketcan returns -1 and (mostly) leaves the netlink error in errno.
#define TJC_CALL(what, expr)                   \
  do {                                         \
    errno = 0;                                 \
    if ((expr) != 0) return fail(what, errno); \
  } while (0)

CanControlError CanInterface::set_bitrate(uint32_t bitrate) const {
  return set_bitrate(bitrate, 0);
}

CanControlError CanInterface::set_bitrate(uint32_t bitrate, uint32_t sample_point_permille) const {
  if (CanControlError e = check()) return e;
  if (bitrate == 0 || bitrate > 8'000'000) {
    return {name_ + ": bit rate " + std::to_string(bitrate) + " bit/s is out of range (1..8000000)",
            EINVAL};
  }
  if (sample_point_permille >= 1000) {
    return {name_ + ": sample point must be below 1.0 (e.g. 0.875)", EINVAL};
  }
  if (sample_point_permille == 0) {
    TJC_CALL("setting the bit rate", can_set_bitrate(name_.c_str(), bitrate));
  } else {
    TJC_CALL("setting the bit rate and sample point",
             can_set_bitrate_samplepoint(name_.c_str(), bitrate, sample_point_permille));
  }
  return {};
}

CanControlResult<CanBitTiming> CanInterface::bit_timing() const {
  CanControlResult<CanBitTiming> r;
  if ((r.error = check())) return r;
  can_bittiming bt{};
  errno = 0;
  if (can_get_bittiming(name_.c_str(), &bt) != 0) {
    r.error = fail("reading the bit timing", errno);
    return r;
  }
  if (bt.bitrate == 0) {
    r.error = {name_ + ": no bit timing (a virtual interface, or not configured yet)", EOPNOTSUPP};
    return r;
  }
  r.value = CanBitTiming{bt.bitrate,    bt.sample_point, bt.tq,  bt.prop_seg,
                         bt.phase_seg1, bt.phase_seg2,   bt.sjw, bt.brp};
  return r;
}

CanControlError CanInterface::set_restart_ms(uint32_t restart_ms) const {
  if (CanControlError e = check()) return e;
  TJC_CALL("setting restart-ms", can_set_restart_ms(name_.c_str(), restart_ms));
  return {};
}

CanControlResult<uint32_t> CanInterface::restart_ms() const {
  CanControlResult<uint32_t> r;
  if ((r.error = check())) return r;
  __u32 ms = 0;
  errno = 0;
  if (can_get_restart_ms(name_.c_str(), &ms) != 0) {
    r.error = fail("reading restart-ms", errno);
    return r;
  }
  r.value = ms;
  return r;
}

CanControlError CanInterface::start() const {
  if (CanControlError e = check()) return e;
  TJC_CALL("starting (up)", can_do_start(name_.c_str()));
  return {};
}

CanControlError CanInterface::stop() const {
  if (CanControlError e = check()) return e;
  TJC_CALL("stopping (down)", can_do_stop(name_.c_str()));
  return {};
}

CanControlError CanInterface::restart() const {
  if (CanControlError e = check()) return e;
  TJC_CALL("restarting", can_do_restart(name_.c_str()));
  return {};
}

CanControlResult<CanControllerState> CanInterface::state() const {
  CanControlResult<CanControllerState> r;
  if ((r.error = check())) return r;
  int state = -1;
  errno = 0;
  if (can_get_state(name_.c_str(), &state) != 0) {
    r.error = fail("reading the controller state", errno);
    return r;
  }
  switch (state) {
    case CAN_STATE_ERROR_ACTIVE:
      r.value = CanControllerState::error_active;
      break;
    case CAN_STATE_ERROR_WARNING:
      r.value = CanControllerState::error_warning;
      break;
    case CAN_STATE_ERROR_PASSIVE:
      r.value = CanControllerState::error_passive;
      break;
    case CAN_STATE_BUS_OFF:
      r.value = CanControllerState::bus_off;
      break;
    case CAN_STATE_STOPPED:
      r.value = CanControllerState::stopped;
      break;
    case CAN_STATE_SLEEPING:
      r.value = CanControllerState::sleeping;
      break;
    default:
      r.value = CanControllerState::unknown;
  }
  return r;
}

CanControlResult<CanErrorCounters> CanInterface::error_counters() const {
  CanControlResult<CanErrorCounters> r;
  if ((r.error = check())) return r;
  can_berr_counter bc{};
  errno = 0;
  if (can_get_berr_counter(name_.c_str(), &bc) != 0) {
    r.error = fail("reading the error counters", errno);
    return r;
  }
  r.value = CanErrorCounters{bc.txerr, bc.rxerr};
  return r;
}

CanControlResult<bool> CanInterface::is_up() const {
  CanControlResult<bool> r;
  const InterfaceQuery q = query_interface(name_);
  if (!q) {
    r.error = {q.error, ENODEV};
    return r;
  }
  r.value = q.info->up;
  return r;
}

}  // namespace tjc::hal
