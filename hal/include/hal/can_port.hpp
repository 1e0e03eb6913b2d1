// The CAN port: what the joint application and the host tools need from a CAN controller, as a
// C++20 concept. One frame type carries classic CAN (0..8 data bytes) and CAN FD (0..64 bytes in
// the DLC steps) frames. Implemented by the bxCAN driver on the MCU, the SocketCAN driver on Linux
// and the in-process virtual bus in tests (hal/virtual_can); the application is a template over
// the port, so on the MCU every call is direct.
//
// Common contract of every CanPort (each driver documents its own additions):
// - Nothing blocks, allocates or throws: a full queue is CanStatus::would_block, an empty one too.
// - A port is driven from one context per direction: send() from one, receive() and poll_event()
//   from one (they may be different, e.g. the main loop sends and the receive interrupt
//   receives). Two contexts sending at once is not required to be safe.
// - Frames from one port reach the bus in the order send() accepted them.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <span>

namespace tjc::hal {

// ---- Identifiers and lengths -------------------------------------------------------------------

inline constexpr uint32_t kCanStdIdMax = 0x7FF;        // 11-bit identifier
inline constexpr uint32_t kCanExtIdMax = 0x1FFF'FFFF;  // 29-bit identifier
inline constexpr uint8_t kCanClassicMaxLength = 8;
inline constexpr uint8_t kCanFdMaxLength = 64;

namespace detail {
// CAN FD: DLC code -> data byte count (ISO 11898-1:2015 table 5).
inline constexpr std::array<uint8_t, 16> kCanFdDlcLength{0, 1,  2,  3,  4,  5,  6,  7,
                                                         8, 12, 16, 20, 24, 32, 48, 64};
}  // namespace detail

// DLC code -> data byte count. The DLC field is 4 bits wide: only the low 4 bits of `dlc` count.
// Classic CAN: 0..8 are the byte count and 9..15 also mean 8 bytes. CAN FD: 9..15 mean 12, 16, 20,
// 24, 32, 48, 64 bytes.
constexpr uint8_t dlc_to_length(uint8_t dlc, bool fd) {
  const uint8_t code = static_cast<uint8_t>(dlc & 0x0Fu);
  if (!fd) return code > kCanClassicMaxLength ? kCanClassicMaxLength : code;
  return detail::kCanFdDlcLength[code];
}

// Byte count -> the smallest DLC code whose (FD) length holds it: exact for 0..8 and the FD steps,
// rounded up in between (10 bytes -> DLC 9 = 12 bytes), 15 above 64 (check the length first).
// For classic frames (0..8 bytes) the DLC is the byte count.
constexpr uint8_t length_to_dlc(uint8_t length) {
  for (uint8_t code = 0; code < 16; ++code) {
    if (detail::kCanFdDlcLength[code] >= length) return code;
  }
  return 15;
}

// True when an FD frame can carry exactly `length` bytes: 0..8, 12, 16, 20, 24, 32, 48, 64.
constexpr bool valid_fd_length(uint8_t length) {
  return length <= kCanFdMaxLength && dlc_to_length(length_to_dlc(length), true) == length;
}

// The smallest valid FD length >= `length` (the size the payload is padded to); 64 for anything
// above 64, which no frame can carry: check the length first.
constexpr uint8_t round_up_fd_length(uint8_t length) {
  return dlc_to_length(length_to_dlc(length), true);
}

// ---- Frames ------------------------------------------------------------------------------------

struct CanFrame {
  uint32_t id = 0;        // 11-bit (standard) or 29-bit (extended) identifier, no flag bits
  bool extended = false;  // 29-bit identifier (IDE)
  bool fd = false;        // CAN FD frame (FDF); data up to 64 bytes in the DLC steps
  bool brs = false;       // FD only: bit-rate switch, the data phase runs at the data bitrate
  bool esi = false;  // FD only, receive side: the transmitter was error passive (ignored on send)
  bool remote = false;  // classic only: remote request; `length` is the requested length, no data
  uint8_t length = 0;   // data bytes: 0..8 classic, valid_fd_length() for FD
  std::array<uint8_t, kCanFdMaxLength> data{};  // bytes past `length` are not sent
  // Receive time in microseconds of the port's time base (the MCU clock on the board, the socket's
  // timestamp with SocketCAN, the bus's virtual clock in tests). Ignored on send.
  uint64_t timestamp_us = 0;

