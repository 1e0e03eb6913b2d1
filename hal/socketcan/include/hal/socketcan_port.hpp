// The SocketCAN driver: a CanPort (hal/can_port.hpp) on a Linux CAN network interface through a
// raw CAN socket (AF_CAN, SOCK_RAW, CAN_RAW). Host only; the real kernel API, no emulation.
//
// Additions to the CanPort contract:
// - Opening is an error value with a message (SocketCanOpenResult): no CAN support in the kernel
//   (EAFNOSUPPORT), an interface that does not exist, is not a CAN interface, or is down.
// - The socket is non-blocking; fd() is the descriptor to poll()/epoll for POLLIN (a frame or an
//   error frame is waiting). A full transmit queue (EAGAIN/ENOBUFS) is CanStatus::would_block.
// - CAN FD: fd_enabled() when the options ask for it and the interface's MTU is CANFD_MTU (72);
//   the socket then receives classic and FD frames (CAN_RAW_FD_FRAMES).
// - Error frames (CAN_RAW_ERR_FILTER) become CanEvents: controller state changes (warning,
//   passive, bus-off, back to active, restarted), protocol errors, lost arbitration, controller
//   receive overflow; a socket receive-queue overflow (SO_RXQ_OVFL) is an rx_overflow event.
//   state() and error_counters() are what the error frames last reported (the counters arrive
//   with CAN_ERR_CNT); CanInterface (socketcan_interface.hpp) reads them from the controller.
// - Timestamps: the kernel's receive timestamp (SO_TIMESTAMPING, software, CLOCK_REALTIME), in
//   microseconds since the Unix epoch; a hardware timestamp where the controller gives one.
// - recover(): restarts a bus-off controller through libsocketcan (can_do_restart, needs
//   CAP_NET_ADMIN; false otherwise, last_error() says why).
// - last_error() says why the latest io_error, not_open or false happened.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "hal/can_port.hpp"

struct can_frame;
struct canfd_frame;
struct can_filter;

namespace tjc::hal {

struct SocketCanOptions {
  bool fd = true;                // use CAN FD when the interface supports it (MTU 72)
  bool receive_own = false;      // CAN_RAW_RECV_OWN_MSGS: also receive this socket's own frames
  bool loopback = true;          // CAN_RAW_LOOPBACK: other sockets on this host see our frames
  bool error_frames = true;      // subscribe to all error classes (CAN_ERR_MASK)
  bool timestamps = true;        // kernel receive timestamps (else timestamp_us = 0)
  bool allow_down = false;       // open an interface that is down (sends fail until it is up)
  int receive_buffer_bytes = 0;  // SO_RCVBUF, 0: the kernel default
  int send_buffer_bytes = 0;     // SO_SNDBUF, 0: the kernel default
};

// Interface facts (ioctl on an ordinary socket: works without CAN support in the kernel).
struct InterfaceInfo {
  unsigned index = 0;
  bool up = false;   // IFF_UP
  bool can = false;  // link type ARPHRD_CAN
  int mtu = 0;       // 16 classic, 72 CAN FD
  unsigned short link_type = 0;
};

// Errors as values: info set, or error says why (no such interface, name too long, ...).
struct InterfaceQuery {
  std::optional<InterfaceInfo> info;
  std::string error;
  explicit operator bool() const { return info.has_value(); }
};

// Looks up a network interface by name.
InterfaceQuery query_interface(std::string_view name);

// The message for a failing socket(AF_CAN, ...) call with this errno (EAFNOSUPPORT: the kernel
// has no CAN support; EPROTONOSUPPORT: no can-raw module; ...).
std::string can_socket_error(int error_number);

// Checks that `name` names an existing CAN interface (and, unless allow_down, one that is up);
// the empty string when it does, else the message to show.
std::string check_can_interface(std::string_view name, bool allow_down);

// ---- Frame and filter conversion (pure functions, tested on the host) ---------------------------

// CanFrame -> struct can_frame (classic) / struct canfd_frame (FD). The frame must have passed
// validate_frame(). Returns the number of bytes to write (CAN_MTU or CANFD_MTU).
std::size_t to_socketcan(const CanFrame& in, struct canfd_frame& out);
// struct can_frame / canfd_frame of `bytes` (CAN_MTU or CANFD_MTU) -> CanFrame; false when
// `bytes` is neither, the frame is an error frame, or its length is out of range.
bool from_socketcan(const struct canfd_frame& in, std::size_t bytes, CanFrame& out);
// CanFilter -> struct can_filter (CAN_EFF_FLAG in id and mask, RTR not compared). Returns false
// for an invalid filter (valid_filter()).
bool to_socketcan(const CanFilter& in, struct can_filter& out);

// An error frame's can_id and data -> the events it carries (at most kMaxEventsPerErrorFrame),
// updating `state` and `counters` as the frame reports them. Returns the number written.
inline constexpr std::size_t kMaxEventsPerErrorFrame = 4;
std::size_t decode_error_frame(const struct can_frame& frame, uint64_t timestamp_us,
                               CanBusState& state, CanErrorCounters& counters,
                               std::span<CanEvent, kMaxEventsPerErrorFrame> events);

// ---- The port
// ------------------------------------------------------------------------------------

class SocketCanPort;

struct SocketCanOpenResult;

class SocketCanPort {
 public:
  // Opens a raw CAN socket bound to `interface_name`.
  static SocketCanOpenResult open(std::string_view interface_name,
                                  const SocketCanOptions& options = {});

