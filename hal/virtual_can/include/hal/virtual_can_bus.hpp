// An in-process CAN bus for tests and the SIL: any number of ports, a virtual clock, latency,
// loss, arbitration, bus occupancy and injected faults, all deterministic for a seed.
//
// The model, in the order a frame lives through it:
// 1. send() on a port validates the frame (validate_frame, the port's FD flag), then the bus draws
//    its loss (probability `loss_probability`) and latency (`latency_us` plus a uniform integer
//    jitter in [0, jitter_us]). A lost frame vanishes between the sender and the wire: send()
//    still returns ok and counts it in the sender's tx_frames (the sender cannot know), no port
//    receives it, not even by loopback, and the bus counts it in VirtualCanBusStats::frames_lost.
// 2. Otherwise it waits in the sender's transmit queue until send time + latency (its "ready"
//    time; never earlier than the sender's previous frame, so each sender's frames keep their
//    order whatever the jitter).
// 3. Whenever the bus is idle, the ready frames at the heads of the transmit queues arbitrate:
//    the lowest identifier wins as on a real bus (a standard frame beats an extended one with the
//    same 11-bit base, a data frame a remote one; two ports sending the same identifier, a
//    collision on a real bus, are broken by port creation order). Losers stay queued and, when
//    their port asks for it, get an arbitration_lost event. The winner occupies the bus for
//    frame_time_ns() (worst-case bit stuffing, interframe space included) at the configured
//    bitrates, so a frame cannot start before the previous one ends.
// 4. At the end of the frame (rounded up to the next microsecond: the delivery time) every OTHER
//    open, not bus-off port receives it, and the sender too if its loopback flag is set: a port
//    without FD that sees an FD frame counts a form error (it cannot decode the frame) instead;
//    otherwise the port's filters decide, and a full receive queue counts an overflow. The
//    receive timestamp is the delivery time.
//
// Nothing moves until the clock does: advance_to(t) runs the bus up to t, after which every frame
// delivered at or before t is receivable. Frames sent at the current time go on the bus at the
// next advance_to (advance_to(now_us()) included), so frames sent in the same instant arbitrate.
//
// Not modelled: acknowledgement (a frame with no other port attached still succeeds), error
// frames destroying a frame for everyone, retransmission, and the fault-confinement counter rules
// (counters change only by injection, by +1 on the receive counter per frame a port cannot
// decode, and by reset on recover()).
//
// Thread safety: none, by design. A bus and its ports are driven from one thread (a test or the
// SIL loop advancing the virtual clock); there are no locks, and results depend only on the
// sequence of calls and the seed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "hal/can_port.hpp"

namespace tjc::hal {

struct VirtualCanBusConfig {
  uint32_t nominal_bitrate = 1'000'000;        // bit/s; 0: an ideal bus, frames take no time
  uint32_t data_bitrate = 0;                   // FD data phase (BRS frames), bit/s; 0: nominal
  uint32_t latency_us = 0;                     // fixed delay from send() to ready for the bus
  uint32_t jitter_us = 0;                      // plus uniform [0, jitter_us]
  double loss_probability = 0.0;               // per frame, clamped to [0, 1] (NaN: 0)
  uint64_t seed = 1;                           // loss and jitter draws; same seed, same results
  uint64_t utilisation_window_us = 1'000'000;  // window of utilisation()
};

struct VirtualCanPortConfig {
  bool fd = false;        // CAN FD capable (sends FD frames; decodes them on receipt)
  bool loopback = false;  // also receive own frames (after they have been on the bus)
  bool report_arbitration_lost = false;   // queue an arbitration_lost event each time one loses
  std::size_t rx_queue_capacity = 64;     // received frames waiting for receive()
  std::size_t tx_queue_capacity = 32;     // accepted frames waiting for the bus
  std::size_t event_queue_capacity = 32;  // events waiting for poll_event(); extra ones dropped
  std::size_t max_filters = 32;           // set_filters() refuses longer lists (hardware banks)
};

struct VirtualCanBusStats {
  uint64_t frames_transmitted = 0;  // frames that went on the wire
  uint64_t frames_lost = 0;         // frames dropped by the loss model
  uint64_t arbitration_losses = 0;  // times a ready frame lost arbitration
  uint64_t busy_ns = 0;             // total time the bus was (or is being) occupied
};

class VirtualCanBus;

// One node on a VirtualCanBus; created by VirtualCanBus::create_port, owned by the bus, valid as
// long as the bus. Satisfies CanPort and RecoverableCanPort; the members after the CanPort ones
// are test controls.
class VirtualCanPort {
 public:
  VirtualCanPort(const VirtualCanPort&) = delete;
  VirtualCanPort& operator=(const VirtualCanPort&) = delete;

