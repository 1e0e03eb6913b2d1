// The periodic control interrupt. A target arms its hardware timer and calls the handler from the
// ISR; the SIL's deterministic scheduler calls it from a loop. Either way the handler is a plain
// function pointer plus context: no allocation, no std::function in the interrupt path.
#pragma once

#include <concepts>
#include <cstdint>

namespace tjc::hal {

using TickHandler = void (*)(void* context);

template <class T>
concept ControlTimer = requires(T& t, TickHandler h, void* ctx, uint32_t period_us) {
  { t.start(period_us, h, ctx) } -> std::same_as<bool>;  // false: period not achievable
  { t.stop() } -> std::same_as<void>;
};

}  // namespace tjc::hal
