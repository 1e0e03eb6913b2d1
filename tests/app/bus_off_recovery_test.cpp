// Bus-off recovery owned by the CAN endpoint (CanEndpoint::watch_bus_state): one recovery request
// per bus-off episode after bus_off_recovery_ms, then a wait for the controller to leave bus-off,
// repeated only after bus_off_recovery_timeout_ms. On a port that behaves as bxCAN does (a request
// restarts the 128 x 11 recessive-bit sequence) and on the virtual bus (where the host then hears
// the can_bus_off fault report).
#include <gtest/gtest.h>

#include <optional>

#include "app/can_endpoint.hpp"
#include "fake_hal.hpp"
#include "hal/virtual_can_bus.hpp"

namespace {

using namespace tjc;
using test::FakeHal;
namespace p = tjc::protocol;

constexpr uint8_t kNode = 4;
using JointT = app::Joint<FakeHal, float>;

// A CAN controller that recovers from bus-off as bxCAN does: a recover() request starts the
// recovery sequence, which takes `sequence_us` of bus time (a busy or slow bus: longer); a new
// request starts it over. Frames go through a virtual bus port.
class BxCanLikePort {
 public:
  BxCanLikePort(hal::VirtualCanPort& port, const hal::VirtualCanBus& bus)
      : port_(port), bus_(bus) {}

  void go_bus_off() {
    bus_off_ = true;
    recovering_ = false;
  }
  uint64_t sequence_us = 150'000;
  bool stuck_dominant = false;  // the sequence never completes
  int requests = 0;
  mutable std::optional<uint64_t> left_bus_off_at_us;  // set when state() sees it leave

  bool recover() {
    ++requests;
    if (!bus_off_) return true;
    recovering_ = true;
    recovery_start_us_ = bus_.now_us();  // INRQ: the count of recessive sequences restarts
    return true;
  }
  hal::CanBusState state() const {
    if (bus_off_ && recovering_ && !stuck_dominant &&
        bus_.now_us() - recovery_start_us_ >= sequence_us) {
      bus_off_ = false;
      left_bus_off_at_us = bus_.now_us();
    }
    return bus_off_ ? hal::CanBusState::bus_off : hal::CanBusState::error_active;
  }
  hal::CanStatus send(const hal::CanFrame& f) {
    return bus_off_ ? hal::CanStatus::bus_off : port_.send(f);
  }
  hal::CanStatus receive(hal::CanFrame& f) { return port_.receive(f); }
  bool set_filters(std::span<const hal::CanFilter> f) { return port_.set_filters(f); }
  hal::CanErrorCounters error_counters() const { return port_.error_counters(); }
  bool poll_event(hal::CanEvent& e) { return port_.poll_event(e); }
  hal::CanPortStats stats() const { return port_.stats(); }
  bool fd_enabled() const { return false; }

 private:
  hal::VirtualCanPort& port_;
  const hal::VirtualCanBus& bus_;
  mutable bool bus_off_ = false;
  bool recovering_ = false;
  uint64_t recovery_start_us_ = 0;
};
static_assert(hal::RecoverableCanPort<BxCanLikePort>);

struct FaultReportCollector {
  std::optional<p::FaultReport>* out;
  void on(const p::FaultReport& m, uint8_t) { *out = m; }
  template <class M>
  void on(const M&, uint8_t) {}
};

class BusOffRecoveryTest : public ::testing::Test {
 protected:
  BusOffRecoveryTest() {
    EXPECT_FALSE(joint.configure(test::without_model_checks(app::JointConfig{})));
  }
  // The endpoint's main-loop pass once per millisecond for `ms`.
  void run_ms(int ms) {
    for (int i = 0; i < ms; ++i) {
      bus.advance_by(1000);
      endpoint.service_rx(bus.now_us());
      joint.tick();
      endpoint.publish(joint.telemetry());
    }
  }
  // Milliseconds until the port has had `n` requests (at most `limit`), from now.
  int ms_until_requests(int n, int limit) {
    for (int ms = 1; ms <= limit; ++ms) {
      run_ms(1);
      if (port.requests >= n) return ms;
    }
    return -1;
  }

