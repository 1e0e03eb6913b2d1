// The virtual CAN bus: ports' queues, the arbitration / occupancy loop driven by the virtual
// clock, and the loss and jitter draws. The model is described in hal/virtual_can_bus.hpp.
#include "hal/virtual_can_bus.hpp"

#include <algorithm>
#include <cmath>

#include "hal/can_frame_time.hpp"

namespace tjc::hal {

namespace {

constexpr uint64_t kNsPerUs = 1000;

uint64_t ceil_div(uint64_t a, uint64_t b) {
  return (a + b - 1) / b;
}

double clamp_probability(double p) {
  if (std::isnan(p)) return 0.0;
  return std::clamp(p, 0.0, 1.0);
}

// Lower wins: the bits on the wire in arbitration order, dominant (0) first.
// base ID (11) | RTR or SRR | IDE | ID extension (18) | RTR of an extended frame.
uint64_t arbitration_key(const CanFrame& f) {
  if (!f.extended) {
    return (uint64_t{f.id} << 21) | (uint64_t{f.remote} << 20);
  }
  const uint64_t base = f.id >> 18;
  const uint64_t extension = f.id & 0x3FFFFu;
  return (base << 21) | (uint64_t{1} << 20) | (uint64_t{1} << 19) | (extension << 1) |
         uint64_t{f.remote};
}

}  // namespace

// ---- VirtualCanPort ----------------------------------------------------------------------------

VirtualCanPort::VirtualCanPort(VirtualCanBus& bus, const VirtualCanPortConfig& config)
    : bus_(&bus), config_(config) {}

CanStatus VirtualCanPort::send(const CanFrame& frame) {
  if (!open_) return CanStatus::not_open;
  if (state_ == CanBusState::bus_off) return CanStatus::bus_off;
  if (const CanStatus s = validate_frame(frame, config_.fd); s != CanStatus::ok) return s;
  if (tx_queue_.size() >= config_.tx_queue_capacity) return CanStatus::would_block;
  ++stats_.tx_frames;
  bus_->accept(*this, frame);
  return CanStatus::ok;
}

CanStatus VirtualCanPort::receive(CanFrame& frame) {
  if (!open_) return CanStatus::not_open;
  if (rx_queue_.empty()) return CanStatus::would_block;
  frame = rx_queue_.front();
  rx_queue_.pop_front();
  return CanStatus::ok;
}

bool VirtualCanPort::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > config_.max_filters) return false;
  if (!std::all_of(filters.begin(), filters.end(), valid_filter)) return false;
  filters_.assign(filters.begin(), filters.end());
  return true;
}

bool VirtualCanPort::poll_event(CanEvent& event) {
  if (events_.empty()) return false;
  event = events_.front();
  events_.pop_front();
  return true;
}

bool VirtualCanPort::recover() {
  if (!open_) return false;
  if (state_ != CanBusState::bus_off) return true;
  counters_ = {};
  set_state(CanBusState::error_active, bus_->now_us());
  return true;
}

void VirtualCanPort::close() {
  discard_tx_queue();
  rx_queue_.clear();
  events_.clear();
  open_ = false;
}

void VirtualCanPort::open() {
  open_ = true;
}

void VirtualCanPort::force_state(CanBusState state, CanErrorCounters counters) {
  counters_ = counters;
  set_state(state, bus_->now_us());
}

void VirtualCanPort::inject_bus_error(CanErrorType type) {
  ++stats_.errors;
  push_event(CanEventKind::bus_error, type, bus_->now_us());
}

void VirtualCanPort::push_event(CanEventKind kind, CanErrorType error, uint64_t t_us) {
  if (kind == CanEventKind::rx_overflow && !events_.empty() &&
      events_.back().kind == CanEventKind::rx_overflow) {
    ++events_.back().count;  // one event per overflow episode, however many frames it cost
    return;
  }
  if (events_.size() >= config_.event_queue_capacity) {
    ++events_dropped_;
    return;
  }
  events_.push_back(CanEvent{.kind = kind,
                             .error = error,
                             .state = state_,
                             .counters = counters_,
                             .count = 1,
                             .timestamp_us = t_us});
}

