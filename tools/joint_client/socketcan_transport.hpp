// jointctl on a real bus: the SocketCAN port with the wall clock. Kernel receive timestamps and
// now_us() are both CLOCK_REALTIME microseconds, so round trips are measured kernel to kernel.
#pragma once

#include <poll.h>
#include <time.h>

#include <memory>
#include <string>
#include <utility>

#include "hal/socketcan_port.hpp"
#include "host_bus.hpp"

namespace tjc::client {

class SocketCanTransport : public HostBus {
 public:
  struct Opened {
    std::unique_ptr<SocketCanTransport> transport;
    std::string message;
    explicit operator bool() const { return transport != nullptr; }
    std::unique_ptr<SocketCanTransport>& operator*() { return transport; }
    const std::string& error() const { return message; }
  };

  static Opened open(const std::string& iface, bool fd) {
    hal::SocketCanOptions options;
    options.fd = fd;
    hal::SocketCanOpenResult r = hal::SocketCanPort::open(iface, options);
    if (!r) return {nullptr, r.error};
    if (fd && !r.port->fd_enabled()) {
      return {nullptr, iface + " is not CAN FD capable (MTU 16); drop --fd"};
    }
    return {std::unique_ptr<SocketCanTransport>(new SocketCanTransport(std::move(*r.port))), {}};
  }

  bool send(const hal::CanFrame& frame) override {
    // A full socket buffer is a short wait, not a failure: the bus is busy.
    for (int attempt = 0; attempt < 50; ++attempt) {
      const hal::CanStatus s = port_.send(frame);
      if (s == hal::CanStatus::ok) return true;
      if (s != hal::CanStatus::would_block) return false;
      pollfd p{port_.fd(), POLLOUT, 0};
      ::poll(&p, 1, 1);
    }
    return false;
  }
  bool receive(hal::CanFrame& frame) override {
    if (port_.receive(frame) != hal::CanStatus::ok) return false;
    if (frame.timestamp_us == 0) frame.timestamp_us = now_us();
    return true;
  }
  uint64_t now_us() override {
    timespec t{};
    clock_gettime(CLOCK_REALTIME, &t);
    return static_cast<uint64_t>(t.tv_sec) * 1'000'000u + static_cast<uint64_t>(t.tv_nsec) / 1000u;
  }
  void wait_until(uint64_t deadline_us) override {
    const uint64_t now = now_us();
    if (now >= deadline_us) return;
    const uint64_t dt = deadline_us - now;
    const timespec timeout{static_cast<time_t>(dt / 1'000'000u),
                           static_cast<long>((dt % 1'000'000u) * 1000u)};
    pollfd p{port_.fd(), POLLIN, 0};
    ::ppoll(&p, 1, &timeout, nullptr);
  }
  bool fd() const override { return port_.fd_enabled(); }
  std::string last_error() const override { return port_.last_error(); }

 private:
  explicit SocketCanTransport(hal::SocketCanPort port) : port_(std::move(port)) {}
  hal::SocketCanPort port_;
};

}  // namespace tjc::client