  hal::VirtualCanBus bus{};
  hal::VirtualCanPort& host = bus.create_port();
  hal::VirtualCanPort& joint_port = bus.create_port({.rx_queue_capacity = 256});
  BxCanLikePort port{joint_port, bus};
  FakeHal hal;
  JointT joint{hal};
  app::CanEndpoint<BxCanLikePort, JointT> endpoint{port, joint,
                                                   app::CanEndpointConfig{.node = kNode}};
};

TEST_F(BusOffRecoveryTest, OneRequestPerEpisodeAfterTheHoldOffThenTheControllerIsLeftAlone) {
  run_ms(5);
  port.go_bus_off();
  // Hold-off: no request before bus_off_recovery_ms (100), one at it.
  const int first = ms_until_requests(1, 1000);
  EXPECT_GE(first, 100);
  EXPECT_LE(first, 101);
  EXPECT_EQ(endpoint.bus_off_count(), 1u);
  // The sequence takes 150 ms here (longer than the hold-off): a second request at 200 ms would
  // restart it and the node would never leave bus-off.
  run_ms(900);
  EXPECT_EQ(port.requests, 1);
  ASSERT_TRUE(port.left_bus_off_at_us.has_value()) << "recovered after one sequence";
  EXPECT_EQ(port.state(), hal::CanBusState::error_active);
  EXPECT_EQ(endpoint.recovery_requests(), 1u);
  EXPECT_EQ(endpoint.recovery_retries(), 0u);
  EXPECT_EQ(joint.faults() & app::kFaultCanBusOff, app::kFaultCanBusOff) << "latched for the host";
}

TEST_F(BusOffRecoveryTest, ASecondEpisodeRecoversAgain) {
  port.sequence_us = 2'000;  // an idle bus
  port.go_bus_off();
  ASSERT_GT(ms_until_requests(1, 1000), 0);
  run_ms(10);
  ASSERT_EQ(port.state(), hal::CanBusState::error_active);
  port.left_bus_off_at_us.reset();
  run_ms(50);
  port.go_bus_off();
  const int second = ms_until_requests(2, 1000);
  EXPECT_GE(second, 100) << "the hold-off counts from the new episode";
  EXPECT_LE(second, 101);
  run_ms(500);
  EXPECT_EQ(port.requests, 2);
  EXPECT_TRUE(port.left_bus_off_at_us.has_value());
  EXPECT_EQ(endpoint.bus_off_count(), 2u);
  EXPECT_EQ(endpoint.recovery_requests(), 2u);
  EXPECT_EQ(endpoint.recovery_retries(), 0u);
}

TEST_F(BusOffRecoveryTest, AControllerThatStaysBusOffIsAskedAgainOnlyAfterTheTimeout) {
  port.stuck_dominant = true;
  port.go_bus_off();
  ASSERT_GT(ms_until_requests(1, 200), 0);
  // Retries every bus_off_recovery_timeout_ms (1000), never more often.
  const int retry = ms_until_requests(2, 2000);
  EXPECT_GE(retry, 1000);
  EXPECT_LE(retry, 1001);
  run_ms(999);
  EXPECT_EQ(port.requests, 2);
  run_ms(2);
  EXPECT_EQ(port.requests, 3);
  EXPECT_EQ(endpoint.recovery_retries(), 2u);
  EXPECT_EQ(endpoint.bus_off_count(), 1u) << "one episode";
}

TEST_F(BusOffRecoveryTest, ZeroRecoveryTimeLeavesTheControllerToRecoverOnItsOwn) {
  app::CanEndpoint<BxCanLikePort, JointT> passive{
      port, joint, app::CanEndpointConfig{.node = kNode, .bus_off_recovery_ms = 0}};
  port.go_bus_off();
  for (int i = 0; i < 3000; ++i) {
    bus.advance_by(1000);
    passive.service_rx(bus.now_us());
  }
  EXPECT_EQ(port.requests, 0);
  EXPECT_EQ(passive.bus_off_count(), 1u);
}

TEST_F(BusOffRecoveryTest, ZeroRetryTimeoutMeansOneRequestPerEpisodeForGood) {
  app::CanEndpoint<BxCanLikePort, JointT> once{
      port, joint, app::CanEndpointConfig{.node = kNode, .bus_off_recovery_timeout_ms = 0}};
  port.stuck_dominant = true;
  port.go_bus_off();
  for (int i = 0; i < 5000; ++i) {
    bus.advance_by(1000);
    once.service_rx(bus.now_us());
  }
  EXPECT_EQ(port.requests, 1);
  EXPECT_EQ(once.recovery_retries(), 0u);
}

TEST(BusOffRecoveryVirtualBus, TheFaultReportReachesTheHostAfterTheRecovery) {
  hal::VirtualCanBus bus{};
  hal::VirtualCanPort& host = bus.create_port();
  hal::VirtualCanPort& port = bus.create_port({.rx_queue_capacity = 256});
  FakeHal hal;
  JointT joint{hal};
  ASSERT_FALSE(joint.configure(test::without_model_checks(app::JointConfig{})));
  app::CanEndpoint<hal::VirtualCanPort, JointT> endpoint{port, joint,
                                                         app::CanEndpointConfig{.node = kNode}};
  std::optional<p::FaultReport> report;
  FaultReportCollector v{&report};
  const auto run_ms = [&](int ms) {
    for (int i = 0; i < ms; ++i) {
      bus.advance_by(1000);
      endpoint.service_rx(bus.now_us());
      joint.tick();
      endpoint.publish(joint.telemetry());
      hal::CanFrame f;
      while (host.receive(f) == hal::CanStatus::ok) p::decode_frame(f.id, f.payload(), v);
    }
  };
  run_ms(5);
  port.force_state(hal::CanBusState::bus_off, {256, 0});
  run_ms(99);
  EXPECT_EQ(port.state(), hal::CanBusState::bus_off) << "held off";
  EXPECT_FALSE(report.has_value()) << "nothing leaves a bus-off port";
  run_ms(3);
  EXPECT_EQ(port.state(), hal::CanBusState::error_active);
  ASSERT_TRUE(report.has_value());
  EXPECT_EQ(report->faults & app::kFaultCanBusOff, app::kFaultCanBusOff);
  EXPECT_EQ(endpoint.recovery_requests(), 1u);
  // A second episode: recovered again.
  report.reset();
  run_ms(20);
  port.force_state(hal::CanBusState::bus_off, {256, 0});
  run_ms(102);
  EXPECT_EQ(port.state(), hal::CanBusState::error_active);
  EXPECT_EQ(endpoint.bus_off_count(), 2u);
  EXPECT_EQ(endpoint.recovery_requests(), 2u);
}

}  // namespace
