// A simulated joint board on a CAN bus: the SIL plant, the firmware's Joint application and its
// CanEndpoint, stepped once per control period in the order a board runs them. What
// `joint_sil --can` runs per node, and what jointctl --sil and the host-library tests talk to.
// With a parameter store (a FileFlash: `--param-store FILE`) the board boots as the MCU does: the
// stored parameters over the defaults, storage_available, and store_parameters carried out in
// step() by the board's own flow (app::ParamStoreFlow: enables refused while a store is pending,
// the queue drained by a tick, refused while the drive is on; no watchdog here).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "app/param_persistence.hpp"
#include "app/param_store_flow.hpp"
#include "hal/can_port.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"
#include "sim_hal/file_flash.hpp"
#include "sim_hal/sil_joint_hal.hpp"

namespace tjc::sil {

template <hal::CanPort Port>
class SilBoard {
 public:
  using JointApp = app::Joint<sim::SilJoint::Hal, float>;
  using Endpoint = app::CanEndpoint<Port, JointApp>;

  // Precondition: `config` passed validate(). The node's noise seed is config.seed + node, so
  // several joints on one bus do not see the same sensor noise.
  // `param_store` (may be null; must outlive the board): banks A and B in its sectors 0 and 1.
  SilBoard(const SilConfig& config, control::Compensation compensation, Port& port,
           const app::CanEndpointConfig& endpoint, bool link_locked = false,
           sim::FileFlash* param_store = nullptr)
      : sim_(params(config, endpoint.node, link_locked)),
        persistence_(param_store != nullptr
                         ? std::optional<Persistence>(std::in_place, *param_store, kBanks)
                         : std::nullopt),
        boot_(boot(config, compensation, endpoint, persistence_)),
        store_flow_(persistence_ ? std::optional<StoreFlow>(std::in_place, *persistence_,
                                                            no_watchdog_, StoreTiming{})
                                 : std::nullopt),
        joint_(sim_.hal),
        endpoint_(port, joint_, boot_.endpoint) {
    configure_error_ = joint_.configure(boot_.joint);
    if (persistence_) endpoint_.set_param_load_status(boot_.load.status);
  }
  SilBoard(const SilBoard&) = delete;
  SilBoard& operator=(const SilBoard&) = delete;

  // One control period at `now_us`: received frames, the tick, telemetry out, then physics.
  void step(uint64_t now_us) {
    endpoint_.service_rx(now_us);
    joint_.tick();
    endpoint_.publish(joint_.telemetry());
    joint_.background();  // the main loop's share of a parameter write
    if (store_flow_) store_flow_->service(endpoint_, joint_);
    sim_.advance();
  }

  control::ConfigError configure_error() const { return configure_error_; }
  bool has_param_store() const { return persistence_.has_value(); }
  // What the boot found in the parameter store (no_storage without one).
  const app::PersistenceLoad& param_load() const { return boot_.load; }
  // The last store_parameters request's outcome (null without a store).
  const app::StoreReport* last_store() const {
    return store_flow_ ? &store_flow_->last() : nullptr;
  }
  JointApp& joint() { return joint_; }
  Endpoint& endpoint() { return endpoint_; }
  sim::SilJoint& sim() { return sim_; }

 private:
  using Persistence = app::ParamPersistence<sim::FileFlash>;
  using StoreFlow = app::ParamStoreFlow<Persistence, app::NoWatchdog>;
  using StoreTiming = app::StoreTiming;
  static constexpr storage::ParamStoreConfig kBanks{.bank_a_sector = 0, .bank_b_sector = 1};
  struct Boot {
    app::JointConfig joint;
    app::CanEndpointConfig endpoint;
    app::PersistenceLoad load;
  };
  static Boot boot(const SilConfig& config, control::Compensation compensation,
                   const app::CanEndpointConfig& endpoint,
                   std::optional<Persistence>& persistence) {
    Boot b{joint_config_for(config, compensation), endpoint, {}};
    b.load.status = app::ParamLoadStatus::no_storage;
    if (persistence) {
      b.endpoint.storage_available = true;
      b.load = persistence->load(b.joint, b.endpoint);
    }
    return b;
  }

  static sim::SilJointParams params(const SilConfig& config, uint8_t node, bool link_locked) {
    sim::SilJointParams p = sil_joint_params(config, link_locked);
    p.seed = config.seed + node;
    return p;
  }

  sim::SilJoint sim_;
  std::optional<Persistence> persistence_;
  app::NoWatchdog no_watchdog_;
  Boot boot_;
  std::optional<StoreFlow> store_flow_;
  JointApp joint_;
  Endpoint endpoint_;
  control::ConfigError configure_error_{};
};

// One line for the console: "params: loaded bank A seq 3", "params: no record (defaults)", ...
inline std::string describe(const app::PersistenceLoad& l) {
  const auto bank_errors = [&] {
    return std::string("bank A ") + storage::to_string(l.store.bank_a) + ", bank B " +
           storage::to_string(l.store.bank_b);
  };
  switch (l.status) {
    case app::ParamLoadStatus::loaded:
      return std::string("params: loaded bank ") + storage::to_string(l.store.bank) + " seq " +
             std::to_string(l.store.sequence) + " (" + std::to_string(l.store.applied) +
             " applied, " + std::to_string(l.store.missing) + " defaults, " +
             std::to_string(l.store.unknown) + " unknown)";
    case app::ParamLoadStatus::no_record:
      return "params: no record (defaults)";
    case app::ParamLoadStatus::no_valid_record:
      return "params: no valid record (defaults): " + bank_errors();
    case app::ParamLoadStatus::bad_config:
      return "params: bad bank configuration (defaults)";
    case app::ParamLoadStatus::rejected:
      return l.rejected_id != 0
                 ? "params: rejected (defaults): stored value of parameter " +
                       std::to_string(l.rejected_id) + " refused"
                 : std::string("params: rejected (defaults): the stored configuration fails ") +
                       (l.config_error.field != nullptr ? l.config_error.field : "validation");
    case app::ParamLoadStatus::no_storage:
      return "params: no storage (defaults)";
  }
  return "params: unknown";
}

}  // namespace tjc::sil
