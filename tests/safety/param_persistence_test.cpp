// The parameter store hooked into the application (app/param_persistence.hpp) on the simulated
// flash: parameters set over CAN and stored come back after a reboot; a power cut at any flash
// operation of a store leaves the old set or the new one, never a mix; records the firmware
// cannot use leave the defaults and say why.
#include <gtest/gtest.h>

#include "app/param_persistence.hpp"
#include "app/param_store_flow.hpp"
#include "safety_harness.hpp"
#include "sim_hal/sim_flash.hpp"

namespace {

using namespace tjc;
using safety_test::Rig;
namespace p = tjc::protocol;

constexpr storage::ParamStoreConfig kBanks{.bank_a_sector = 1, .bank_b_sector = 2};

// One boot: the defaults, the stored record over them, a rig running with the result.
struct Boot {
  explicit Boot(sim::SimFlash& flash)
      : persistence(flash, kBanks), flow(persistence, watchdog, {}) {
    app::JointConfig joint =
        sil::joint_config_for(sil::default_config(), control::Compensation::dob);
    app::CanEndpointConfig endpoint = Rig::endpoint_config();
    endpoint.storage_available = true;
    load = persistence.load(joint, endpoint);
    rig = std::make_unique<Rig>(sil::default_config(), std::nullopt, endpoint);
    EXPECT_FALSE(rig->joint().configure(joint));
    rig->board.endpoint().set_param_load_status(load.status);
  }
  // store_parameters over CAN, the board's store flow after every period, the answer.
  std::optional<p::ParamResponse> store() {
    rig->param_responses.clear();
    p::ParamWrite w;
    w.param_id = static_cast<uint16_t>(p::ParamId::store_parameters);
    w.type = p::ParamType::boolean;
    w.value = 1;
    rig->send(w);
    for (int i = 0; i < 5; ++i) {
      rig->step();
      (void)flow.service(rig->board.endpoint(), rig->joint());
      for (const auto& r : rig->param_responses) {
        if (r.param_id == static_cast<uint16_t>(p::ParamId::store_parameters)) return r;
      }
    }
    return std::nullopt;
  }
  uint32_t read(p::ParamId id) {
    p::ParamRead r;
    r.param_id = static_cast<uint16_t>(id);
    rig->param_responses.clear();
    rig->send(r);
    rig->run(2);
    for (const auto& x : rig->param_responses) {
      if (x.param_id == r.param_id) return x.value;
    }
    ADD_FAILURE() << "no answer for parameter " << r.param_id;
    return 0;
  }
  app::ParamPersistence<sim::SimFlash> persistence;
  app::NoWatchdog watchdog;
  app::ParamStoreFlow<app::ParamPersistence<sim::SimFlash>, app::NoWatchdog> flow;
  app::PersistenceLoad load;
  std::unique_ptr<Rig> rig;
};

TEST(ParamPersistence, ParametersSetOverCanAndStoredComeBackAfterAReboot) {
  sim::SimFlash flash = sim::SimFlash::stm32f405();
  {
    Boot first(flash);
    EXPECT_EQ(first.load.status, app::ParamLoadStatus::no_record);
    EXPECT_EQ(first.read(p::ParamId::param_load_status),
              static_cast<uint32_t>(app::ParamLoadStatus::no_record));
    first.rig->write_float(p::ParamId::pi_kp, 0.02f);
    first.rig->write_float(p::ParamId::deflection_mismatch_nm, 3.5f);
    first.rig->write_param(p::ParamId::following_error_reaction, p::ParamType::uint8, 3);
    first.rig->write_param(p::ParamId::telemetry_slow_divider, p::ParamType::uint16, 20);
    first.rig->write_param(p::ParamId::heartbeat_period_ms, p::ParamType::uint16, 250);
    first.rig->write_param(p::ParamId::node_id, p::ParamType::uint8, 5);
    ASSERT_EQ(first.rig->joint().config().control.pi.kp, static_cast<double>(0.02f));
    const auto answer = first.store();
    ASSERT_TRUE(answer.has_value());
    EXPECT_EQ(answer->status, p::ParamStatus::ok);
    EXPECT_EQ(first.flow.last().outcome, app::StoreOutcome::stored);
  }
  Boot second(flash);  // a new joint and endpoint on the same flash
  ASSERT_EQ(second.load.status, app::ParamLoadStatus::loaded);
  EXPECT_EQ(second.load.store.missing, 0);
  EXPECT_EQ(second.load.store.applied, app::kPersistentParameterCount);
  const app::JointConfig& j = second.rig->joint().config();
  EXPECT_EQ(j.control.pi.kp, static_cast<double>(0.02f));
  EXPECT_EQ(j.detection.deflection_mismatch_nm, 3.5);
  EXPECT_EQ(j.safety.following_error_reaction, app::Reaction::quick_stop);
  const app::CanEndpointConfig& e = second.rig->board.endpoint().config();
  EXPECT_EQ(e.node, 5) << "the node id written takes effect at the reboot";
  EXPECT_EQ(e.telemetry_slow_divider, 20);
  EXPECT_EQ(e.heartbeat_divider, 250);
  EXPECT_EQ(second.read(p::ParamId::param_load_status),
            static_cast<uint32_t>(app::ParamLoadStatus::loaded));
  EXPECT_EQ(second.read(p::ParamId::deflection_mismatch_nm), p::param_bits(3.5f));
  // Unchanged parameters are the defaults as stored: float32, like every float parameter.
  const double ki =
      sil::joint_config_for(sil::default_config(), control::Compensation::dob).control.pi.ki;
  EXPECT_EQ(j.control.pi.ki, static_cast<double>(static_cast<float>(ki)));
}

TEST(ParamPersistence, APowerCutDuringAStoreLeavesTheOldSetOrTheNewNeverAMix) {
  sim::SimFlash flash = sim::SimFlash::stm32f405();
  {
    Boot b(flash);
    b.rig->write_float(p::ParamId::pi_kp, 0.02f);
    b.rig->write_float(p::ParamId::pi_ki, 5.0f);
    ASSERT_EQ(b.store()->status, p::ParamStatus::ok);
  }
  // How many flash operations one store takes (on a copy).
  uint64_t ops_per_store = 0;
  {
    sim::SimFlash copy = flash;
    Boot b(copy);
    const uint64_t before = copy.operations();
    b.rig->write_float(p::ParamId::pi_kp, 0.03f);
    ASSERT_EQ(b.store()->status, p::ParamStatus::ok);
    ops_per_store = copy.operations() - before;
  }
  ASSERT_GT(ops_per_store, 3u);
  int old_sets = 0, new_sets = 0;
  for (uint64_t k = 0; k < ops_per_store; ++k) {
    for (const sim::PowerCutEffect effect :
         {sim::PowerCutEffect::before, sim::PowerCutEffect::partial,
          sim::PowerCutEffect::completed}) {
      sim::SimFlash f = flash;
      {
        Boot b(f);
        ASSERT_EQ(b.load.status, app::ParamLoadStatus::loaded);
        b.rig->write_float(p::ParamId::pi_kp, 0.03f);
        b.rig->write_float(p::ParamId::pi_ki, 7.0f);
        f.cut_power_at(f.operations() + k, effect, static_cast<uint32_t>(k + 1));
        const auto answer = b.store();
        ASSERT_TRUE(answer.has_value());
        if (answer->status == p::ParamStatus::ok) {
          EXPECT_EQ(effect, sim::PowerCutEffect::completed) << "ok only if nothing was lost";
        } else {
          EXPECT_EQ(answer->status, p::ParamStatus::storage_error);
        }
      }
      f.power_on();
      Boot after(f);
      ASSERT_EQ(after.load.status, app::ParamLoadStatus::loaded) << "op " << k;
      const auto& pi = after.rig->joint().config().control.pi;
      const bool old_set = pi.kp == static_cast<double>(0.02f) && pi.ki == 5.0;
      const bool new_set = pi.kp == static_cast<double>(0.03f) && pi.ki == 7.0;
      EXPECT_TRUE(old_set != new_set) << "op " << k << ": kp " << pi.kp << " ki " << pi.ki;
      old_sets += old_set;
      new_sets += new_set;
    }
  }
  EXPECT_GT(old_sets, 0);
  EXPECT_GT(new_sets, 0);
}

TEST(ParamPersistence, RecordsTheFirmwareCannotUseLeaveTheDefaults) {
  app::JointConfig defaults =
      sil::joint_config_for(sil::default_config(), control::Compensation::dob);
  {  // a newer schema: refused and left in flash
    sim::SimFlash flash = sim::SimFlash::stm32f405();
    storage::ParamStoreConfig newer = kBanks;
    newer.schema_version = app::kParamSchemaVersion + 1;
    storage::ParamStore<sim::SimFlash> raw(flash, newer);
    const storage::ParamEntry kp{static_cast<uint16_t>(p::ParamId::pi_kp), p::param_bits(0.05f)};
    ASSERT_TRUE(raw.save(std::span(&kp, 1)).ok());
    app::ParamPersistence<sim::SimFlash> persistence(flash, kBanks);
    app::JointConfig j = defaults;
    app::CanEndpointConfig e;
    const app::PersistenceLoad load = persistence.load(j, e);
    EXPECT_EQ(load.status, app::ParamLoadStatus::no_valid_record);
    EXPECT_EQ(load.store.bank_a, storage::RecordError::schema_too_new);
    EXPECT_EQ(j.control.pi.kp, defaults.control.pi.kp);
  }
  {  // a value out of its range, or a set that does not validate: all defaults
    for (const auto& [id, bits] :
         {std::pair{p::ParamId::pi_kp, p::param_bits(1e6f)},
          std::pair{p::ParamId::torque_ref_limit_nm, p::param_bits(9000.0f)}}) {
      sim::SimFlash flash = sim::SimFlash::stm32f405();
      storage::ParamStoreConfig current = kBanks;
      current.schema_version = app::kParamSchemaVersion;
      storage::ParamStore<sim::SimFlash> raw(flash, current);
      const std::array<storage::ParamEntry, 2> entries{
          storage::ParamEntry{static_cast<uint16_t>(p::ParamId::pi_ki), p::param_bits(9.0f)},
          storage::ParamEntry{static_cast<uint16_t>(id), bits}};
      ASSERT_TRUE(raw.save(entries).ok());
      app::ParamPersistence<sim::SimFlash> persistence(flash, kBanks);
      app::JointConfig j = defaults;
      app::CanEndpointConfig e;
      const app::PersistenceLoad load = persistence.load(j, e);
      EXPECT_EQ(load.status, app::ParamLoadStatus::rejected);
      EXPECT_EQ(j.control.pi.ki, defaults.control.pi.ki)
          << "nothing applied, not even the good one";
    }
  }
  {  // bad bank configuration
    sim::SimFlash flash = sim::SimFlash::stm32f405();
    app::ParamPersistence<sim::SimFlash> persistence(flash,
                                                     {.bank_a_sector = 3, .bank_b_sector = 3});
    app::JointConfig j = defaults;
    app::CanEndpointConfig e;
    EXPECT_EQ(persistence.load(j, e).status, app::ParamLoadStatus::bad_config);
  }
}

}  // namespace
