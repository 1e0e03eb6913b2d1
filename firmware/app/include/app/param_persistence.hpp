// The parameter store hooked into the application: which parameters persist (every writable
// parameter of the protocol spec but store_parameters), how they load into the JointConfig and
// the CanEndpointConfig at boot, and the main loop's side of store_parameters.
//
// Boot (before the joint and the endpoint are constructed/configured):
//   ParamPersistence<Flash> persistence(flash, {bank sectors});
//   JointConfig joint = defaults;  CanEndpointConfig endpoint = defaults;
//   const PersistenceLoad load = persistence.load(joint, endpoint);  // defaults kept unless ok
//   joint_app.configure(joint); CanEndpoint ep(port, joint_app, endpoint);
//   ep.set_param_load_status(load.status);
// Main loop:  persistence.service(ep, joint_app);  // take_store_request -> save -> complete_store
//
// All or nothing: a record is applied only if every stored value passes the spec's checks (type
// and range) and the resulting configuration validates; otherwise the defaults stay and the status
// says rejected. Parameters the record lacks keep their defaults (adding parameters needs no new
// schema). Threading: service() reads the joint's configuration from the main loop; the tick only
// changes it on a parameter write with the drive off (the host is not writing while it stores).
//
// Schema (kParamSchemaVersion, in every record): bump it when a stored id changes its meaning,
// unit or type, or is removed, and teach migrate_parameter() to map the older schema's entries
// (rewrite id/value, or drop). A record from a newer schema is refused (defaults, status
// no_valid_record) and left in flash, so going back to the newer firmware finds it again.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "app/can_endpoint.hpp"
#include "app/joint_config.hpp"
#include "app/joint_parameters.hpp"
#include "protocol/protocol.hpp"
#include "storage/param_store.hpp"

namespace tjc::app {

// Schema 1: the parameter set of protocol 1.0 as of this firmware (ids 1..6, 16..28, 32..36,
// 48..52, 64..73, 80..89).
inline constexpr uint16_t kParamSchemaVersion = 1;

// Older schemas' entries mapped to this firmware's meaning (storage::MigrateFn). There is no older
// schema yet: entries are taken as they are.
inline bool migrate_parameter(uint16_t record_schema, storage::ParamEntry& entry) {
  (void)record_schema;
  (void)entry;
  return true;
}

namespace persistence_detail {

constexpr bool persistent(const protocol::ParamInfo& p) {
  return p.writable && p.id != static_cast<uint16_t>(protocol::ParamId::store_parameters);
}
constexpr std::size_t count_persistent() {
  std::size_t n = 0;
  for (const protocol::ParamInfo& p : protocol::kParameters) n += persistent(p) ? 1 : 0;
  return n;
}

// The endpoint's persistent parameters (the ones in CanEndpointConfig).
constexpr bool is_endpoint_parameter(uint16_t id) {
  using protocol::ParamId;
  switch (static_cast<ParamId>(id)) {
    case ParamId::node_id:
    case ParamId::can_fd:
    case ParamId::telemetry_fast_divider:
    case ParamId::telemetry_slow_divider:
    case ParamId::heartbeat_period_ms:
    case ParamId::raw_stream:
      return true;
    default:
      return false;
  }
}

constexpr bool every_persistent_parameter_is_bound() {
  for (const protocol::ParamInfo& p : protocol::kParameters) {
    if (persistent(p) && !is_joint_parameter(p.id) && !is_endpoint_parameter(p.id)) return false;
  }
  return true;
}
static_assert(every_persistent_parameter_is_bound(),
              "a writable parameter of the spec is neither a JointConfig field "
              "(joint_parameters.hpp) nor a CanEndpointConfig field (here): it would not persist");

inline void write_endpoint_parameter(CanEndpointConfig& c, uint32_t period_us, uint16_t id,
                                     uint32_t bits) {
  using protocol::ParamId;
  switch (static_cast<ParamId>(id)) {
    case ParamId::node_id:
      c.node = static_cast<uint8_t>(bits);
      break;
    case ParamId::can_fd:
      c.fd = bits != 0;
      break;
    case ParamId::telemetry_fast_divider:
      c.telemetry_fast_divider = static_cast<uint16_t>(bits);
      break;
    case ParamId::telemetry_slow_divider:
      c.telemetry_slow_divider = static_cast<uint16_t>(bits);
      break;
    case ParamId::heartbeat_period_ms: {
      const uint32_t ticks = heartbeat_ticks_for_ms(bits, period_us);
      c.heartbeat_divider = static_cast<uint16_t>(ticks > 0xFFFF ? 0xFFFF : ticks);
      break;
    }
    case ParamId::raw_stream:
      c.raw_stream = bits != 0;
      break;
    default:
      break;
  }
}

}  // namespace persistence_detail

inline constexpr std::size_t kPersistentParameterCount = persistence_detail::count_persistent();

// A store runs only with the drive off (disabled or ready): on the single-bank F405 every flash
// erase stalls the control tick for up to 2 s (docs/FIRMWARE.md). Every target keeps the rule, so
// a host sees the same answer (refused) from the SIL as from a board.
constexpr bool store_allowed(DriveState s) {
  return s == DriveState::disabled || s == DriveState::ready;
}

struct PersistenceLoad {
  ParamLoadStatus status = ParamLoadStatus::no_record;
  storage::LoadReport store{};   // what the store found (banks, sequence, schema, counts)
  uint16_t rejected_id = 0;      // rejected: the first value refused (0: the whole config)
  control::ConfigError config_error{};  // rejected by validate()
};

template <hal::SectorFlash Flash>
class ParamPersistence {
 public:
  using Store = storage::ParamStore<Flash, static_cast<uint16_t>(kPersistentParameterCount)>;