void VirtualCanPort::set_state(CanBusState state, uint64_t t_us) {
  if (state == CanBusState::bus_off) discard_tx_queue();
  if (state == state_) return;
  state_ = state;
  push_event(CanEventKind::state_changed, CanErrorType::none, t_us);
}

void VirtualCanPort::discard_tx_queue() {
  stats_.tx_dropped += tx_queue_.size();
  tx_queue_.clear();
}

void VirtualCanPort::on_bus_frame(const CanFrame& frame, uint64_t t_us) {
  if (!open_ || state_ == CanBusState::bus_off) return;
  if (frame.fd && !config_.fd) {
    // A classic controller cannot decode an FD frame: it sees a form error.
    ++stats_.errors;
    if (counters_.rx < UINT16_MAX) ++counters_.rx;
    push_event(CanEventKind::bus_error, CanErrorType::form, t_us);
    const CanBusState implied = state_from_counters(counters_);
    if (implied > state_) set_state(implied, t_us);  // escalate only: forced states stick
    return;
  }
  if (!filters_accept(filters_, frame)) return;
  if (rx_queue_.size() >= config_.rx_queue_capacity) {
    ++stats_.rx_dropped;
    push_event(CanEventKind::rx_overflow, CanErrorType::none, t_us);
    return;
  }
  rx_queue_.push_back(frame);
  rx_queue_.back().timestamp_us = t_us;
  ++stats_.rx_frames;
}

// ---- VirtualCanBus -----------------------------------------------------------------------------

