// Parameters a command changes for an experiment (calibrate's pulse, identify's fit) and changes
// back whatever happens after: restore() (or the destructor) disables the drive first (a write is
// refused while it is on), waits for the link to come to rest, clears a latched fault (its damp
// reaction holds the drive on, and the writes would be refused), then writes the saved values,
// last first.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <vector>

#include "joint_client.hpp"

namespace tjc::jointctl {

class TemporaryParams {
 public:
  TemporaryParams(client::JointClient& c, uint8_t node, const char* who)
      : c_(c), node_(node), who_(who) {}
  TemporaryParams(const TemporaryParams&) = delete;
  TemporaryParams& operator=(const TemporaryParams&) = delete;
  ~TemporaryParams() { restore(); }

  client::Status set(const char* name, uint32_t bits) {
    const protocol::ParamInfo* info = client::JointClient::find_param(name);
    if (info == nullptr) {
      return client::ClientError{client::ErrorCode::invalid_argument,
                                 std::string("no parameter ") + name};
    }
    const auto old = c_.get_param(node_, info->id);
    if (!old) return old.error();
    saved_.emplace_back(info->id, old->bits);
    const auto v = c_.set_param(node_, info->id, bits);
    if (!v) return v.error();
    return client::Done{};
  }
  // The changes stay: nothing is restored.
  void keep() { saved_.clear(); }
  bool restore() {
    if (saved_.empty()) return true;
    // In fault the drive is off already and a disable is refused: the writes say what matters.
    (void)c_.disable(node_);
    // The writes wait (at most 5 s) until the link is at rest: a parameter write re-zeroes the
    // firmware's spring model against the sensor, and a zero taken while the link still swings
    // is off by its damping torque, which the drift rule (deflection_drift_nm) reports as a
    // deflection_mismatch half a second later.
    const uint64_t give_up = c_.bus().now_us() + 5'000'000;
    uint64_t still_since = c_.bus().now_us();
    while (c_.bus().now_us() < give_up && c_.bus().now_us() - still_since < 100'000) {
      c_.listen(5'000);
      const client::JointView& v = c_.view(node_);
      if (v.fast && std::fabs(static_cast<double>(v.fast->link_velocity_rad_s)) > 0.02)
        still_since = c_.bus().now_us();
    }
    if (const client::JointView& v = c_.view(node_);
        v.fast && v.fast->state == protocol::State::fault) {
      const uint16_t faults =
          v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
      if (c_.clear_faults(node_)) {
        std::printf("%s: node %u's fault (%s) cleared to restore its parameters\n", who_, node_,
                    client::fault_names(faults).c_str());
      }
    }
    bool ok = true;
    for (auto it = saved_.rbegin(); it != saved_.rend(); ++it) {
      if (const auto v = c_.set_param(node_, it->first, it->second); !v) {
        ok = false;
        std::fprintf(stderr, "jointctl: %s: could not restore parameter %u: %s\n", who_, it->first,
                     v.error().message.c_str());
      }
    }
    saved_.clear();
    return ok;
  }

 private:
  client::JointClient& c_;
  uint8_t node_;
  const char* who_;
  std::vector<std::pair<uint16_t, uint32_t>> saved_;
};

}  // namespace tjc::jointctl
