// The joint on a (virtual) CAN bus: host frames in through the protocol codec, telemetry out,
// rejected frames answered and counted, lost and delayed frames.
#include "app/can_endpoint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "fake_hal.hpp"
#include "hal/virtual_can_bus.hpp"

namespace {

using namespace tjc;
using test::FakeHal;
namespace p = tjc::protocol;

constexpr uint8_t kNode = 3;

class CanEndpointTest : public ::testing::Test {
 protected:
  CanEndpointTest() { EXPECT_FALSE(joint.configure(app::JointConfig{})); }

  template <class Msg>
  void host_send(const Msg& m, uint8_t node = kNode) {
    p::Frame f;
    ASSERT_EQ(p::encode_frame(m, node, false, f), p::EncodeStatus::ok);
    host_send_raw(f.id, std::span<const uint8_t>(f.data.data(), f.length));
  }
  void host_send_raw(uint32_t id, std::span<const uint8_t> bytes) {
    hal::CanFrame out{};
    out.id = id;
    out.length = static_cast<uint8_t>(bytes.size());
    for (size_t i = 0; i < bytes.size(); ++i) out.data[i] = bytes[i];
    ASSERT_EQ(host.send(out), hal::CanStatus::ok);
  }
  // One millisecond of the joint: frames in, tick, telemetry out.
  void run_ms(int ms = 1) {
    for (int i = 0; i < ms; ++i) {
      bus.advance_by(500);
      endpoint.service_rx(bus.now_us());
      joint.tick();
      endpoint.publish(joint.telemetry());
      bus.advance_by(500);
    }
  }
  // The last message of type Msg the host received (draining everything).
  template <class Msg>
  std::optional<Msg> host_last() {
    std::optional<Msg> last;
    struct V {
      std::optional<Msg>* out;
      void on(const Msg& m, uint8_t) { *out = m; }
    } v{&last};
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) p::decode_frame(f.id, f.payload(), v);
    return last;
  }

  hal::VirtualCanBus bus{};
  hal::VirtualCanPort& host = bus.create_port();
  hal::VirtualCanPort& joint_port = bus.create_port({.rx_queue_capacity = 256});
  FakeHal hal;
  app::Joint<FakeHal, float> joint{hal};
  app::CanEndpoint<hal::VirtualCanPort, app::Joint<FakeHal, float>> endpoint{
      joint_port, joint, app::CanEndpointConfig{.node = kNode}};
  uint8_t seq = 0;
};

TEST_F(CanEndpointTest, EnableAndTorqueSetpointOverTheBus) {
  host_send(p::StateCommand{p::Command::select_mode, p::Mode::torque});
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  run_ms();
  p::TorqueSetpoint sp;
  sp.torque_nm = 2.0f;
  sp.sequence = ++seq;
  host_send(sp);
  run_ms();
  EXPECT_EQ(joint.state(), app::DriveState::enabled);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 2.0f);
  EXPECT_GT(hal.drive.last, 0.0f);
  const auto t = host_last<p::TelemetryFast>();
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->state, p::State::enabled);
  EXPECT_EQ(t->mode, p::Mode::torque);
}

TEST_F(CanEndpointTest, PositionSetpointWithFeedForwardOverTheBus) {
  host_send(p::StateCommand{p::Command::select_mode, p::Mode::position});
  host_send(p::StateCommand{p::Command::enable, p::Mode::position});
  run_ms();
  p::PositionSetpoint sp;
  sp.angle_rad = 0.0f;
  sp.torque_ff_nm = 1.25f;
  sp.sequence = ++seq;
  host_send(sp);
  run_ms();
  EXPECT_EQ(joint.mode(), app::ControlMode::position);
  EXPECT_NEAR(joint.telemetry().torque_ref_nm, 1.25f, 1e-3);
}

TEST_F(CanEndpointTest, WrongLengthIsAnsweredWithAnErrorReportAndChangesNothing) {
  const uint8_t bytes[2] = {0x10, 0x00};  // torque_setpoint is 3 bytes
  host_send_raw(p::TorqueSetpoint::can_id(kNode), bytes);
  run_ms();
  const auto e = host_last<p::ErrorReport>();
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->reason, p::ErrorReason::wrong_length);
  EXPECT_EQ(e->rejected_id, p::TorqueSetpoint::can_id(kNode));
  EXPECT_EQ(e->received_length, 2);
  EXPECT_EQ(endpoint.rx_counters().wrong_length, 1u);
  EXPECT_EQ(joint.command_counters().accepted, 0u);
}

