// The parameter store flow (app/param_store_flow.hpp) as the board's main loop runs it: the tick,
// then frames in, telemetry out and the flow, on the simulated F405 flash with a clock that
// advances by the datasheet's worst case per erase and program, and a watchdog that bites when
// that clock passes its timeout. What it shows: no enable reaches the drive between the check and
// the erase, the refused enable is answered and counted, and the watchdog is widened for the erase
// and restored on every path.
#include "app/param_store_flow.hpp"

#include <gtest/gtest.h>

#include <optional>
#include <vector>

#include "app/can_endpoint.hpp"
#include "fake_hal.hpp"
#include "hal/virtual_can_bus.hpp"
#include "sim_hal/sim_flash.hpp"

namespace {

using namespace tjc;
using test::FakeHal;
namespace p = tjc::protocol;

constexpr uint8_t kNode = 2;
constexpr uint32_t kRunTimeoutMs = 100;
// DS8626, x32: 128 KB sector erase 2 s max, word program 100 us max (the board's figures).
constexpr app::StoreTiming kF405{.erase_max_ms = 2000, .program_max_us = 100};

using JointT = app::Joint<FakeHal, float>;

// Time as the CPU sees it during a store: each flash operation takes the datasheet's maximum.
struct Clock {
  uint64_t us = 0;
};

// A watchdog on that clock: bites when more than its timeout passed since the last feed. Its
// timeout is exactly what the flow asks for (the F4 adapter only ever gives more).
struct FakeWatchdog {
  Clock* clock;
  uint32_t timeout_ms = kRunTimeoutMs;
  uint64_t fed_us = 0;
  bool bitten = false;
  bool widen_ok = true, restore_ok = true;
  int widens = 0, restores = 0;

  void check() {
    if (clock->us - fed_us > uint64_t{timeout_ms} * 1000u) bitten = true;
  }
  void feed() {
    check();
    fed_us = clock->us;
  }
  bool widen_to_at_least_ms(uint32_t ms) {
    ++widens;
    feed();
    if (widen_ok) timeout_ms = ms;
    return widen_ok;
  }
  bool restore_run_timeout() {
    ++restores;
    feed();
    if (restore_ok) timeout_ms = kRunTimeoutMs;
    return restore_ok;
  }
};
static_assert(app::StoreWatchdog<FakeWatchdog>);

// The simulated F405 flash, each operation advancing the clock by its worst case, and noting the
// drive state and the watchdog's timeout at every erase. The control tick that came due during the
// erase's stall runs when it ends, as the pending interrupt does on the board (and the ticks due
// between word programs run between them).
struct TimedFlash {
  TimedFlash(Clock* c, FakeWatchdog* w, JointT* j, FakeHal* h)
      : clock(c), watchdog(w), joint(j), hal(h) {}
  sim::SimFlash flash = sim::SimFlash::stm32f405();
  Clock* clock;
  FakeWatchdog* watchdog;
  JointT* joint;
  FakeHal* hal;
  uint32_t erase_ms = kF405.erase_max_ms;
  struct Erase {
    app::DriveState state;
    uint32_t watchdog_timeout_ms;
  };
  std::vector<Erase> erases;

  uint32_t sector_count() const { return flash.sector_count(); }
  uint32_t sector_size(uint32_t s) const { return flash.sector_size(s); }
  hal::FlashStatus erase_sector(uint32_t s) {
    erases.push_back({joint->state(), watchdog->timeout_ms});
    clock->us += uint64_t{erase_ms} * 1000u;
    watchdog->check();
    const hal::FlashStatus status = flash.erase_sector(s);
    due_tick();  // late by the stall
    return status;
  }
  hal::FlashStatus program_word(uint32_t s, uint32_t offset, uint32_t word) {
    clock->us += kF405.program_max_us;
    watchdog->check();
    const hal::FlashStatus status = flash.program_word(s, offset, word);
    due_tick();
    return status;
  }
  // The timer interrupt, pending once the clock has crossed a period boundary since the last tick.
  void due_tick() {
    if (clock->us / 1000u == hal->clock.us / 1000u) return;
    hal->clock.us = clock->us;
    joint->tick();
  }
  hal::FlashStatus read(uint32_t s, uint32_t offset, std::span<uint8_t> out) const {
    return flash.read(s, offset, out);
  }
};
static_assert(hal::SectorFlash<TimedFlash>);

using Persistence = app::ParamPersistence<TimedFlash>;

class ParamStoreFlowTest : public ::testing::Test {
 protected:
  explicit ParamStoreFlowTest(app::StoreTiming timing = kF405)
      : flow(persistence, watchdog, timing) {
    EXPECT_FALSE(joint.configure(test::without_model_checks(app::JointConfig{})));
    pass();  // the joint ticks before any host frame
  }

