// A simulated joint board on a CAN bus: the SIL plant, the firmware's Joint application and its
// CanEndpoint, stepped once per control period in the order a board runs them. What
// `joint_sil --can` runs per node, and what jointctl --sil and the host-library tests talk to.
#pragma once

#include <cstdint>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "hal/can_port.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::sil {

template <hal::CanPort Port>
class SilBoard {
 public:
  using JointApp = app::Joint<sim::SilJoint::Hal, float>;
  using Endpoint = app::CanEndpoint<Port, JointApp>;

  // Precondition: `config` passed validate(). The node's noise seed is config.seed + node, so
  // several joints on one bus do not see the same sensor noise.
  SilBoard(const SilConfig& config, control::Compensation compensation, Port& port,
           const app::CanEndpointConfig& endpoint, bool link_locked = false)
      : sim_(params(config, endpoint.node, link_locked)),
        joint_(sim_.hal),
        endpoint_(port, joint_, endpoint) {
    configure_error_ = joint_.configure(joint_config_for(config, compensation));
  }
  SilBoard(const SilBoard&) = delete;
  SilBoard& operator=(const SilBoard&) = delete;

  // One control period at `now_us`: received frames, the tick, telemetry out, then physics.
  void step(uint64_t now_us) {
    endpoint_.service_rx(now_us);
    joint_.tick();
    endpoint_.publish(joint_.telemetry());
    sim_.advance();
  }

  control::ConfigError configure_error() const { return configure_error_; }
  JointApp& joint() { return joint_; }
  Endpoint& endpoint() { return endpoint_; }
  sim::SilJoint& sim() { return sim_; }

 private:
  static sim::SilJointParams params(const SilConfig& config, uint8_t node, bool link_locked) {
    sim::SilJointParams p = sil_joint_params(config, link_locked);
    p.seed = config.seed + node;
    return p;
  }

  sim::SilJoint sim_;
  JointApp joint_;
  Endpoint endpoint_;
  control::ConfigError configure_error_{};
};

}  // namespace tjc::sil