TEST_F(CanEndpointTest, BroadcastAndOtherNodesAreNotAnswered) {
  const uint8_t bad[1] = {0xFF};  // state_command with command 15: not in the enum
  host_send_raw(p::StateCommand::can_id(p::kBroadcastNode), bad);
  p::TorqueSetpoint sp;
  sp.torque_nm = 1.0f;
  host_send(sp, 7);  // another joint's setpoint
  run_ms();
  EXPECT_FALSE(host_last<p::ErrorReport>().has_value());
  EXPECT_EQ(endpoint.rx_counters().bad_enum, 1u);
  EXPECT_EQ(endpoint.rx_counters().ignored, 1u);
  EXPECT_EQ(joint.command_counters().accepted, 0u);
}

TEST_F(CanEndpointTest, GroupedTorqueFrameReachesTheRightSlot) {
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  p::TorqueGroup g;
  g.group = 0;  // nodes 1..4: node 3 is slot 2
  g.sequence = 1;
  g.torque_nm = {0.5f, 1.0f, 1.5f, 2.0f};
  host_send(g, p::kBroadcastNode);
  run_ms();
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.5f);
}

TEST_F(CanEndpointTest, EchoAndVersion) {
  p::EchoRequest echo;
  echo.host_time_us = 123456;
  host_send(echo);
  run_ms();
  const auto reply = host_last<p::EchoReply>();
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->host_time_us, 123456u);
  EXPECT_EQ(reply->joint_time_us, 500u) << "stamped when service_rx ran";
  host_send(p::VersionRequest{}, p::kBroadcastNode);  // discovery
  run_ms();
  const auto v = host_last<p::VersionResponse>();
  ASSERT_TRUE(v.has_value());
  EXPECT_EQ(v->protocol_major, p::kProtocolVersionMajor);
  EXPECT_EQ(v->spec_hash, p::kSpecHash);
}

TEST_F(CanEndpointTest, LostSetpointsTripTheCommandTimeoutAndTheHostHearsTheFault) {
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  run_ms();
  bus.set_loss_probability(1.0);  // the host's setpoints no longer arrive
  for (int i = 0; i < 60; ++i) {
    p::TorqueSetpoint sp;
    sp.sequence = ++seq;
    host_send(sp);
    run_ms();
  }
  bus.set_loss_probability(0.0);
  run_ms();
  EXPECT_EQ(joint.state(), app::DriveState::fault);
  EXPECT_TRUE(joint.faults() & app::kFaultCommandTimeout);
  // The fault report went out before the loss was lifted; ask again through telemetry_slow.
  run_ms(10);
  const auto slow = host_last<p::TelemetrySlow>();
  ASSERT_TRUE(slow.has_value());
  EXPECT_TRUE(slow->faults & app::kFaultCommandTimeout);
}

TEST_F(CanEndpointTest, DelayedSetpointsStillKeepTheJointEnabled) {
  bus.set_latency(3000, 1000);  // 3-4 ms late, well inside the 50 ms command timeout
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  for (int i = 0; i < 200; ++i) {
    p::TorqueSetpoint sp;
    sp.torque_nm = 1.0f;
    sp.sequence = ++seq;
    host_send(sp);
    run_ms();
  }
  EXPECT_EQ(joint.state(), app::DriveState::enabled);
  EXPECT_EQ(joint.command_counters().stale, 0u);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f);
}

TEST_F(CanEndpointTest, TelemetryIsClampedIntoTheProtocolRangeNotDropped) {
  run_ms();
  // The link jumps 0.2 rad in one tick: the filtered velocity estimate (5 ms) reads
  // 200 rad/s * (1 - e^-0.2) = 36 rad/s, beyond telemetry_fast's +-16 rad/s. The codec would
  // refuse that value; the endpoint sends the saturated reading instead of nothing.
  hal.link_encoder.code = static_cast<uint32_t>(0.2 / (2 * M_PI) * (1 << 19));
  run_ms();
  const auto t = host_last<p::TelemetryFast>();
  ASSERT_TRUE(t.has_value());
  EXPECT_GT(joint.telemetry().link_velocity_rad_s, 30.0f);
  EXPECT_FLOAT_EQ(t->link_velocity_rad_s, app::endpoint_detail::kVelocity.max);
  EXPECT_EQ(endpoint.tx_failures(), 0u);
}

}  // namespace
