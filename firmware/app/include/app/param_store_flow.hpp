// The main loop's side of store_parameters, for every target (the board, the SIL): when a store
// may run, and the watchdog around it. HAL-generic: a ParamPersistence over any hal::SectorFlash,
// any joint and endpoint, and a watchdog with the StoreWatchdog calls.
//
// A store erases a flash sector, which on the single-bank F405 stalls the CPU, the control tick
// included, for up to 2 s: the drive must be off and stay off. The order (docs/FIRMWARE.md,
// "Parameter storage"):
//  1. The endpoint accepts the store_parameters write and from then on refuses every enable
//     (error_report refused, CanEndpoint::store_pending).
//  2. service() takes the request and waits until a tick has run since: that tick took everything
//     queued before the request, so an enable queued in the same receive pass is applied now,
//     not in the tick just before the erase, and nothing queued behind it can enable.
//  3. The drive state is checked (store_allowed): drive on -> refused, nothing erased.
//  4. The watchdog is widened to the flash's worst case (store_supervision_ms), the joint's timing
//     checks are suspended, the record is saved, and both are restored on every path.
//  5. The host is answered and enables pass again.
#pragma once

#include <concepts>
#include <cstdint>

#include "app/endpoint_parameters.hpp"
#include "app/joint.hpp"
#include "app/param_persistence.hpp"
#include "protocol/protocol.hpp"
#include "storage/param_record.hpp"
#include "storage/param_store.hpp"

namespace tjc::app {

// A store runs only with the drive off (disabled or ready). Every target keeps the rule, so a host
// sees the same answer (refused) from the SIL as from a board.
constexpr bool store_allowed(DriveState s) noexcept {
  return s == DriveState::disabled || s == DriveState::ready;
}

// The flash's worst case for one store, from the part's datasheet (maxima over voltage and
// temperature, not typical values).
struct StoreTiming {
  uint32_t erase_max_ms = 0;    // one bank sector
  uint32_t program_max_us = 0;  // one word
};

// Words one store programs: the whole record of every persistent parameter.
inline constexpr uint32_t kStoreRecordWords =
    storage::record::record_bytes(static_cast<uint32_t>(kPersistentParameterCount)) /
    hal::kFlashWordBytes;

// Watchdog time a store needs: the worst erase and every word at its maximum, +50 %, +50 ms for
// what is not in the datasheet's figures (the blank check and verify reads over the record, the
// CRCs, the watchdog's own register update of a few LSI periods).
constexpr uint32_t store_supervision_ms(StoreTiming t,
                                        uint32_t words = kStoreRecordWords) noexcept {
  const uint64_t busy_us = uint64_t{t.erase_max_ms} * 1000u + uint64_t{words} * t.program_max_us;
  return static_cast<uint32_t>((busy_us * 3u / 2u + 999u) / 1000u) + 50u;
}

// What the flow needs of a watchdog. widen_to_at_least_ms: a timeout counting from now that is
// at least `ms` however fast the watchdog's clock runs (false: it may not have changed);
// restore_run_timeout: back to the running one.
template <class W>
concept StoreWatchdog = requires(W& w, uint32_t ms) {
  { w.widen_to_at_least_ms(ms) } -> std::same_as<bool>;
  { w.restore_run_timeout() } -> std::same_as<bool>;
};

// A target without a watchdog (the SIL, whose flash does not stall): nothing to widen.
struct NoWatchdog {
  bool widen_to_at_least_ms(uint32_t) noexcept { return true; }
  bool restore_run_timeout() noexcept { return true; }
};

enum class StoreOutcome : uint8_t {
  stored,                // the record is written and verified
  flash_failed,          // the store failed (StoreReport::store says where): the old record stays
  drive_on,              // refused: the drive was not off after the queue drained
  watchdog_not_widened,  // not erased: the watchdog could not be given the erase's time
  no_tick,               // refused: no tick ran to drain the command queue (joint not running)
};

constexpr const char* to_string(StoreOutcome o) noexcept {
  switch (o) {
    case StoreOutcome::stored:
      return "stored";
    case StoreOutcome::flash_failed:
      return "flash_failed";
    case StoreOutcome::drive_on:
      return "drive_on";
    case StoreOutcome::watchdog_not_widened:
      return "watchdog_not_widened";
    case StoreOutcome::no_tick:
      return "no_tick";
  }
  return "unknown";
}

struct StoreReport {
  StoreOutcome outcome = StoreOutcome::no_tick;
  storage::StoreResult store{};   // stored / flash_failed: what the store did
  uint32_t watchdog_ms = 0;       // the timeout asked for the erase (0: not widened)
  bool watchdog_restored = true;  // false: the running timeout could not be set back
  // What the host's store_parameters write is answered.
  constexpr protocol::ParamStatus answer() const noexcept {
    switch (outcome) {
      case StoreOutcome::stored:
        return protocol::ParamStatus::ok;
      case StoreOutcome::flash_failed:
      case StoreOutcome::watchdog_not_widened:
        return protocol::ParamStatus::storage_error;
      case StoreOutcome::drive_on:
      case StoreOutcome::no_tick:
        break;
    }
    return protocol::ParamStatus::refused;
  }
};

template <class Persistence, StoreWatchdog Watchdog>
class ParamStoreFlow {
 public:
  // Passes (service() calls) a request waits for a tick before it is refused (no_tick). On the
  // board every pass follows a tick, so only a joint that does not tick gets there.
  static constexpr uint32_t kDrainPassLimit = 16;