  // ---- CanPort (contracts in hal/can_port.hpp) ----
  CanStatus send(const CanFrame& frame);
  CanStatus receive(CanFrame& frame);
  bool set_filters(std::span<const CanFilter> filters);
  CanBusState state() const { return state_; }
  CanErrorCounters error_counters() const { return counters_; }
  bool poll_event(CanEvent& event);
  CanPortStats stats() const { return stats_; }
  bool fd_enabled() const { return config_.fd; }
  // Leave bus-off: error active, counters zero, a state_changed event. true unless closed.
  bool recover();

  // ---- Test controls ----
  // Leave the bus: queued transmissions are discarded (counted in tx_dropped), received frames and
  // events cleared; send/receive return not_open until open(). Ports start open.
  void close();
  void open();
  bool is_open() const { return open_; }
  void set_loopback(bool on) { config_.loopback = on; }
  // Put the controller in `state` with `counters` (consistent or not: tests choose), with a
  // state_changed event if the state changes. Forcing bus_off discards the queued transmissions
  // (tx_dropped) and the port neither sends nor receives until recover().
  void force_state(CanBusState state, CanErrorCounters counters);
  // An error frame of the given type seen by this port: errors + 1 and a bus_error event.
  void inject_bus_error(CanErrorType type);

  std::size_t rx_pending() const { return rx_queue_.size(); }
  std::size_t tx_pending() const { return tx_queue_.size(); }
  uint64_t events_dropped() const { return events_dropped_; }
  const VirtualCanPortConfig& config() const { return config_; }

 private:
  friend class VirtualCanBus;
  struct PendingTx {
    CanFrame frame;
    uint64_t ready_ns;
  };

  VirtualCanPort(VirtualCanBus& bus, const VirtualCanPortConfig& config);
  void push_event(CanEventKind kind, CanErrorType error, uint64_t t_us);
  void set_state(CanBusState state, uint64_t t_us);
  void discard_tx_queue();
  // The bus hands over a frame that just ended on the wire at `t_us`.
  void on_bus_frame(const CanFrame& frame, uint64_t t_us);

  VirtualCanBus* bus_;
  VirtualCanPortConfig config_;
  bool open_ = true;
  CanBusState state_ = CanBusState::error_active;
  CanErrorCounters counters_{};
  CanPortStats stats_{};
  std::vector<CanFilter> filters_;
  std::deque<PendingTx> tx_queue_;
  std::deque<CanFrame> rx_queue_;
  std::deque<CanEvent> events_;
  uint64_t events_dropped_ = 0;
  uint64_t last_ready_ns_ = 0;
};

static_assert(CanPort<VirtualCanPort>);
static_assert(RecoverableCanPort<VirtualCanPort>);

class VirtualCanBus {
 public:
  explicit VirtualCanBus(const VirtualCanBusConfig& config = {});
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;
  ~VirtualCanBus();

  // A new port attached to the bus; the reference stays valid for the bus's lifetime.
  VirtualCanPort& create_port(const VirtualCanPortConfig& config = {});
  std::size_t port_count() const { return ports_.size(); }

  // The virtual clock, microseconds from 0. advance_to runs the bus up to `t_us` (transmissions,
  // deliveries) and sets the clock; a time before now_us() is ignored: the clock never goes back.
  void advance_to(uint64_t t_us);
  void advance_by(uint64_t dt_us) { advance_to(now_us_ + dt_us); }
  uint64_t now_us() const { return now_us_; }

  // Change the latency or loss for frames sent from now on.
  void set_latency(uint32_t latency_us, uint32_t jitter_us);
  void set_loss_probability(double p);

  // Fraction of the last utilisation_window_us (or of the time since 0, if shorter) the bus was
  // occupied, in [0, 1]; 0 at time 0.
  double utilisation() const;
  VirtualCanBusStats stats() const { return stats_; }
  const VirtualCanBusConfig& config() const { return config_; }
  // Nothing waiting in any transmit queue and nothing on the wire.
  bool idle() const;

 private:
  friend class VirtualCanPort;

  // splitmix64: tiny, good enough, and the same sequence with every compiler and standard library
  // (std::uniform_int_distribution is not).
  struct Rng {
    uint64_t state;
    uint64_t next();
  };
  struct OnWire {
    CanFrame frame;
    VirtualCanPort* sender;
    uint64_t end_ns;
  };
  struct BusyInterval {
    uint64_t start_ns;
    uint64_t end_ns;
  };

  // From VirtualCanPort::send: draw loss and latency, queue the frame on `port` unless lost.
  void accept(VirtualCanPort& port, const CanFrame& frame);
  std::optional<uint64_t> next_start_ns() const;
  void start_frame(uint64_t start_ns);
  void deliver(const OnWire& w);
  void prune_history();

  VirtualCanBusConfig config_;
  Rng loss_rng_;
  Rng jitter_rng_;
  uint64_t now_us_ = 0;
  uint64_t bus_free_ns_ = 0;
  std::optional<OnWire> on_wire_;
  std::deque<BusyInterval> busy_;
  VirtualCanBusStats stats_{};
  std::vector<std::unique_ptr<VirtualCanPort>> ports_;
};

}  // namespace tjc::hal
