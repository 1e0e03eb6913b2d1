#include "commission/raw_stream.hpp"

#include <cmath>

#include "protocol/protocol.hpp"

namespace tjc::commission {

namespace p = tjc::protocol;

namespace {

struct Visitor {
  RawTick* tick;
  uint8_t* seq;
  bool* fd;
  bool* torque;
  bool* output;
  bool raw = false;
  // The telemetry (decoded separately: it may belong to the pending tick or not).
  bool telemetry = false;
  uint8_t telemetry_seq = 0;
  uint8_t telemetry_state = 0;
  void on(const p::RawTick& m, uint8_t) {
    raw = true;
    *tick = RawTick{};
    *seq = m.seq;
    *fd = m.fd;
    tick->motor_counts = m.motor_counts;
    tick->link_code = m.link_code;
    tick->tau_true_nm = tick->tau_ref_nm = std::nan("");
    if (m.fd) {
      tick->torque_code = m.torque_code;
      tick->applied_nm = m.applied_torque_nm;
      tick->command_nm = m.motor_torque_nm;
      *torque = *output = true;
    } else {
      *torque = *output = false;
    }
  }
  void on(const p::RawTickTorque& m, uint8_t) {
    if (m.seq != *seq || *fd) return;
    tick->torque_code = m.torque_code;
    tick->applied_nm = m.applied_torque_nm;
    *torque = true;
  }
  void on(const p::RawTickOutput& m, uint8_t) {
    if (m.seq != *seq || *fd) return;
    tick->command_nm = m.motor_torque_nm;
    *output = true;
  }
  void on(const p::TelemetryFast& m, uint8_t) {
    telemetry = true;
    telemetry_seq = m.seq;
    telemetry_state = static_cast<uint8_t>(m.state);
  }
};

}  // namespace

void RawTickAssembler::clear() {
  ticks_.clear();
  have_pending_ = false;
  filled_ = rejected_ = 0;
}

void RawTickAssembler::on_frame(uint32_t id, std::span<const uint8_t> data) {
  if (id > 0x7FF || p::node_of(id) != node_) return;
  const uint8_t fn = p::function_of(id);
  const bool raw = fn == p::RawTick::kFunction;
  if (!raw && fn != p::RawTickTorque::kFunction && fn != p::RawTickOutput::kFunction &&
      fn != p::TelemetryFast::kFunction) {
    return;
  }
  if (raw && have_pending_) complete_pending();
  RawTick next{};
  uint8_t seq = pending_seq_;
  bool fd = pending_fd_, torque = have_torque_, output = have_output_;
  Visitor v{raw ? &next : &pending_, raw ? &seq : &pending_seq_, raw ? &fd : &pending_fd_,
            raw ? &torque : &have_torque_, raw ? &output : &have_output_};
  if (p::decode_frame(id, data, v) != p::DecodeStatus::ok) {
    ++rejected_;
    return;
  }
  if (v.raw) {
    pending_ = next;
    pending_seq_ = seq;
    pending_fd_ = fd;
    have_torque_ = torque;
    have_output_ = output;
    have_pending_ = true;
    pending_state_known_ = false;
  }
  if (v.telemetry) {
    last_state_ = v.telemetry_state;
    // The tick's own telemetry follows its raw frames (seq: the tick counter mod 16).
    if (have_pending_ && !pending_state_known_ && (pending_seq_ & 0x0F) == v.telemetry_seq) {
      pending_.state = v.telemetry_state;
      pending_state_known_ = true;
    }
  }
}

void RawTickAssembler::flush() {
  if (have_pending_) complete_pending();
}

void RawTickAssembler::complete_pending() {
  have_pending_ = false;
  if (!pending_state_known_) pending_.state = static_cast<uint8_t>(std::max(0, last_state_));
  if (!have_torque_ || !have_output_) {
    // Half a tick: the torque or output part was lost. Interpolated like a lost tick.
    ++filled_;
    if (ticks_.empty()) return;
    RawTick t = ticks_.back();
    t.t_s = static_cast<double>(ticks_.size()) * period_s_;
    ticks_.push_back(t);
    last_seq_ = pending_seq_;
    return;
  }
  if (!ticks_.empty()) {
    const auto gap = static_cast<uint8_t>(pending_seq_ - last_seq_);
    // gap - 1 ticks were lost: linear in the counters (the motor counter wraps, its difference
    // does not), held in the state.
    const RawTick a = ticks_.back();
    for (int k = 1; k < gap; ++k) {
      const double s = static_cast<double>(k) / gap;
      RawTick t = a;
      const auto dm = static_cast<int32_t>(static_cast<uint32_t>(pending_.motor_counts) -
                                           static_cast<uint32_t>(a.motor_counts));
      t.motor_counts = static_cast<int32_t>(static_cast<uint32_t>(a.motor_counts) +
                                            static_cast<uint32_t>(std::lround(s * dm)));
      t.link_code = static_cast<uint32_t>(
          std::lround(a.link_code + s * (static_cast<double>(pending_.link_code) - a.link_code)));
      t.torque_code = static_cast<int32_t>(
          std::lround(a.torque_code + s * (pending_.torque_code - a.torque_code)));
      const auto lerp = [s](float x, float y) {
        return static_cast<float>(static_cast<double>(x) + s * static_cast<double>(y - x));
      };
      t.applied_nm = lerp(a.applied_nm, pending_.applied_nm);
      t.command_nm = lerp(a.command_nm, pending_.command_nm);
      t.t_s = static_cast<double>(ticks_.size()) * period_s_;
      ticks_.push_back(t);
      ++filled_;
    }
  }
  pending_.t_s = static_cast<double>(ticks_.size()) * period_s_;
  ticks_.push_back(pending_);
  last_seq_ = pending_seq_;
}

RecordParts split_record(const std::vector<RawTick>& ticks, size_t min_rest, size_t min_locked) {
  RecordParts r;
  const auto enabled = [](const RawTick& t) {
    return t.state == static_cast<uint8_t>(app::DriveState::enabled);
  };
  const auto off = [](const RawTick& t) {
    return t.state == static_cast<uint8_t>(app::DriveState::disabled) ||
           t.state == static_cast<uint8_t>(app::DriveState::ready);
  };
  // Runs of one kind: [begin, end).
  size_t best_rest_a = 0, best_rest_n = 0, locked_a = 0, locked_n = 0;
  bool seen_enabled = false;
  for (size_t i = 0; i < ticks.size();) {
    size_t j = i;
    if (enabled(ticks[i])) {
      while (j < ticks.size() && enabled(ticks[j])) ++j;
      seen_enabled = true;
      if (j - i >= min_locked) {
        locked_a = i;
        locked_n = j - i;
      }
    } else if (off(ticks[i])) {
      while (j < ticks.size() && off(ticks[j])) ++j;
      if (!seen_enabled && j - i > best_rest_n) {
        best_rest_a = i;
        best_rest_n = j - i;
      }
    } else {
      ++j;
    }
    i = j;
  }
  if (best_rest_n < min_rest) {
    r.problem = "no rest record (" + std::to_string(min_rest) +
                " ticks with the drive off before the first enabled tick)";
    return r;
  }
  if (locked_n == 0) {
    r.problem = "no locked record (" + std::to_string(min_locked) +
                " consecutive ticks with the drive enabled)";
    return r;
  }
  const auto at = [&](size_t a, size_t n) {
    std::vector<RawTick> v(ticks.begin() + static_cast<long>(a),
                           ticks.begin() + static_cast<long>(a + n));
    const double t0 = v.front().t_s;
    for (RawTick& t : v) t.t_s -= t0;
    return v;
  };
  r.rest = at(best_rest_a, best_rest_n);
  r.locked = at(locked_a, locked_n);
  return r;
}

Multisine locked_excitation(double peak_nm) {
  return make_multisine(3, 100, 30, 1.0, peak_nm);
}

Multisine free_excitation(double peak_nm) {
  return make_multisine(2, 20, 12, 1.0, peak_nm);
}

Identification identify_locked(const std::vector<RawTick>& rest, const std::vector<RawTick>& locked,
                               const SensorScales& scales, const FreeFit* free) {
  const RestFit rf = fit_rest(to_signals(rest, scales));
  const LockedFit lf =
      fit_locked(to_signals(locked, scales), rf.offset_nm.value, locked_excitation(1.0));
  return combine(rf, lf, free, scales);
}

}  // namespace tjc::commission