  ParamStoreFlow(Persistence& persistence, Watchdog& watchdog, StoreTiming timing) noexcept
      : persistence_(persistence),
        watchdog_(watchdog),
        supervision_ms_(store_supervision_ms(timing)) {}

  // Once per main-loop pass, after the endpoint's service_rx: steps 2-5 above. True when a
  // request was answered in this pass (last() says how).
  template <class Endpoint, class JointT>
  bool service(Endpoint& endpoint, JointT& joint) noexcept {
    if (!waiting_) {
      if (!endpoint.take_store_request()) return false;
      waiting_ = true;
      mark_tick_ = joint.telemetry().tick;
      passes_ = 0;
      return false;
    }
    if (joint.telemetry().tick == mark_tick_) {
      if (++passes_ < kDrainPassLimit) return false;
      last_ = StoreReport{};
      last_.outcome = StoreOutcome::no_tick;
    } else {
      last_ = store_now(joint, endpoint.parameters());
    }
    waiting_ = false;
    endpoint.complete_store(last_.answer());
    return true;
  }

  // Steps 3-4: one store now. The caller sees to it that nothing queued can enable the drive
  // (service() does; before the control tick starts nothing is applied at all). `endpoint`:
  // CanEndpoint::parameters().
  template <class JointT>
  StoreReport store_now(JointT& joint, const CanEndpointConfig& endpoint) noexcept {
    StoreReport r;
    if (!store_allowed(joint.state())) {
      r.outcome = StoreOutcome::drive_on;
      return r;  // the watchdog was not touched
    }
    r.watchdog_ms = supervision_ms_;
    if (!watchdog_.widen_to_at_least_ms(supervision_ms_)) {
      r.outcome = StoreOutcome::watchdog_not_widened;
      r.watchdog_restored = watchdog_.restore_run_timeout();
      return r;
    }
    // The stall is no overrun and no late tick; what the sensors moved meanwhile shows up as one
    // tick's increment (the drive is off: a joint at rest has not moved).
    joint.suspend_timing_checks();
    r.store = persistence_.save(joint.config(), endpoint);
    joint.resume_timing_checks();
    r.watchdog_restored = watchdog_.restore_run_timeout();
    r.outcome = r.store.ok() ? StoreOutcome::stored : StoreOutcome::flash_failed;
    return r;
  }

  const StoreReport& last() const noexcept { return last_; }
  // A request taken and not answered yet.
  bool waiting() const noexcept { return waiting_; }
  uint32_t supervision_ms() const noexcept { return supervision_ms_; }

 private:
  Persistence& persistence_;
  Watchdog& watchdog_;
  uint32_t supervision_ms_;
  StoreReport last_{};
  uint32_t mark_tick_ = 0;
  uint32_t passes_ = 0;
  bool waiting_ = false;
};

}  // namespace tjc::app
