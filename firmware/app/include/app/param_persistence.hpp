// The parameter store hooked into the application: which parameters persist (every writable
// parameter of the protocol spec but store_parameters), and how they load into the JointConfig and
// the CanEndpointConfig at boot and are saved from them. Both sides go through the one binding
// per field (with_joint_field in joint_parameters.hpp, with_endpoint_field in
// endpoint_parameters.hpp), so a stored value is exactly what param_read answers. The main loop's
// side of store_parameters (when a store may run, the watchdog) is app/param_store_flow.hpp.
//
// Boot (before the joint and the endpoint are constructed/configured):
//   ParamPersistence<Flash> persistence(flash, {bank sectors});
//   JointConfig joint = defaults;  CanEndpointConfig endpoint = defaults;
//   const PersistenceLoad load = persistence.load(joint, endpoint);  // defaults kept unless ok
//   joint_app.configure(joint); CanEndpoint ep(port, joint_app, endpoint);
//   ep.set_param_load_status(load.status);
// Main loop: ParamStoreFlow::service() -> persistence.save(joint.config(), ep.parameters()).
//
// All or nothing: a record is applied only if every stored value passes the spec's checks (type
// and range) and the binding, and the resulting configuration validates; otherwise the defaults
// stay and the status says rejected. Parameters the record lacks keep their defaults (adding
// parameters needs no new schema).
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

#include "app/endpoint_parameters.hpp"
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

constexpr bool every_persistent_parameter_is_bound() {
  for (const protocol::ParamInfo& p : protocol::kParameters) {
    if (persistent(p) && !is_joint_parameter(p.id) && !is_endpoint_parameter(p.id)) return false;
  }
  return true;
}
static_assert(every_persistent_parameter_is_bound(),
              "a writable parameter of the spec is neither a JointConfig field "
              "(joint_parameters.hpp) nor a CanEndpointConfig field (endpoint_parameters.hpp): it "
              "would not persist");

}  // namespace persistence_detail

inline constexpr std::size_t kPersistentParameterCount = persistence_detail::count_persistent();

struct PersistenceLoad {
  ParamLoadStatus status = ParamLoadStatus::no_record;
  storage::LoadReport store{};          // what the store found (banks, sequence, schema, counts)
  uint16_t rejected_id = 0;             // rejected: the first value refused (0: the whole config)
  control::ConfigError config_error{};  // rejected by validate()
};

template <hal::SectorFlash Flash>
class ParamPersistence {
 public:
  using Store = storage::ParamStore<Flash, static_cast<uint16_t>(kPersistentParameterCount)>;

  ParamPersistence(Flash& flash, const storage::ParamStoreConfig& config)
      : store_(flash, with_schema(config)) {}

  // Boot: the stored record over `joint` and `endpoint` (which hold the defaults going in). Both
  // are unchanged unless the result is loaded.
  PersistenceLoad load(JointConfig& joint, CanEndpointConfig& endpoint) {
    PersistenceLoad out;
    std::array<storage::ParamEntry, kPersistentParameterCount> entries{};
    fill(entries, joint, endpoint);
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
    const uint32_t period_us = period_us_of(joint.control.period_s);
    for (const storage::ParamEntry& entry : entries) {
      const protocol::ParamInfo* info = protocol::find_parameter(entry.id);
      protocol::ParamWrite w;
      w.param_id = entry.id;
      w.type = info != nullptr ? info->type : protocol::ParamType::boolean;
      w.value = entry.value;
      const bool taken =
          info != nullptr && protocol::check_param_write(w) == protocol::ParamStatus::ok &&
          (write_joint_parameter(j, entry.id, entry.value) ||
           write_endpoint_parameter(e, period_us, entry.id, entry.value) == EndpointWrite::ok);
      if (!taken) {
        out.status = ParamLoadStatus::rejected;
        out.rejected_id = entry.id;
        return out;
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

  // Saves every persistent parameter as the joint and the endpoint have them now (`endpoint`:
  // CanEndpoint::parameters(), with the node id as written: it takes effect at the next boot).
  // Blocks for the erase: the caller sees to the drive and the watchdog (ParamStoreFlow).
  storage::StoreResult save(const JointConfig& joint, const CanEndpointConfig& endpoint) {
    std::array<storage::ParamEntry, kPersistentParameterCount> entries{};
    fill(entries, joint, endpoint);
    return store_.save(entries);
  }

  Store& store() { return store_; }

 private:
  static storage::ParamStoreConfig with_schema(storage::ParamStoreConfig c) {
    c.schema_version = kParamSchemaVersion;
    c.migrate = &migrate_parameter;
    return c;
  }
  // Ids in spec order with the current values.
  static void fill(std::array<storage::ParamEntry, kPersistentParameterCount>& entries,
                   const JointConfig& joint, const CanEndpointConfig& endpoint) {
    std::size_t i = 0;
    const uint32_t period_us = period_us_of(joint.control.period_s);
    for (const protocol::ParamInfo& p : protocol::kParameters) {
      if (!persistence_detail::persistent(p)) continue;
      storage::ParamEntry& e = entries[i++];
      e.id = p.id;
      if (!read_joint_parameter(joint, p.id, e.value)) {
        (void)read_endpoint_parameter(endpoint, period_us, p.id, e.value);  // bound: see above
      }
    }
  }

  Store store_;
};

}  // namespace tjc::app