  ParamPersistence(Flash& flash, storage::ParamStoreConfig config)
      : store_(flash, with_schema(config)) {}

  // Boot: the stored record over `joint` and `endpoint` (which hold the defaults going in). Both
  // are unchanged unless the result is loaded.
  PersistenceLoad load(JointConfig& joint, CanEndpointConfig& endpoint) {
    PersistenceLoad out;
    std::array<storage::ParamEntry, kPersistentParameterCount> entries{};
    fill(entries, joint, endpoint, endpoint.node);
    out.store = store_.load(entries);
    switch (out.store.status) {
      case storage::LoadStatus::ok:
        break;
      case storage::LoadStatus::no_record:
        out.status = ParamLoadStatus::no_record;
        return out;
      case storage::LoadStatus::no_valid_record:
        out.status = ParamLoadStatus::no_valid_record;
        return out;
      case storage::LoadStatus::bad_config:
        out.status = ParamLoadStatus::bad_config;
        return out;
    }
    JointConfig j = joint;
    CanEndpointConfig e = endpoint;
    const uint32_t period_us = period_us_of(joint);
    for (const storage::ParamEntry& entry : entries) {
      const protocol::ParamInfo* info = protocol::find_parameter(entry.id);
      protocol::ParamWrite w;
      w.param_id = entry.id;
      w.type = info != nullptr ? info->type : protocol::ParamType::boolean;
      w.value = entry.value;
      if (info == nullptr || protocol::check_param_write(w) != protocol::ParamStatus::ok) {
        out.status = ParamLoadStatus::rejected;
        out.rejected_id = entry.id;
        return out;
      }
      if (!write_joint_parameter(j, entry.id, entry.value)) {
        persistence_detail::write_endpoint_parameter(e, period_us, entry.id, entry.value);
      }
    }
    if (const control::ConfigError err = validate(j)) {
      out.status = ParamLoadStatus::rejected;
      out.config_error = err;
      return out;
    }
    joint = j;
    endpoint = e;
    out.status = ParamLoadStatus::loaded;
    return out;
  }

  // Saves every persistent parameter as the joint and the endpoint have them now (the node id
  // as written: it takes effect at the next boot).
  template <class Endpoint>
  storage::StoreResult save(const JointConfig& joint, const Endpoint& endpoint) {
    std::array<storage::ParamEntry, kPersistentParameterCount> entries{};
    fill(entries, joint, endpoint.config(), endpoint.pending_node());
    for (storage::ParamEntry& entry : entries) {
      if (persistence_detail::is_endpoint_parameter(entry.id)) {
        endpoint.read_parameter(entry.id, entry.value);  // exactly what param_read answers
      }
    }
    return store_.save(entries);
  }

  // The main loop's part of store_parameters: true if a request was answered (last_store() says
  // how; last_refused() if it was refused because the drive was on, see store_allowed()).
  template <class Endpoint, class JointT>
  bool service(Endpoint& endpoint, const JointT& joint) {
    if (!endpoint.take_store_request()) return false;
    refused_ = !store_allowed(joint.state());
    if (refused_) {
      endpoint.complete_store(protocol::ParamStatus::refused);
      return true;
    }
    last_ = save(joint.config(), endpoint);
    endpoint.complete_store(last_.ok());
    return true;
  }
  bool last_refused() const { return refused_; }
  const storage::StoreResult& last_store() const { return last_; }
  Store& store() { return store_; }

 private:
  static storage::ParamStoreConfig with_schema(storage::ParamStoreConfig c) {
    c.schema_version = kParamSchemaVersion;
    c.migrate = &migrate_parameter;
    return c;
  }
  static uint32_t period_us_of(const JointConfig& j) {
    const double us = j.control.period_s * 1e6;
    return us >= 1.0 ? static_cast<uint32_t>(us + 0.5) : 1u;
  }
  // Ids in spec order with the current values (endpoint ones from its config).
  static void fill(std::array<storage::ParamEntry, kPersistentParameterCount>& entries,
                   const JointConfig& joint, const CanEndpointConfig& endpoint, uint8_t node) {
    std::size_t i = 0;
    const uint32_t period_us = period_us_of(joint);
    for (const protocol::ParamInfo& p : protocol::kParameters) {
      if (!persistence_detail::persistent(p)) continue;
      storage::ParamEntry& e = entries[i++];
      e.id = p.id;
      if (read_joint_parameter(joint, p.id, e.value)) continue;
      using protocol::ParamId;
      switch (static_cast<ParamId>(p.id)) {
        case ParamId::node_id:
          e.value = node;
          break;
        case ParamId::can_fd:
          e.value = endpoint.fd ? 1u : 0u;
          break;
        case ParamId::telemetry_fast_divider:
          e.value = endpoint.telemetry_fast_divider;
          break;
        case ParamId::telemetry_slow_divider:
          e.value = endpoint.telemetry_slow_divider;
          break;
        case ParamId::heartbeat_period_ms:
          e.value = endpoint.heartbeat_divider * period_us / 1000u;
          break;
        case ParamId::raw_stream:
          e.value = endpoint.raw_stream ? 1u : 0u;
          break;
        default:
          break;
      }
    }
  }

  Store store_;
  storage::StoreResult last_{};
  bool refused_ = false;
};

}  // namespace tjc::app