  SocketCanPort(const SocketCanPort&) = delete;
  SocketCanPort& operator=(const SocketCanPort&) = delete;
  SocketCanPort(SocketCanPort&& other) noexcept;
  SocketCanPort& operator=(SocketCanPort&& other) noexcept;
  ~SocketCanPort();

  // CanPort.
  CanStatus send(const CanFrame& frame);
  CanStatus receive(CanFrame& frame);
  bool set_filters(std::span<const CanFilter> filters);
  CanBusState state() const { return state_; }
  CanErrorCounters error_counters() const { return counters_; }
  bool poll_event(CanEvent& event);
  CanPortStats stats() const { return stats_; }
  bool fd_enabled() const { return fd_; }
  // RecoverableCanPort.
  bool recover();

  // Closes the socket; later calls return not_open.
  void close();
  bool is_open() const { return fd_handle_ >= 0; }
  int fd() const { return fd_handle_; }
  const std::string& interface_name() const { return name_; }
  const std::string& last_error() const { return last_error_; }

 private:
  SocketCanPort(int fd, std::string name, bool fd_frames);
  // Reads one message from the socket: a data frame into `frame` (returns ok), an error frame
  // into the event queue (returns would_block after queueing, the caller loops), or nothing.
  enum class ReadResult : uint8_t { frame, event, empty, error };
  ReadResult read_one(CanFrame& frame);
  void push_event(const CanEvent& event);
  CanStatus fail(CanStatus status, std::string message);

  static constexpr std::size_t kEventCapacity = 64;
  int fd_handle_ = -1;
  std::string name_;
  bool fd_ = false;
  CanBusState state_ = CanBusState::error_active;
  CanErrorCounters counters_{};
  CanPortStats stats_{};
  uint32_t kernel_drops_ = 0;  // SO_RXQ_OVFL counter last seen
  CanEvent events_[kEventCapacity]{};
  std::size_t event_head_ = 0, event_count_ = 0;
  CanFrame pending_{};  // a frame poll_event() read ahead of receive()
  bool has_pending_ = false;
  std::string last_error_;
};

// Errors as values: port set, or error says what to do.
struct SocketCanOpenResult {
  std::optional<SocketCanPort> port;
  std::string error;
  explicit operator bool() const { return port.has_value(); }
};

static_assert(CanPort<SocketCanPort>);
static_assert(RecoverableCanPort<SocketCanPort>);

}  // namespace tjc::hal