  // The bytes the frame carries (empty for a remote frame).
  constexpr std::span<const uint8_t> payload() const {
    std::size_t n = length <= kCanFdMaxLength ? length : kCanFdMaxLength;
    if (remote) n = 0;
    return {data.data(), n};
  }
};

enum class CanStatus : uint8_t {
  ok,
  would_block,    // send: transmit queue full; receive: nothing received. Retry later.
  bus_off,        // send: the controller is bus-off; nothing is sent until it recovers
  invalid_frame,  // send: the frame breaks a rule of validate_frame() for this port
  not_open,       // the port is closed (or was never opened)
  io_error,       // the driver failed (e.g. a socket error); the driver's log says why
};

constexpr const char* to_string(CanStatus s) {
  switch (s) {
    case CanStatus::ok:
      return "ok";
    case CanStatus::would_block:
      return "would_block";
    case CanStatus::bus_off:
      return "bus_off";
    case CanStatus::invalid_frame:
      return "invalid_frame";
    case CanStatus::not_open:
      return "not_open";
    case CanStatus::io_error:
      return "io_error";
  }
  return "unknown";
}

// Whether a port sends `frame`. CanStatus::invalid_frame when the identifier does not fit its
// width; a classic frame has more than 8 bytes or sets brs; an FD frame goes to a port without FD
// (`port_fd` false), has a length that is not an FD step, or is a remote frame (FD has none).
constexpr CanStatus validate_frame(const CanFrame& frame, bool port_fd) {
  if (frame.id > (frame.extended ? kCanExtIdMax : kCanStdIdMax)) return CanStatus::invalid_frame;
  if (frame.fd) {
    if (!port_fd || frame.remote || !valid_fd_length(frame.length)) {
      return CanStatus::invalid_frame;
    }
  } else if (frame.brs || frame.length > kCanClassicMaxLength) {
    return CanStatus::invalid_frame;
  }
  return CanStatus::ok;
}

// ---- Filters -----------------------------------------------------------------------------------

// Accepts a frame when frame.extended == extended and (frame.id & mask) == (id & mask): mask bit
// set = that identifier bit must match. {id, kCanStdIdMax, false} accepts one standard identifier,
// {0, 0, false} every standard one. Remote and data frames are treated alike. Maps directly onto
// SocketCAN's can_filter (with CAN_EFF_FLAG in id and mask) and bxCAN's 32-bit mask mode.
struct CanFilter {
  uint32_t id = 0;
  uint32_t mask = 0;
  bool extended = false;
};

// A filter is valid when its identifier fits its width (mask bits above the width are ignored).
constexpr bool valid_filter(const CanFilter& f) {
  return f.id <= (f.extended ? kCanExtIdMax : kCanStdIdMax);
}

constexpr bool filter_accepts(const CanFilter& f, const CanFrame& frame) {
  return frame.extended == f.extended && ((frame.id ^ f.id) & f.mask) == 0;
}

// A port's filter list: a frame passes when any filter accepts it; an empty list accepts all.
constexpr bool filters_accept(std::span<const CanFilter> filters, const CanFrame& frame) {
  if (filters.empty()) return true;
  for (const CanFilter& f : filters) {
    if (filter_accepts(f, frame)) return true;
  }
  return false;
}

// ---- Errors and state --------------------------------------------------------------------------

// ISO 11898-1 fault confinement, plus the warning level every controller reports.
enum class CanBusState : uint8_t {
  error_active,   // normal
  error_warning,  // a counter reached 96: still active, but the bus or this node is unwell
  error_passive,  // a counter above 127: still sends and receives, signals errors recessively
  bus_off,        // transmit counter above 255: off the bus, sends nothing until it recovers
};

constexpr const char* to_string(CanBusState s) {
  switch (s) {
    case CanBusState::error_active:
      return "error_active";
    case CanBusState::error_warning:
      return "error_warning";
    case CanBusState::error_passive:
      return "error_passive";
    case CanBusState::bus_off:
      return "bus_off";
  }
  return "unknown";
}

// Transmit and receive error counters (TEC, REC).
struct CanErrorCounters {
  uint16_t tx = 0;
  uint16_t rx = 0;
};

// The state the counters imply. Controllers that report bus-off by a flag rather than by a counter
// above 255 (bxCAN's TEC is 8 bits) use the flag.
constexpr CanBusState state_from_counters(CanErrorCounters c) {
  if (c.tx > 255) return CanBusState::bus_off;
  if (c.tx > 127 || c.rx > 127) return CanBusState::error_passive;
  if (c.tx >= 96 || c.rx >= 96) return CanBusState::error_warning;
  return CanBusState::error_active;
}

enum class CanEventKind : uint8_t {
  state_changed,     // `state` and `counters` are the new ones
  bus_error,         // an error frame seen or sent by this node: `error` says which rule broke
  arbitration_lost,  // a frame of ours lost arbitration; it stays queued and is retried
  rx_overflow,       // `count` received frames were lost because the receive queue was full
};

// The protocol rule behind a bus error (SocketCAN CAN_ERR_PROT_* / bxCAN LEC).
enum class CanErrorType : uint8_t { none, bit, stuff, form, ack, crc, other };

struct CanEvent {
  CanEventKind kind = CanEventKind::bus_error;
  CanErrorType error = CanErrorType::none;        // bus_error only
  CanBusState state = CanBusState::error_active;  // the port's state after the event
  CanErrorCounters counters{};                    // the port's counters after the event
  uint32_t count = 1;                             // rx_overflow: frames lost; otherwise 1
  uint64_t timestamp_us = 0;                      // same time base as CanFrame::timestamp_us
};

// Counters since the port was opened; they only grow.
struct CanPortStats {
  uint64_t tx_frames = 0;   // frames send() accepted (CanStatus::ok)
  uint64_t rx_frames = 0;   // frames that passed the filters and were queued for receive()
  uint64_t tx_dropped = 0;  // accepted frames the port discarded unsent (e.g. flushed at bus-off);
                            // a would_block refusal is not counted: the caller keeps the frame
  uint64_t rx_dropped = 0;  // frames that passed the filters but found the receive queue full
  uint64_t errors = 0;      // bus errors seen by the port (each also a bus_error event)
};

// ---- The port ----------------------------------------------------------------------------------

// send(frame): queue one frame for transmission, non-blocking. ok: accepted (it will go on the bus
//   unless the port goes bus-off first, which counts it in tx_dropped); would_block: transmit
//   queue full, nothing changed, the caller retries or drops (and counts) it; bus_off: the
//   controller is off the bus; invalid_frame: validate_frame(frame, fd_enabled()) failed, e.g. 9+
//   bytes on a classic port or an FD frame on a port without FD; not_open.
// receive(frame): take the oldest received frame (data, flags, timestamp). ok, would_block when
//   none is waiting, or not_open. Frames received before a bus-off stay receivable.
// set_filters(filters): replace the receive filter list (see CanFilter; empty = accept all, the
//   state after opening). false if the list cannot be installed (an invalid filter, more filters
//   than the hardware holds): the previous list stays in force. Frames already queued stay.
// state(), error_counters(): the controller's fault-confinement state and counters, now.
// poll_event(event): take the oldest pending event (errors, state changes, lost arbitration,
//   receive overflow); false when there is none.
// stats(): the port's counters (CanPortStats).
// fd_enabled(): whether the port sends and receives CAN FD frames.
template <class T>
concept CanPort = requires(T& p, const T& cp, const CanFrame& tx, CanFrame& rx,
                           std::span<const CanFilter> filters, CanEvent& event) {
  { p.send(tx) } -> std::same_as<CanStatus>;
  { p.receive(rx) } -> std::same_as<CanStatus>;
  { p.set_filters(filters) } -> std::same_as<bool>;
  { cp.state() } -> std::same_as<CanBusState>;
  { cp.error_counters() } -> std::same_as<CanErrorCounters>;
  { p.poll_event(event) } -> std::same_as<bool>;
  { cp.stats() } -> std::same_as<CanPortStats>;
  { cp.fd_enabled() } -> std::same_as<bool>;
};

// A port whose owner restarts it after bus-off (rather than the controller doing so on its own).
// recover(): leave bus-off with counters reset; true when the port is (or is becoming) error
// active, false when it cannot restart it (closed, or e.g. lacking permission with SocketCAN).
// A port that is not bus-off is left alone and returns true.
template <class T>
concept RecoverableCanPort = CanPort<T> && requires(T& p) {
  { p.recover() } -> std::same_as<bool>;
};

// The helpers are constexpr: a few checks here, the full tables in tests/hal.
static_assert(dlc_to_length(15, true) == 64 && dlc_to_length(15, false) == 8);
static_assert(length_to_dlc(13) == 10 && round_up_fd_length(13) == 16);
static_assert(valid_fd_length(48) && !valid_fd_length(9));

}  // namespace tjc::hal