  template <class Msg>
  void host_send(const Msg& m) {
    p::Frame f;
    ASSERT_EQ(p::encode_frame(m, kNode, false, f), p::EncodeStatus::ok);
    hal::CanFrame out{};
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    ASSERT_EQ(host.send(out), hal::CanStatus::ok);
  }
  void host_state(p::Command c) { host_send(p::StateCommand{c, p::Mode::torque}); }
  void host_store() {
    p::ParamWrite w;
    w.param_id = static_cast<uint16_t>(p::ParamId::store_parameters);
    w.type = p::ParamType::boolean;
    w.value = 1;
    host_send(w);
  }
  // One period of the board: the tick (interrupt), then the main loop's pass. True if the flow
  // answered a store in it.
  bool pass() {
    clock.us = (clock.us / 1000u + 1u) * 1000u;  // the timer's next period
    watchdog.feed();                             // the main loop feeds once per tick
    hal.clock.us = clock.us;
    joint.tick();
    bus.advance_by(500);
    endpoint.service_rx(clock.us);
    endpoint.publish(joint.telemetry());
    const bool answered = flow.service(endpoint, joint);
    bus.advance_by(500);
    drain_host();
    return answered;
  }
  // Passes until the store is answered (at most `n`); the answer the host got.
  std::optional<p::ParamResponse> until_answered(int n = 5) {
    for (int i = 0; i < n; ++i) {
      if (pass()) break;
    }
    for (const auto& r : responses) {
      if (r.param_id == static_cast<uint16_t>(p::ParamId::store_parameters)) return r;
    }
    return std::nullopt;
  }
  struct Collector {
    ParamStoreFlowTest* t;
    void on(const p::ParamResponse& m, uint8_t) { t->responses.push_back(m); }
    void on(const p::ErrorReport& m, uint8_t) { t->errors.push_back(m); }
    template <class M>
    void on(const M&, uint8_t) {}
  };
  void drain_host() {
    Collector v{this};
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) p::decode_frame(f.id, f.payload(), v);
  }

  Clock clock;
  FakeWatchdog watchdog{&clock};
  hal::VirtualCanBus bus{};
  hal::VirtualCanPort& host = bus.create_port();
  hal::VirtualCanPort& joint_port = bus.create_port({.rx_queue_capacity = 256});
  FakeHal hal;
  JointT joint{hal};
  app::CanEndpoint<hal::VirtualCanPort, JointT> endpoint{
      joint_port, joint, app::CanEndpointConfig{.node = kNode, .storage_available = true}};
  TimedFlash flash{&clock, &watchdog, &joint, &hal};
  Persistence persistence{flash, {.bank_a_sector = 10, .bank_b_sector = 11}};
  app::ParamStoreFlow<Persistence, FakeWatchdog> flow;
  std::vector<p::ParamResponse> responses;
  std::vector<p::ErrorReport> errors;
};

TEST_F(ParamStoreFlowTest, AStoreWithTheDriveOffIsSupervisedAtTheFlashsWorstCase) {
  host_store();
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::ok);
  EXPECT_EQ(flow.last().outcome, app::StoreOutcome::stored);
  ASSERT_EQ(flash.erases.size(), 1u);
  EXPECT_EQ(flash.erases[0].state, app::DriveState::disabled);
  EXPECT_EQ(flash.erases[0].watchdog_timeout_ms, flow.supervision_ms())
      << "widened before the erase";
  EXPECT_FALSE(watchdog.bitten) << "a 2 s erase and every word at 100 us fit the widened timeout";
  EXPECT_EQ(watchdog.timeout_ms, kRunTimeoutMs) << "restored after";
  EXPECT_EQ(watchdog.restores, 1);
  pass();  // and the running timeout holds the main loop again
  EXPECT_FALSE(watchdog.bitten);
  EXPECT_EQ(joint.faults(), 0) << "the stall was no overrun: timing checks suspended";
  EXPECT_EQ(joint.timing().overruns, 0u);
  Persistence reread{flash, {.bank_a_sector = 10, .bank_b_sector = 11}};
  app::JointConfig j = joint.config();
  app::CanEndpointConfig e{};
  EXPECT_EQ(reread.load(j, e).status, app::ParamLoadStatus::loaded);
}

