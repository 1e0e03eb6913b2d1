// jointctl's in-process target: simulated joints on a virtual bus, on a virtual clock that moves
// while the host waits (so `jointctl --sil N` runs as fast as the machine allows,
// deterministically).
#pragma once

#include <cstdint>
#include <span>

#include "host_bus.hpp"
#include "sil_bus.hpp"

namespace tjc::client {

class SilTransport : public HostBus {
 public:
  SilTransport(const sil::SilConfig& config, std::span<const uint8_t> nodes,
               const sil::SilBusOptions& options)
      : world_(config, nodes, options) {}

  bool send(const hal::CanFrame& frame) override {
    return world_.host_port().send(frame) == hal::CanStatus::ok;
  }
  bool receive(hal::CanFrame& frame) override {
    return world_.host_port().receive(frame) == hal::CanStatus::ok;
  }
  uint64_t now_us() override { return world_.now_us(); }
  // Runs the simulated joints until a frame is waiting for the host or the deadline.
  void wait_until(uint64_t deadline_us) override {
    while (world_.now_us() < deadline_us && world_.host_port().rx_pending() == 0) {
      world_.advance_to(std::min(deadline_us, world_.now_us() + kStepUs));
    }
  }
  bool fd() const override { return world_.host_port_fd(); }
  std::string last_error() const override { return "virtual bus transmit queue full"; }

  sil::SilBus& world() { return world_; }

 private:
  static constexpr uint64_t kStepUs = 50;
  sil::SilBus world_;
};

}  // namespace tjc::client
