// The bootloader on the bus: update_command and update_data for its node through the update
// session, an update_status answer to each, and update_status every 100 ms while it waits (the
// bootloader's heartbeat: its state and why it stays). Generic over the flash and the CAN port:
// the board's bootloader main, joint_sil's simulated bootloader and the tests run this loop.
// Everything else on the bus is ignored (the bootloader has no drive to command).
#pragma once

#include <cstdint>

#include "boot/bootloader.hpp"
#include "hal/can_port.hpp"
#include "protocol/protocol.hpp"

namespace tjc::boot {

inline constexpr uint64_t kBootHeartbeatPeriodUs = 100'000;

template <hal::SectorFlash Flash, hal::CanPort Port>
class BootloaderNode {
 public:
  BootloaderNode(Flash& flash, Port& port, const SlotLayout& slot, uint8_t node,
                 protocol::UpdateResult idle_reason)
      : session_(flash, slot, idle_reason), port_(port), node_(node) {}

  // One pass of the main loop at `now_us`: drains the receive queue, runs the slow work (an erase,
  // one sector per pass), sends the heartbeat when due. Returns what the caller must do next.
  BootAction service(uint64_t now_us) {
    BootAction action = BootAction::none;
    hal::CanFrame frame;
    while (action == BootAction::none && port_.receive(frame) == hal::CanStatus::ok) {
      if (frame.extended || frame.remote || protocol::node_of(frame.id) != node_) continue;
      Visitor v{this, BootAction::none};
      (void)protocol::decode_frame(frame.id, frame.payload(), v);
      action = v.action;
    }
    protocol::UpdateStatus s;
    if (session_.poll(s)) send(s);
    if (!started_ || now_us - last_heartbeat_us_ >= kBootHeartbeatPeriodUs) {
      started_ = true;
      last_heartbeat_us_ = now_us;
      send(session_.status());
    }
    return action;
  }

  const UpdateSession<Flash>& session() const { return session_; }
  uint32_t tx_failures() const { return tx_failures_; }

 private:
  struct Visitor {
    BootloaderNode* self;
    BootAction action;
    void on(const protocol::UpdateCommand& m, uint8_t) {
      protocol::UpdateStatus s;
      action = self->session_.on_command(m, s);
      self->send(s);
    }
    void on(const protocol::UpdateData& m, uint8_t) {
      protocol::UpdateStatus s;
      self->session_.on_data(m, s);
      self->send(s);
    }
  };

  void send(const protocol::UpdateStatus& s) {
    protocol::Frame f;
    if (protocol::encode_frame(s, node_, false, f) != protocol::EncodeStatus::ok) {
      ++tx_failures_;
      return;
    }
    hal::CanFrame out{};
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    if (port_.send(out) != hal::CanStatus::ok) ++tx_failures_;
  }

  UpdateSession<Flash> session_;
  Port& port_;
  uint8_t node_;
  bool started_ = false;
  uint64_t last_heartbeat_us_ = 0;
  uint32_t tx_failures_ = 0;
};

}  // namespace tjc::boot
