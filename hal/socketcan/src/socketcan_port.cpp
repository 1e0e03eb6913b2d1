// The SocketCAN driver (hal/socketcan_port.hpp): raw CAN socket, conversions, error frames.
#include "hal/socketcan_port.hpp"

#include <errno.h>
#include <libsocketcan.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <utility>
#include <vector>

namespace tjc::hal {

namespace {

std::string errno_text(int error_number) {
  return std::string(std::strerror(error_number)) + " (errno " + std::to_string(error_number) + ")";
}

uint64_t to_us(const timespec& ts) {
  return static_cast<uint64_t>(ts.tv_sec) * 1'000'000u + static_cast<uint64_t>(ts.tv_nsec) / 1000u;
}

bool valid_name(std::string_view name, std::string& error) {
  if (name.empty()) {
    error = "no CAN interface given (e.g. can0 or vcan0)";
    return false;
  }
  if (name.size() >= IFNAMSIZ) {
    error = "interface name '" + std::string(name) + "' is too long (at most " +
            std::to_string(IFNAMSIZ - 1) + " characters)";
    return false;
  }
  if (name.find_first_of("/ \t\n") != std::string_view::npos || name.find('\0') != name.npos) {
    error = "'" + std::string(name) + "' is not a valid interface name";
    return false;
  }
  return true;
}

const char* link_type_name(unsigned short type) {
  switch (type) {
    case ARPHRD_ETHER:
      return "Ethernet";
    case ARPHRD_LOOPBACK:
      return "loopback";
    case ARPHRD_NONE:
      return "no link layer (tun, wireguard, ...)";
    case ARPHRD_SIT:
      return "IPv6-in-IPv4 tunnel";
    default:
      return nullptr;
  }
}

class FdCloser {
 public:
  explicit FdCloser(int fd) : fd_(fd) {}
  ~FdCloser() {
    if (fd_ >= 0) ::close(fd_);
  }
  FdCloser(const FdCloser&) = delete;
  FdCloser& operator=(const FdCloser&) = delete;
  int get() const { return fd_; }
  int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

}  // namespace

// ---- Interface queries
// ---------------------------------------------------------------------------

InterfaceQuery query_interface(std::string_view name) {
  InterfaceQuery q;
  if (!valid_name(name, q.error)) return q;
  // Any socket family answers the netdevice ioctls; AF_UNIX exists even without CAN or IP.
  FdCloser s(::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0));
  if (s.get() < 0) {
    q.error = "cannot create a socket to query interfaces: " + errno_text(errno);
    return q;
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, name.data(), name.size());
  InterfaceInfo info;
  if (::ioctl(s.get(), SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    q.error = e == ENODEV
                  ? "no network interface named '" + std::string(name) +
                        "' ('ip link show' lists them; a virtual bus is created with "
                        "'ip link add dev " +
                        std::string(name) + " type vcan')"
                  : "cannot look up interface '" + std::string(name) + "': " + errno_text(e);
    return q;
  }
  info.index = static_cast<unsigned>(ifr.ifr_ifindex);
  if (::ioctl(s.get(), SIOCGIFFLAGS, &ifr) < 0) {
    q.error = "cannot read the flags of '" + std::string(name) + "': " + errno_text(errno);
    return q;
  }
  info.up = (ifr.ifr_flags & IFF_UP) != 0;
  if (::ioctl(s.get(), SIOCGIFMTU, &ifr) < 0) {
    q.error = "cannot read the MTU of '" + std::string(name) + "': " + errno_text(errno);
    return q;
  }
  info.mtu = ifr.ifr_mtu;
  if (::ioctl(s.get(), SIOCGIFHWADDR, &ifr) < 0) {
    q.error = "cannot read the link type of '" + std::string(name) + "': " + errno_text(errno);
    return q;
  }
  info.link_type = ifr.ifr_hwaddr.sa_family;
  info.can = info.link_type == ARPHRD_CAN;
  q.info = info;
  return q;
}

std::string can_socket_error(int error_number) {
  switch (error_number) {
    case EAFNOSUPPORT:
      return "this kernel has no SocketCAN support: socket(AF_CAN) failed with EAFNOSUPPORT "
             "(address family not supported). Load the CAN modules (modprobe can can-raw) or "
             "run the CAN tests in the VM (ctest -L vm)";
    case EPROTONOSUPPORT:
      return "the kernel has AF_CAN but no raw CAN protocol: socket(AF_CAN, SOCK_RAW, CAN_RAW) "
             "failed with EPROTONOSUPPORT (load the can-raw module: modprobe can-raw)";
    case EACCES:
    case EPERM:
      return "not allowed to create a raw CAN socket: " + errno_text(error_number);
    case EMFILE:
    case ENFILE:
      return "cannot create a CAN socket: too many open files (" + errno_text(error_number) + ")";
    default:
      return "cannot create a CAN socket: " + errno_text(error_number);
  }
}

std::string check_can_interface(std::string_view name, bool allow_down) {
  const InterfaceQuery q = query_interface(name);
  if (!q) return q.error;
  if (!q.info->can) {
    const char* type = link_type_name(q.info->link_type);
    return "'" + std::string(name) + "' is not a CAN interface (link type " +
           (type ? std::string(type) : "ARPHRD " + std::to_string(q.info->link_type)) +
           "; CAN interfaces are can0, vcan0, ...)";
  }
  if (!allow_down && !q.info->up) {
    return "CAN interface '" + std::string(name) + "' is down (bring it up with 'canif " +
           std::string(name) + " --up' or 'ip link set " + std::string(name) + " up')";
  }
  return {};
}

// ---- Conversions
// ---------------------------------------------------------------------------------

std::size_t to_socketcan(const CanFrame& in, canfd_frame& out) {
  std::memset(&out, 0, sizeof out);
  out.can_id = in.extended ? ((in.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (in.id & CAN_SFF_MASK);
  if (in.remote && !in.fd) out.can_id |= CAN_RTR_FLAG;
  const uint8_t max = in.fd ? kCanFdMaxLength : kCanClassicMaxLength;
  const uint8_t length = std::min(in.length, max);
  out.len = length;
  if (in.fd) {
    out.flags = static_cast<uint8_t>(in.brs ? CANFD_BRS : 0);
  }
  if (!(in.remote && !in.fd)) std::memcpy(out.data, in.data.data(), length);
  return in.fd ? CANFD_MTU : CAN_MTU;
}

bool from_socketcan(const canfd_frame& in, std::size_t bytes, CanFrame& out) {
  if (bytes != CAN_MTU && bytes != CANFD_MTU) return false;
  if (in.can_id & CAN_ERR_FLAG) return false;
  const bool fd = bytes == CANFD_MTU;
  CanFrame f;
  f.extended = (in.can_id & CAN_EFF_FLAG) != 0;
  f.id = in.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  f.fd = fd;
  uint8_t length = in.len;
  if (fd) {
    // A controller puts a DLC on the wire: lengths between the FD steps (possible on vcan) arrive
    // padded with zeros to the next step, as a real bus would deliver them.
    if (in.len > kCanFdMaxLength) return false;
    length = round_up_fd_length(in.len);
    f.brs = (in.flags & CANFD_BRS) != 0;
    f.esi = (in.flags & CANFD_ESI) != 0;
  } else {
    if (in.len > kCanClassicMaxLength) return false;
    f.remote = (in.can_id & CAN_RTR_FLAG) != 0;
  }
  f.length = length;
  if (!f.remote) std::memcpy(f.data.data(), in.data, in.len);  // the rest stays zero
  f.timestamp_us = out.timestamp_us;
  out = f;
  return true;
}

bool to_socketcan(const CanFilter& in, can_filter& out) {
  if (!valid_filter(in)) return false;
  if (in.extended) {
    out.can_id = in.id | CAN_EFF_FLAG;
    out.can_mask = (in.mask & CAN_EFF_MASK) | CAN_EFF_FLAG;
  } else {
    out.can_id = in.id;
    out.can_mask = (in.mask & CAN_SFF_MASK) | CAN_EFF_FLAG;
  }
  return true;
}

std::size_t decode_error_frame(const can_frame& frame, uint64_t timestamp_us, CanBusState& state,
                               CanErrorCounters& counters,
                               std::span<CanEvent, kMaxEventsPerErrorFrame> events) {
  const canid_t cls = frame.can_id & CAN_ERR_MASK;
  const uint8_t* d = frame.data;
  const uint8_t len = std::min<uint8_t>(frame.len, CAN_ERR_DLC);
  auto byte = [&](std::size_t i) -> uint8_t { return i < len ? d[i] : uint8_t{0}; };
  const CanBusState before = state;

  if (cls & CAN_ERR_RESTARTED) {
    state = CanBusState::error_active;
    counters = {};
  }
  if (cls & CAN_ERR_CNT) {
    counters.tx = byte(6);
    counters.rx = byte(7);
  }
  const uint8_t ctrl = (cls & CAN_ERR_CRTL) ? byte(1) : uint8_t{0};
  if (ctrl & CAN_ERR_CRTL_ACTIVE) state = CanBusState::error_active;
  if (ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
    state = CanBusState::error_warning;
  }
  if (ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
    state = CanBusState::error_passive;
  }
  if (cls & CAN_ERR_BUSOFF) state = CanBusState::bus_off;

  std::size_t n = 0;
  auto add = [&](CanEventKind kind) -> CanEvent& {
    CanEvent& e = events[n++];
    e = CanEvent{};
    e.kind = kind;
    e.state = state;
    e.counters = counters;
    e.timestamp_us = timestamp_us;
    return e;
  };
  if (state != before || (cls & CAN_ERR_RESTARTED)) add(CanEventKind::state_changed);

  const bool protocol =
      (cls & (CAN_ERR_PROT | CAN_ERR_ACK | CAN_ERR_BUSERROR | CAN_ERR_TRX | CAN_ERR_TX_TIMEOUT)) !=
      0;
  if (protocol) {
    CanErrorType type = CanErrorType::other;
    if (cls & CAN_ERR_PROT) {
      const uint8_t what = byte(2);
      const uint8_t where = byte(3);
      if (what & (CAN_ERR_PROT_BIT | CAN_ERR_PROT_BIT0 | CAN_ERR_PROT_BIT1)) {
        type = CanErrorType::bit;
      } else if (what & CAN_ERR_PROT_STUFF) {
        type = CanErrorType::stuff;
      } else if (what & CAN_ERR_PROT_FORM) {
        type = CanErrorType::form;
      } else if (where == CAN_ERR_PROT_LOC_CRC_SEQ || where == CAN_ERR_PROT_LOC_CRC_DEL) {
        type = CanErrorType::crc;
      } else if (where == CAN_ERR_PROT_LOC_ACK || where == CAN_ERR_PROT_LOC_ACK_DEL) {
        type = CanErrorType::ack;
      }
    } else if (cls & CAN_ERR_ACK) {
      type = CanErrorType::ack;
    }
    if ((cls & CAN_ERR_ACK) && type == CanErrorType::other) type = CanErrorType::ack;
    add(CanEventKind::bus_error).error = type;
  }
  if (cls & CAN_ERR_LOSTARB) add(CanEventKind::arbitration_lost);
  if (ctrl & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) {
    add(CanEventKind::rx_overflow);
  }
  return n;
}

// ---- The port
// ------------------------------------------------------------------------------------

SocketCanOpenResult SocketCanPort::open(std::string_view interface_name,
                                        const SocketCanOptions& options) {
  SocketCanOpenResult r;
  const std::string name(interface_name);
  std::string error;
  if (!valid_name(interface_name, error)) {
    r.error = error;
    return r;
  }
  FdCloser s(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (s.get() < 0) {
    r.error = can_socket_error(errno);
    return r;
  }
  error = check_can_interface(interface_name, options.allow_down);
  if (!error.empty()) {
    r.error = error;
    return r;
  }
  const InterfaceQuery q = query_interface(interface_name);
  if (!q) {
    r.error = q.error;
    return r;
  }
  auto set = [&](int level, int opt, const void* value, socklen_t size, const char* what) {
    if (::setsockopt(s.get(), level, opt, value, size) == 0) return true;
    r.error = std::string("cannot set ") + what + " on the CAN socket for '" + name +
              "': " + errno_text(errno);
    return false;
  };
  const int one = 1;
  const bool fd = options.fd && q.info->mtu == static_cast<int>(CANFD_MTU);
  if (fd && !set(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &one, sizeof one, "CAN_RAW_FD_FRAMES")) return r;
  const can_err_mask_t err_mask = options.error_frames ? CAN_ERR_MASK : 0;
  if (!set(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask, "CAN_RAW_ERR_FILTER")) {
    return r;
  }
  const int own = options.receive_own ? 1 : 0;
  if (!set(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "CAN_RAW_RECV_OWN_MSGS")) {
    return r;
  }
  const int loop = options.loopback ? 1 : 0;
  if (!set(SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loop, sizeof loop, "CAN_RAW_LOOPBACK")) return r;
  if (!set(SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one, "SO_RXQ_OVFL")) return r;
  if (options.timestamps) {
    const int flags = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE |
                      SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE;
    if (!set(SOL_SOCKET, SO_TIMESTAMPING, &flags, sizeof flags, "SO_TIMESTAMPING")) return r;
  }
  if (options.receive_buffer_bytes > 0 &&
      !set(SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes, sizeof(int), "SO_RCVBUF")) {
    return r;
  }
  if (options.send_buffer_bytes > 0 &&
      !set(SOL_SOCKET, SO_SNDBUF, &options.send_buffer_bytes, sizeof(int), "SO_SNDBUF")) {
    return r;
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(q.info->index);
  if (::bind(s.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) {
    const int e = errno;
    r.error = e == ENODEV ? "CAN interface '" + name + "' disappeared while opening it"
                          : "cannot bind the CAN socket to '" + name + "': " + errno_text(e);
    return r;
  }
  SocketCanPort port(s.release(), name, fd);
  r.port.emplace(std::move(port));
  return r;
}

SocketCanPort::SocketCanPort(int fd, std::string name, bool fd_frames)
    : fd_handle_(fd), name_(std::move(name)), fd_(fd_frames) {}

SocketCanPort::SocketCanPort(SocketCanPort&& other) noexcept {
  *this = std::move(other);
}

SocketCanPort& SocketCanPort::operator=(SocketCanPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_handle_ = std::exchange(other.fd_handle_, -1);
    name_ = std::move(other.name_);
    fd_ = other.fd_;
    state_ = other.state_;
    counters_ = other.counters_;
    stats_ = other.stats_;
    kernel_drops_ = other.kernel_drops_;
    std::copy(std::begin(other.events_), std::end(other.events_), std::begin(events_));
    event_head_ = other.event_head_;
    event_count_ = other.event_count_;
    pending_ = other.pending_;
    has_pending_ = std::exchange(other.has_pending_, false);
    last_error_ = std::move(other.last_error_);
  }
  return *this;
}

SocketCanPort::~SocketCanPort() {
  close();
}

void SocketCanPort::close() {
  if (fd_handle_ >= 0) ::close(fd_handle_);
  fd_handle_ = -1;
}

CanStatus SocketCanPort::fail(CanStatus status, std::string message) {
  last_error_ = std::move(message);
  return status;
}

CanStatus SocketCanPort::send(const CanFrame& frame) {
  if (fd_handle_ < 0) return fail(CanStatus::not_open, "the port is closed");
  if (validate_frame(frame, fd_) != CanStatus::ok) {
    return fail(CanStatus::invalid_frame,
                frame.fd && !fd_ ? "an FD frame on a port without CAN FD"
                                 : "the frame breaks validate_frame() (id width or length)");
  }
  if (state_ == CanBusState::bus_off) {
    return fail(CanStatus::bus_off, "'" + name_ + "' is bus-off");
  }
  canfd_frame raw;
  const std::size_t bytes = to_socketcan(frame, raw);
  const ssize_t n = ::send(fd_handle_, &raw, bytes, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(bytes)) {
    ++stats_.tx_frames;
    return CanStatus::ok;
  }
  if (n >= 0) return fail(CanStatus::io_error, "short write to the CAN socket");
  const int e = errno;
  switch (e) {
    case EAGAIN:
    case ENOBUFS:  // the interface's transmit queue (txqueuelen) is full
      return fail(CanStatus::would_block, "transmit queue of '" + name_ + "' is full");
    case ENETDOWN:
      return fail(CanStatus::io_error, "CAN interface '" + name_ + "' is down");
    case ENXIO:
    case ENODEV:
      return fail(CanStatus::io_error, "CAN interface '" + name_ + "' has gone away");
    default:
      return fail(CanStatus::io_error, "sending on '" + name_ + "' failed: " + errno_text(e));
  }
}

void SocketCanPort::push_event(const CanEvent& event) {
  if (event.kind == CanEventKind::bus_error) ++stats_.errors;
  if (event_count_ == kEventCapacity) return;  // full: newest dropped, like the virtual bus
  events_[(event_head_ + event_count_) % kEventCapacity] = event;
  ++event_count_;
}

SocketCanPort::ReadResult SocketCanPort::read_one(CanFrame& frame) {
  canfd_frame raw{};
  iovec iov{&raw, sizeof raw};
  alignas(cmsghdr) char
      control[CMSG_SPACE(sizeof(scm_timestamping)) + CMSG_SPACE(sizeof(uint32_t)) + 64];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_handle_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) return ReadResult::empty;
    last_error_ = e == ENETDOWN ? "CAN interface '" + name_ + "' went down"
                  : e == ENODEV ? "CAN interface '" + name_ + "' has gone away"
                                : "receiving on '" + name_ + "' failed: " + errno_text(e);
    return ReadResult::error;
  }
  uint64_t timestamp_us = 0;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPING) {
      scm_timestamping ts;
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      const timespec& chosen =
          (ts.ts[2].tv_sec != 0 || ts.ts[2].tv_nsec != 0) ? ts.ts[2] : ts.ts[0];
      timestamp_us = to_us(chosen);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
      if (drops != kernel_drops_) {
        const uint32_t lost = drops - kernel_drops_;
        kernel_drops_ = drops;
        stats_.rx_dropped += lost;
        CanEvent e;
        e.kind = CanEventKind::rx_overflow;
        e.count = lost;
        e.state = state_;
        e.counters = counters_;
        e.timestamp_us = timestamp_us;
        push_event(e);
      }
    }
  }
  if (raw.can_id & CAN_ERR_FLAG) {
    can_frame err{};
    std::memcpy(&err, &raw, sizeof err);
    CanEvent decoded[kMaxEventsPerErrorFrame];
    const std::size_t count = decode_error_frame(err, timestamp_us, state_, counters_, decoded);
    for (std::size_t i = 0; i < count; ++i) push_event(decoded[i]);
    return ReadResult::event;
  }
  CanFrame f;
  f.timestamp_us = timestamp_us;
  if (!from_socketcan(raw, static_cast<std::size_t>(n), f)) {
    return ReadResult::event;  // a malformed message: skipped (nothing to deliver)
  }
  ++stats_.rx_frames;
  frame = f;
  return ReadResult::frame;
}

CanStatus SocketCanPort::receive(CanFrame& frame) {
  if (fd_handle_ < 0) return fail(CanStatus::not_open, "the port is closed");
  if (has_pending_) {
    frame = pending_;
    has_pending_ = false;
    return CanStatus::ok;
  }
  // Error frames in between become events; a bounded loop keeps receive() short.
  for (int i = 0; i < 64; ++i) {
    switch (read_one(frame)) {
      case ReadResult::frame:
        return CanStatus::ok;
      case ReadResult::event:
        continue;
      case ReadResult::empty:
        return CanStatus::would_block;
      case ReadResult::error:
        return CanStatus::io_error;
    }
  }
  return CanStatus::would_block;
}

bool SocketCanPort::poll_event(CanEvent& event) {
  if (event_count_ == 0 && fd_handle_ >= 0 && !has_pending_) {
    // Read ahead until an event arrives; a data frame on the way waits in pending_.
    for (int i = 0; i < 64 && event_count_ == 0; ++i) {
      const ReadResult r = read_one(pending_);
      if (r == ReadResult::frame) {
        has_pending_ = true;
        break;
      }
      if (r != ReadResult::event) break;
    }
  }
  if (event_count_ == 0) return false;
  event = events_[event_head_];
  event_head_ = (event_head_ + 1) % kEventCapacity;
  --event_count_;
  return true;
}

bool SocketCanPort::set_filters(std::span<const CanFilter> filters) {
  if (fd_handle_ < 0) {
    last_error_ = "the port is closed";
    return false;
  }
  std::vector<can_filter> raw(filters.empty() ? 1 : filters.size());
  if (filters.empty()) {
    raw[0] = can_filter{0, 0};  // accept everything (an empty kernel list would accept nothing)
  }
  for (std::size_t i = 0; i < filters.size(); ++i) {
    if (!to_socketcan(filters[i], raw[i])) {
      last_error_ = "filter " + std::to_string(i) + " is invalid: its id does not fit " +
                    (filters[i].extended ? "29" : "11") + " bits";
      return false;
    }
  }
  if (::setsockopt(fd_handle_, SOL_CAN_RAW, CAN_RAW_FILTER, raw.data(),
                   static_cast<socklen_t>(raw.size() * sizeof(can_filter))) < 0) {
    last_error_ = "cannot install " + std::to_string(raw.size()) + " filters: " + errno_text(errno);
    return false;
  }
  return true;
}

bool SocketCanPort::recover() {
  if (fd_handle_ < 0) {
    last_error_ = "the port is closed";
    return false;
  }
  if (state_ != CanBusState::bus_off) return true;
  if (can_do_restart(name_.c_str()) != 0) {
    const int e = errno;
    last_error_ = "cannot restart '" + name_ + "' (can_do_restart): " +
                  (e == EPERM ? std::string("needs CAP_NET_ADMIN") : errno_text(e));
    return false;
  }
  state_ = CanBusState::error_active;
  counters_ = {};
  return true;
}

}  // namespace tjc::hal