TEST_F(ParamStoreFlowTest, AnEnableQueuedBeforeTheStoreInTheSamePassIsAppliedAndTheStoreRefused) {
  // Both in one receive pass: the enable is in the joint's queue when the flow takes the request.
  // Checked then, the drive would be off, and the next tick would enable it just before the erase.
  host_state(p::Command::enable);
  host_store();
  ASSERT_FALSE(pass());
  EXPECT_EQ(joint.state(), app::DriveState::disabled) << "the enable is still queued";
  EXPECT_TRUE(flow.waiting());
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::refused);
  EXPECT_EQ(flow.last().outcome, app::StoreOutcome::drive_on);
  EXPECT_EQ(joint.state(), app::DriveState::enabled);
  EXPECT_TRUE(flash.erases.empty()) << "nothing erased";
  EXPECT_EQ(watchdog.widens, 0) << "a refusal leaves the watchdog as it runs";
  EXPECT_EQ(watchdog.timeout_ms, kRunTimeoutMs);
  EXPECT_TRUE(errors.empty()) << "the enable came first: it is not refused";
}

TEST_F(ParamStoreFlowTest, AnEnableWhileAStoreIsPendingIsRefusedWithAnErrorReportAndCounted) {
  host_store();
  host_state(p::Command::enable);  // same pass, behind the store request
  ASSERT_FALSE(pass());
  EXPECT_TRUE(endpoint.store_pending());
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].reason, p::ErrorReason::refused);
  EXPECT_EQ(errors[0].rejected_count, 1u);
  EXPECT_EQ(endpoint.refused(), 1u);
  host_state(p::Command::enable);  // and one in a later pass, before the store ran
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::ok);
  ASSERT_EQ(flash.erases.size(), 1u);
  EXPECT_EQ(flash.erases[0].state, app::DriveState::disabled);
  EXPECT_EQ(endpoint.refused(), 2u);
  uint32_t rejected = 0;
  ASSERT_TRUE(
      endpoint.read_parameter(static_cast<uint16_t>(p::ParamId::rx_rejected_count), rejected));
  EXPECT_EQ(rejected, 2u) << "rx_rejected_count counts the refusals";
  // Released after the store: an enable goes through again.
  EXPECT_FALSE(endpoint.store_pending());
  host_state(p::Command::enable);
  pass();
  pass();
  EXPECT_EQ(joint.state(), app::DriveState::enabled);
  EXPECT_EQ(endpoint.refused(), 2u);
}

TEST_F(ParamStoreFlowTest, AFailedStoreRestoresTheWatchdogAndAnswersStorageError) {
  flash.flash.cut_power_at(flash.flash.operations() + 1, sim::PowerCutEffect::partial);
  host_store();
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::storage_error);
  EXPECT_EQ(flow.last().outcome, app::StoreOutcome::flash_failed);
  EXPECT_EQ(flow.last().store.flash, hal::FlashStatus::power_lost);
  EXPECT_EQ(watchdog.widens, 1);
  EXPECT_EQ(watchdog.timeout_ms, kRunTimeoutMs);
  EXPECT_TRUE(flow.last().watchdog_restored);
  EXPECT_FALSE(watchdog.bitten);
}

TEST_F(ParamStoreFlowTest, AWatchdogThatCannotBeWidenedStopsTheStoreBeforeTheErase) {
  watchdog.widen_ok = false;
  host_store();
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::storage_error);
  EXPECT_EQ(flow.last().outcome, app::StoreOutcome::watchdog_not_widened);
  EXPECT_TRUE(flash.erases.empty());
  EXPECT_EQ(watchdog.restores, 1) << "set back to the running timeout all the same";
  EXPECT_EQ(watchdog.timeout_ms, kRunTimeoutMs);
  EXPECT_FALSE(watchdog.bitten);
}