uint64_t VirtualCanBus::Rng::next() {
  uint64_t z = (state += 0x9E37'79B9'7F4A'7C15u);
  z = (z ^ (z >> 30)) * 0xBF58'476D'1CE4'E5B9u;
  z = (z ^ (z >> 27)) * 0x94D0'49BB'1331'11EBu;
  return z ^ (z >> 31);
}

VirtualCanBus::VirtualCanBus(const VirtualCanBusConfig& config)
    : config_(config), loss_rng_{config.seed}, jitter_rng_{config.seed ^ 0xD1B5'4A32'D192'ED03u} {
  config_.loss_probability = clamp_probability(config.loss_probability);
}

VirtualCanBus::~VirtualCanBus() = default;

VirtualCanPort& VirtualCanBus::create_port(const VirtualCanPortConfig& config) {
  ports_.push_back(std::unique_ptr<VirtualCanPort>(new VirtualCanPort(*this, config)));
  return *ports_.back();
}

void VirtualCanBus::set_latency(uint32_t latency_us, uint32_t jitter_us) {
  config_.latency_us = latency_us;
  config_.jitter_us = jitter_us;
}

void VirtualCanBus::set_loss_probability(double p) {
  config_.loss_probability = clamp_probability(p);
}

void VirtualCanBus::accept(VirtualCanPort& port, const CanFrame& frame) {
  // One draw from each stream per accepted frame, whatever the settings: frame k's fate depends
  // only on the seed and k, and raising the loss probability only adds losses.
  const uint64_t jitter_draw = jitter_rng_.next();
  const double loss_draw = static_cast<double>(loss_rng_.next() >> 11) * 0x1.0p-53;
  if (loss_draw < config_.loss_probability) {
    ++stats_.frames_lost;
    return;
  }
  const uint64_t delay_us =
      uint64_t{config_.latency_us} + jitter_draw % (uint64_t{config_.jitter_us} + 1);
  const uint64_t ready_ns = std::max((now_us_ + delay_us) * kNsPerUs, port.last_ready_ns_);
  port.last_ready_ns_ = ready_ns;
  port.tx_queue_.push_back(VirtualCanPort::PendingTx{frame, ready_ns});
}

std::optional<uint64_t> VirtualCanBus::next_start_ns() const {
  std::optional<uint64_t> earliest;
  for (const auto& p : ports_) {
    if (p->tx_queue_.empty()) continue;
    const uint64_t ready = p->tx_queue_.front().ready_ns;
    if (!earliest || ready < *earliest) earliest = ready;
  }
  if (!earliest) return std::nullopt;
  return std::max(*earliest, bus_free_ns_);
}

void VirtualCanBus::start_frame(uint64_t start_ns) {
  VirtualCanPort* winner = nullptr;
  uint64_t winner_key = 0;
  for (const auto& p : ports_) {
    if (p->tx_queue_.empty() || p->tx_queue_.front().ready_ns > start_ns) continue;
    const uint64_t key = arbitration_key(p->tx_queue_.front().frame);
    if (winner == nullptr || key < winner_key) {
      winner = p.get();
      winner_key = key;
    }
  }
  const uint64_t start_us = ceil_div(start_ns, kNsPerUs);
  for (const auto& p : ports_) {
    if (p.get() == winner || p->tx_queue_.empty() || p->tx_queue_.front().ready_ns > start_ns) {
      continue;
    }
    ++stats_.arbitration_losses;
    if (p->config_.report_arbitration_lost) {
      p->push_event(CanEventKind::arbitration_lost, CanErrorType::none, start_us);
    }
  }
  const CanFrame frame = winner->tx_queue_.front().frame;
  winner->tx_queue_.pop_front();
  const uint64_t duration_ns = frame_time_ns(frame, config_.nominal_bitrate, config_.data_bitrate);
  const uint64_t end_ns = start_ns + duration_ns;
  on_wire_ = OnWire{frame, winner, end_ns};
  bus_free_ns_ = end_ns;
  if (duration_ns > 0) busy_.push_back(BusyInterval{start_ns, end_ns});
  stats_.busy_ns += duration_ns;
  ++stats_.frames_transmitted;
}

void VirtualCanBus::deliver(const OnWire& w) {
  const uint64_t t_us = ceil_div(w.end_ns, kNsPerUs);
  for (const auto& p : ports_) {
    if (p.get() == w.sender && !p->config_.loopback) continue;
    p->on_bus_frame(w.frame, t_us);
  }
}

void VirtualCanBus::advance_to(uint64_t t_us) {
  if (t_us < now_us_) return;
  const uint64_t t_ns = t_us * kNsPerUs;
  for (;;) {
    if (on_wire_) {
      if (on_wire_->end_ns > t_ns) break;  // still on the wire at t
      const OnWire w = *on_wire_;
      on_wire_.reset();
      deliver(w);
    }
    const std::optional<uint64_t> start = next_start_ns();
    if (!start || *start > t_ns) break;
    start_frame(*start);
  }
  now_us_ = t_us;
  prune_history();
}

void VirtualCanBus::prune_history() {
  const uint64_t now_ns = now_us_ * kNsPerUs;
  const uint64_t window_ns = config_.utilisation_window_us * kNsPerUs;
  const uint64_t from_ns = now_ns > window_ns ? now_ns - window_ns : 0;
  while (!busy_.empty() && busy_.front().end_ns <= from_ns) busy_.pop_front();
}

double VirtualCanBus::utilisation() const {
  const uint64_t now_ns = now_us_ * kNsPerUs;
  const uint64_t window_ns = config_.utilisation_window_us * kNsPerUs;
  const uint64_t from_ns = now_ns > window_ns ? now_ns - window_ns : 0;
  if (now_ns == from_ns) return 0.0;
  uint64_t busy_ns = 0;
  for (const BusyInterval& b : busy_) {
    const uint64_t lo = std::max(b.start_ns, from_ns);
    const uint64_t hi = std::min(b.end_ns, now_ns);
    if (hi > lo) busy_ns += hi - lo;
  }
  return static_cast<double>(busy_ns) / static_cast<double>(now_ns - from_ns);
}

bool VirtualCanBus::idle() const {
  if (on_wire_) return false;
  return std::all_of(ports_.begin(), ports_.end(),
                     [](const auto& p) { return p->tx_queue_.empty(); });
}

}  // namespace tjc::hal
