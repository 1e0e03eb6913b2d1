// Replays a log onto a CAN port with the log's timing (like canplayer), scaled in speed, looped,
// with node numbers remapped. A template over hal::CanPort and a clock, so tests run it on the
// virtual bus and its virtual clock; `can_replay play` runs it on SocketCAN and the wall clock.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <concepts>
#include <cstdint>
#include <functional>
#include <optional>
#include <thread>
#include <vector>

#include "can_replay/candump_format.hpp"
#include "can_replay/log_io.hpp"
#include "hal/can_port.hpp"

namespace tjc::can_log {

// now_us(): microseconds on a monotonic time base; sleep_until_us(t): return once now_us() >= t
// (a virtual clock simply moves to t).
template <class C>
concept PlayClock = requires(C& c, uint64_t t) {
  { c.now_us() } -> std::convertible_to<uint64_t>;
  c.sleep_until_us(t);
};

// Where frames come from: LogReader, or anything with the same next/error/rewind.
template <class S>
concept FrameSource = requires(S& s, LogFrame& f) {
  { s.next(f) } -> std::same_as<ReadStatus>;
  { s.error() } -> std::convertible_to<const LogError&>;
  { s.rewind() } -> std::same_as<bool>;
};

// The wall clock (std::chrono::steady_clock). With a stop flag, a sleep wakes every
// kStopPollUs to look at it and returns early once it is raised: a gap of hours in a log's
// timestamps does not delay Ctrl-C.
class SteadyClock {
 public:
  static constexpr uint64_t kStopPollUs = 10'000;
  explicit SteadyClock(const std::atomic<bool>* stop = nullptr) : stop_(stop) {}
  uint64_t now_us() const {
    return static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(
                                     std::chrono::steady_clock::now() - start_)
                                     .count());
  }
  void sleep_until_us(uint64_t t) const {
    if (stop_ == nullptr) {
      std::this_thread::sleep_until(start_ + std::chrono::microseconds(t));
      return;
    }
    for (uint64_t now = now_us(); now < t && !stop_->load(std::memory_order_relaxed);
         now = now_us()) {
      const uint64_t slice = t - now < kStopPollUs ? t - now : kStopPollUs;
      std::this_thread::sleep_until(start_ + std::chrono::microseconds(now + slice));
    }
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  const std::atomic<bool>* stop_ = nullptr;
};

struct NodeRemap {
  uint8_t from = 0;
  uint8_t to = 0;
};

struct PlayOptions {
  double speed = 1.0;            // 2.0: twice as fast; must be > 0
  uint32_t loops = 1;            // passes over the log; 0: until stopped
  std::vector<NodeRemap> remap;  // standard ids: node (low 6 bits) `from` becomes `to`
  bool strict = false;           // stop at the first read error
  // Which frames are played (the others are counted in PlayStats::filtered): only those the
  // recording host sent (direction T), of one node, of some messages (function codes); the
  // node and message filters match standard identifiers only.
  bool only_sent = false;
  std::optional<uint8_t> node;
  std::vector<uint8_t> functions;         // empty: every message
  uint32_t retry_interval_us = 100;       // a full transmit queue is retried after this long...
  uint64_t retry_timeout_us = 1'000'000;  // ...until this much time has passed (then dropped)
};

struct PlayStats {
  uint64_t sent = 0;
  uint64_t error_frames_skipped = 0;  // error frames cannot be sent
  uint64_t rejected = 0;              // the port refused (invalid for it, bus-off, closed)
  uint64_t dropped = 0;               // transmit queue stayed full past retry_timeout_us
  uint64_t remapped = 0;
  uint64_t filtered = 0;  // not selected by only_sent / node / functions
  uint32_t loops_done = 0;
  uint64_t max_lateness_us = 0;  // how late a frame went out after its scheduled time
  ErrorCounts read_errors;
  bool stopped_by_error = false;
  bool stopped = false;  // the stop flag was raised
};

// Whether the options select the frame for playing.
inline bool selected(const LogFrame& f, const PlayOptions& o) {
  if (o.only_sent && f.direction != Direction::tx) return false;
  if (o.node && (f.extended || (f.id & 0x3Fu) != *o.node)) return false;
  if (!o.functions.empty() &&
      (f.extended || std::find(o.functions.begin(), o.functions.end(),
                               static_cast<uint8_t>(f.id >> 6)) == o.functions.end())) {
    return false;
  }
  return true;
}

// Applies the remap table to a standard identifier's node bits.
inline uint32_t remap_id(uint32_t id, bool extended, const std::vector<NodeRemap>& remap,
                         bool* changed = nullptr) {
  if (extended) return id;
  for (const NodeRemap& r : remap) {
    if ((id & 0x3Fu) == r.from) {
      if (changed != nullptr) *changed = true;
      return (id & ~uint32_t{0x3F}) | (r.to & 0x3Fu);
    }
  }
  return id;
}

// Sends the frames of `source` to `port` at their log times: the first frame of each pass goes
// out at once, every other at (its time - the pass's first time) / speed later. Time going
// backwards in the log starts a new time base at the frame before (no burst, no wait). Read
// errors are reported through on_error and skipped (strict: play stops).
template <hal::CanPort Port, PlayClock Clock, FrameSource Source>
PlayStats play_log(Source& source, Port& port, Clock& clock, const PlayOptions& options,
                   const std::function<void(const LogError&)>& on_error = {},
                   const std::atomic<bool>* stop = nullptr) {
  PlayStats stats;
  const double speed = options.speed > 0.0 ? options.speed : 1.0;
  LogFrame f;
  for (uint32_t pass = 0; options.loops == 0 || pass < options.loops; ++pass) {
    if (pass > 0 && !source.rewind()) break;
    bool have_base = false;
    uint64_t base_log_ns = 0;  // log time that maps to base_us
    uint64_t base_us = 0;
    uint64_t last_scheduled_us = clock.now_us();
    uint64_t last_log_ns = 0;
    bool sent_any = false;
    for (;;) {
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
        stats.stopped = true;
        return stats;
      }
      const ReadStatus st = source.next(f);
      if (st == ReadStatus::end) break;
      if (st == ReadStatus::error) {
        const LogError& e = source.error();
        stats.read_errors.add(e.kind);
        if (on_error) on_error(e);
        if (options.strict) {
          stats.stopped_by_error = true;
          return stats;
        }
        if (!e.frame_valid) continue;
      }
      if (f.error) {
        ++stats.error_frames_skipped;
        continue;
      }
      if (!selected(f, options)) {
        ++stats.filtered;
        continue;
      }
      if (!have_base || f.timestamp_ns < last_log_ns) {
        have_base = true;
        base_log_ns = f.timestamp_ns;
        base_us = last_scheduled_us;
      }
      last_log_ns = f.timestamp_ns;
      const double offset_us = static_cast<double>(f.timestamp_ns - base_log_ns) / 1000.0 / speed;
      const uint64_t due = base_us + static_cast<uint64_t>(offset_us + 0.5);
      last_scheduled_us = due;
      if (clock.now_us() < due) clock.sleep_until_us(due);
      // Interrupted while waiting for this frame's time: it is not sent.
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
        stats.stopped = true;
        return stats;
      }
      const uint64_t now = clock.now_us();
      if (now > due && now - due > stats.max_lateness_us) stats.max_lateness_us = now - due;

      hal::CanFrame c = to_can_frame(f);
      bool changed = false;
      c.id = remap_id(c.id, c.extended, options.remap, &changed);
      if (changed) ++stats.remapped;
      const uint64_t give_up = clock.now_us() + options.retry_timeout_us;
      for (;;) {
        const hal::CanStatus s = port.send(c);
        if (s == hal::CanStatus::ok) {
          ++stats.sent;
          sent_any = true;
          break;
        }
        if (s != hal::CanStatus::would_block) {
          ++stats.rejected;
          break;
        }
        const uint64_t t = clock.now_us();
        if (t >= give_up) {
          ++stats.dropped;
          break;
        }
        if (stop != nullptr && stop->load(std::memory_order_relaxed)) {
          stats.stopped = true;
          return stats;
        }
        clock.sleep_until_us(t + options.retry_interval_us);
      }
    }
    ++stats.loops_done;
    if (!sent_any && pass > 0) break;  // an empty log would loop forever
  }
  return stats;
}

}  // namespace tjc::can_log