TEST_F(ParamStoreFlowTest, AWatchdogThatCannotBeRestoredIsReported) {
  watchdog.restore_ok = false;
  host_store();
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::ok) << "the record is stored";
  EXPECT_FALSE(flow.last().watchdog_restored);
}

TEST_F(ParamStoreFlowTest, AStoreWithTheDriveOnIsRefusedWithoutTouchingTheWatchdog) {
  host_state(p::Command::enable);
  pass();
  pass();
  ASSERT_EQ(joint.state(), app::DriveState::enabled);
  host_store();
  const auto answer = until_answered();
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status, p::ParamStatus::refused);
  EXPECT_TRUE(flash.erases.empty());
  EXPECT_EQ(watchdog.widens + watchdog.restores, 0);
  EXPECT_FALSE(endpoint.store_pending());
}

// The harness can fail: supervision sized for a 0.5 s erase on a flash that takes 2 s bites.
class ParamStoreFlowShortTimingTest : public ParamStoreFlowTest {
 protected:
  ParamStoreFlowShortTimingTest()
      : ParamStoreFlowTest({.erase_max_ms = 500, .program_max_us = 100}) {}
};
TEST_F(ParamStoreFlowShortTimingTest, AWatchdogSizedBelowTheWorstEraseBites) {
  host_store();
  ASSERT_TRUE(until_answered().has_value());
  EXPECT_TRUE(watchdog.bitten);
}

TEST(ParamStoreFlow, SupervisionCoversTheWorstEraseAndEveryWordWithMargin) {
  // 2 s + 100 us per word of the record, +50 %, +50 ms.
  const uint32_t words = app::kStoreRecordWords;
  EXPECT_EQ(words, (32u + 8u * app::kPersistentParameterCount) / 4u);
  const uint32_t ms = app::store_supervision_ms(kF405);
  EXPECT_GE(ms, (2000u + words / 10u) * 3u / 2u + 50u);
  EXPECT_LE(ms, (2000u + words / 10u + 1u) * 3u / 2u + 51u);
}

TEST(ParamStoreFlow, AJointThatDoesNotTickGetsItsStoreRefused) {
  Clock clock;
  FakeWatchdog watchdog{&clock};
  hal::VirtualCanBus bus{};
  hal::VirtualCanPort& host = bus.create_port();
  hal::VirtualCanPort& port = bus.create_port();
  FakeHal hal;
  JointT joint{hal};  // never configured: its tick returns at once
  app::CanEndpoint<hal::VirtualCanPort, JointT> endpoint{
      port, joint, app::CanEndpointConfig{.node = kNode, .storage_available = true}};
  TimedFlash flash{&clock, &watchdog, &joint, &hal};
  Persistence persistence{flash, {.bank_a_sector = 10, .bank_b_sector = 11}};
  app::ParamStoreFlow<Persistence, FakeWatchdog> flow{persistence, watchdog, kF405};
  p::ParamWrite w;
  w.param_id = static_cast<uint16_t>(p::ParamId::store_parameters);
  w.type = p::ParamType::boolean;
  w.value = 1;
  p::Frame f;
  ASSERT_EQ(p::encode_frame(w, kNode, false, f), p::EncodeStatus::ok);
  hal::CanFrame out{};
  out.id = f.id;
  out.length = f.length;
  for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
  ASSERT_EQ(host.send(out), hal::CanStatus::ok);
  bus.advance_by(1000);
  uint32_t passes = 0;
  for (; passes < 100; ++passes) {
    joint.tick();
    endpoint.service_rx(bus.now_us());
    if (flow.service(endpoint, joint)) break;
  }
  EXPECT_EQ(passes, decltype(flow)::kDrainPassLimit);
  EXPECT_EQ(flow.last().outcome, app::StoreOutcome::no_tick);
  EXPECT_EQ(flow.last().answer(), p::ParamStatus::refused);
  EXPECT_TRUE(flash.erases.empty());
  EXPECT_FALSE(endpoint.store_pending());
}

}  // namespace
