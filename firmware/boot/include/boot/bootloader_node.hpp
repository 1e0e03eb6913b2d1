// The bootloader on the bus: update_command and update_data for its node through the update
// session, an update_status answer to each, and update_status every 100 ms while it waits (the
// bootloader's heartbeat: its state and why it stays). Generic over the flash and the CAN port:
// the board's bootloader main, joint_sil's simulated bootloader and the tests run this loop.
// Everything else on the bus is ignored (the bootloader has no drive to command).
//
// Answers are never dropped for want of a transmit mailbox: bxCAN has three, and while the host's
// window of update_data frames wins arbitration (function 21 before update_status's 22) the
// answers to them wait. They wait in a queue of kBootTxQueue here, moved into the port whenever
// it takes one (every pass and after every frame). The host keeps at most its window of frames
// unanswered, so the queue holds at most window + 2 (a heartbeat, an erase's end): it overflows
// only with a window above kBootTxQueue + 1, and then drops the oldest answer (the newer carries
// the later next_offset), counted in tx_failures(). docs/FIRMWARE.md, "CAN flow on bxCAN".
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "boot/bootloader.hpp"
#include "hal/can_port.hpp"
#include "protocol/protocol.hpp"

namespace tjc::boot {

inline constexpr uint64_t kBootHeartbeatPeriodUs = 100'000;
inline constexpr std::size_t kBootTxQueue = 8;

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
    (void)flush();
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
  // Answers lost: the queue overflowed, or the port refused one for another reason than a full
  // transmit queue (bus-off, closed).
  uint32_t tx_failures() const { return tx_failures_; }
  std::size_t tx_queued() const { return tx_count_; }

  // Moves queued answers into the port while it takes them; true when none is left (the caller
  // of a reset or boot action loops on it first, so the answer goes out before the reset).
  bool flush() {
    while (tx_count_ > 0) {
      hal::CanFrame out{};
      const hal::CanStatus st =
          encode(tx_[tx_head_], out) ? port_.send(out) : hal::CanStatus::invalid_frame;
      if (st == hal::CanStatus::would_block) return false;
      if (st != hal::CanStatus::ok) ++tx_failures_;
      tx_head_ = (tx_head_ + 1) % kBootTxQueue;
      --tx_count_;
    }
    return true;
  }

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

  bool encode(const protocol::UpdateStatus& s, hal::CanFrame& out) const {
    protocol::Frame f;
    if (protocol::encode_frame(s, node_, false, f) != protocol::EncodeStatus::ok) return false;
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    return true;
  }

  void send(const protocol::UpdateStatus& s) {
    if (tx_count_ == kBootTxQueue) {  // the oldest goes: the newest carries the later offset
      ++tx_failures_;
      tx_head_ = (tx_head_ + 1) % kBootTxQueue;
      --tx_count_;
    }
    tx_[(tx_head_ + tx_count_) % kBootTxQueue] = s;
    ++tx_count_;
    (void)flush();
  }

  UpdateSession<Flash> session_;
  Port& port_;
  uint8_t node_;
  bool started_ = false;
  uint64_t last_heartbeat_us_ = 0;
  uint32_t tx_failures_ = 0;
  std::array<protocol::UpdateStatus, kBootTxQueue> tx_{};
  std::size_t tx_head_ = 0;
  std::size_t tx_count_ = 0;
};

}  // namespace tjc::boot
