// Several SIL joint boards and a host port on one in-process virtual CAN bus, on a virtual clock:
// advancing the clock steps every board at each control period. Deterministic; runs as fast as
// the machine allows.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hal/virtual_can_bus.hpp"
#include "sil_board.hpp"

namespace tjc::sil {

struct SilBusOptions {
  control::Compensation compensation = control::Compensation::dob;
  bool fd = false;
  bool link_locked = false;
  hal::VirtualCanBusConfig bus{};
};

class SilBus {
 public:
  using Board = SilBoard<hal::VirtualCanPort>;

  // Precondition: `config` passed validate(); nodes are 1..63 and distinct.
  SilBus(const SilConfig& config, std::span<const uint8_t> nodes, const SilBusOptions& options)
      : bus_(options.bus),
        host_(bus_.create_port({.fd = options.fd, .rx_queue_capacity = 4096})),
        period_us_(static_cast<uint64_t>(config.period_s * 1e6 + 0.5)) {
    for (const uint8_t node : nodes) {
      hal::VirtualCanPort& port = bus_.create_port({.fd = options.fd, .rx_queue_capacity = 256});
      app::CanEndpointConfig endpoint;
      endpoint.node = node;
      endpoint.fd = options.fd;
      boards_.push_back(std::make_unique<Board>(config, options.compensation, port, endpoint,
                                                options.link_locked));
    }
  }

  hal::VirtualCanPort& host_port() { return host_; }
  bool host_port_fd() const { return host_.fd_enabled(); }
  hal::VirtualCanBus& bus() { return bus_; }
  Board& board(std::size_t i) { return *boards_.at(i); }
  std::size_t size() const { return boards_.size(); }
  uint64_t now_us() const { return bus_.now_us(); }

  // Moves the world to `t_us`: the bus delivers frames as they finish, every board runs its
  // control period at each multiple of the period (at mid-period, so frames sent on a period
  // boundary are in before the tick).
  void advance_to(uint64_t t_us) {
    while (true) {
      const uint64_t next_tick = next_tick_us_;
      if (next_tick > t_us) break;
      bus_.advance_to(next_tick);
      for (auto& b : boards_) b->step(next_tick);
      next_tick_us_ += period_us_;
    }
    bus_.advance_to(t_us);
  }

 private:
  hal::VirtualCanBus bus_;
  hal::VirtualCanPort& host_;
  uint64_t period_us_;
  uint64_t next_tick_us_ = period_us_ / 2;
  std::vector<std::unique_ptr<Board>> boards_;
};

}  // namespace tjc::sil
