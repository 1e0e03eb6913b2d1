// A parameter write handed from the control tick to the context that prepares it (the main loop:
// Joint::background()) and back. The tick writes the request and then marks it requested; the
// preparing side writes the prepared result and its status and then marks it prepared; the tick
// reads both and sets the mailbox idle again. One write at a time: the tick hands over the next
// only after it took the answer.
#pragma once

#include <atomic>
#include <cstdint>

#include "app/context_order.hpp"
#include "protocol/protocol.hpp"

namespace tjc::app {

template <typename Request, typename Prepared>
class ParamWriteMailbox {
 public:
  enum class State : uint8_t { idle, requested, prepared };

  // The tick's side.
  State state() const noexcept { return load_acquire(state_); }
  void request(const Request& r) noexcept {
    request_ = r;
    store_release(state_, State::requested);
  }
  // The answer taken (or, from configure(), a write waiting is to be prepared again).
  void clear() noexcept { state_.store(State::idle, std::memory_order_relaxed); }
  protocol::ParamStatus status() const noexcept { return status_; }
  // Also configure()'s scratch, in the context that configures (no write is prepared then).
  Prepared& prepared() noexcept { return prepared_; }

  // The preparing side: `prepare(request, prepared)` returns the write's status. Returns at once
  // when nothing is requested.
  template <typename Prepare>
  void serve(Prepare&& prepare) noexcept {
    if (load_acquire(state_) != State::requested) return;
    status_ = prepare(request_, prepared_);
    store_release(state_, State::prepared);
  }

 private:
  // The large members first: no holes after the one-byte ones.
  Request request_{};
  Prepared prepared_{};
  std::atomic<State> state_{State::idle};
  protocol::ParamStatus status_ = protocol::ParamStatus::ok;
};

}  // namespace tjc::app
