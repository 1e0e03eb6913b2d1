// jointctl's bus recording (`record -o LOG`, `--record LOG`): every frame jointctl sends and
// receives, in candump -L format through tjc_can_log's writer (docs/JOINTCTL.md), so can_replay,
// canplayer and python-can read it like a candump log.
//
// Received frames carry their receive timestamps (the kernel's on SocketCAN: the same skb time
// candump prints for the same frame; the virtual clock with --sil) and are marked " R"; frames
// jointctl sent are stamped with the time they were handed to the driver and marked " T", as
// `candump -L -x` marks frames sent from the local host. A socket delivers in timestamp order,
// but a sent frame is stamped "now" while frames received before it may still wait unread; so
// sent frames wait in a queue until a received frame at least as late arrives (or the receive
// queue was empty well after them), and the log's time never goes backwards (can_replay reports
// that as non_monotonic).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <utility>

#include "can_replay/log_io.hpp"
#include "host_bus.hpp"

namespace tjc::client {

class FrameLog {
 public:
  // An empty receive queue at `now` means every frame still to come was received after
  // now - kSettleUs (kernel receive timestamp to socket queue takes far less even under TCG).
  static constexpr uint64_t kSettleUs = 100'000;

  FrameLog() = default;
  FrameLog(const FrameLog&) = delete;
  FrameLog& operator=(const FrameLog&) = delete;
  ~FrameLog() { close(); }

  // False with error() when the file cannot be created ("-": standard output).
  bool open(const std::string& path, std::string iface) {
    iface_ = std::move(iface);
    if (!out_.open_file(path)) {
      error_ = out_.error();
      return false;
    }
    open_ = true;
    return true;
  }

  void sent(const hal::CanFrame& f, uint64_t t_us) {
    hal::CanFrame s = f;
    const uint64_t floor = pending_.empty() ? last_us_ : pending_.back().timestamp_us;
    s.timestamp_us = t_us < floor ? floor : t_us;
    pending_.push_back(s);
  }
  void received(const hal::CanFrame& f) {
    flush_pending(f.timestamp_us);
    write(f, f.timestamp_us, can_log::Direction::rx);
  }
  // The receive queue was empty at `now_us`.
  void idle(uint64_t now_us) {
    if (now_us > kSettleUs) flush_pending(now_us - kSettleUs);
  }
  // Writes out everything; false with error() if a write failed. Idempotent.
  bool close() {
    if (!open_) return error_.empty();
    flush_pending(UINT64_MAX);
    open_ = false;
    if (!out_.flush()) error_ = out_.error();
    return error_.empty();
  }
  uint64_t frames() const { return frames_; }
  const std::string& error() const { return error_; }

 private:
  void flush_pending(uint64_t up_to_us) {
    while (!pending_.empty() && pending_.front().timestamp_us <= up_to_us) {
      write(pending_.front(), pending_.front().timestamp_us, can_log::Direction::tx);
      pending_.pop_front();
    }
  }
  void write(const hal::CanFrame& f, uint64_t t_us, can_log::Direction d) {
    if (!open_) return;
    can_log::LogFrame l = can_log::from_can_frame(f, iface_);
    l.timestamp_ns = t_us * 1000u;
    // Linux (5.14+) marks every FD frame with CANFD_FDF and candump prints it: write the same.
    if (l.fd) l.fd_flags = static_cast<uint8_t>(l.fd_flags | can_log::kFdFlagFdf);
    l.direction = d;
    can_log::LogWriter(out_).write(l);
    if (t_us > last_us_) last_us_ = t_us;
    ++frames_;
  }

  can_log::OutputBuffer out_;
  std::string iface_;
  std::string error_;
  bool open_ = false;
  std::deque<hal::CanFrame> pending_;  // sent, not yet written; timestamp_us = send time
  uint64_t last_us_ = 0;
  uint64_t frames_ = 0;
};

// A HostBus that passes everything through and copies each frame into the attached logs (the
// whole run's --record log and a `record` subcommand's log).
class RecordingBus : public HostBus {
 public:
  explicit RecordingBus(HostBus& inner) : inner_(inner) {}

  void attach(FrameLog* log) {
    for (FrameLog*& l : logs_) {
      if (l == nullptr) {
        l = log;
        return;
      }
    }
  }
  void detach(FrameLog* log) {
    for (FrameLog*& l : logs_) {
      if (l == log) l = nullptr;
    }
  }

  bool send(const hal::CanFrame& frame) override {
    const uint64_t t = inner_.now_us();
    if (!inner_.send(frame)) return false;
    for (FrameLog* l : logs_) {
      if (l != nullptr) l->sent(frame, t);
    }
    return true;
  }
  bool receive(hal::CanFrame& frame) override {
    if (!inner_.receive(frame)) {
      bool any = false;
      for (FrameLog* l : logs_) any = any || l != nullptr;
      if (any) {
        const uint64_t now = inner_.now_us();
        for (FrameLog* l : logs_) {
          if (l != nullptr) l->idle(now);
        }
      }
      return false;
    }
    for (FrameLog* l : logs_) {
      if (l != nullptr) l->received(frame);
    }
    return true;
  }
  uint64_t now_us() override { return inner_.now_us(); }
  void wait_until(uint64_t deadline_us) override { inner_.wait_until(deadline_us); }
  bool fd() const override { return inner_.fd(); }
  std::string last_error() const override { return inner_.last_error(); }

 private:
  HostBus& inner_;
  FrameLog* logs_[2] = {nullptr, nullptr};
};

}  // namespace tjc::client
