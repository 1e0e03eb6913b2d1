// The joint on a (virtual) CAN bus: host frames in through the protocol codec, telemetry out,
// rejected frames answered and counted, lost and delayed frames.
#include "app/can_endpoint.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "app/param_persistence.hpp"
#include "fake_hal.hpp"
#include "hal/virtual_can_bus.hpp"
#include "sim_hal/sim_flash.hpp"

namespace {

using namespace tjc;
using test::FakeHal;
namespace p = tjc::protocol;

constexpr uint8_t kNode = 3;

class CanEndpointTest : public ::testing::Test {
 protected:
  CanEndpointTest() {
    EXPECT_FALSE(joint.configure(test::without_model_checks(app::JointConfig{})));
  }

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
      joint.background();  // the main loop's share: a parameter write's preparation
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
  run_ms(2);  // the enable takes effect from the tick after the one that takes it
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

// ---- Refusals: commands the joint takes off the queue and refuses ----------------------------

// Each refusal kind over the bus: one error_report naming the frame and the reason, and the frame
// counted in rx_rejected_count (the heartbeat's and the parameter's).
class CanEndpointRefusalTest : public CanEndpointTest {
 protected:
  std::vector<p::ErrorReport> host_error_reports() {
    std::vector<p::ErrorReport> all;
    struct V {
      std::vector<p::ErrorReport>* out;
      void on(const p::ErrorReport& m, uint8_t) { out->push_back(m); }
    } v{&all};
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) p::decode_frame(f.id, f.payload(), v);
    return all;
  }
  void enable(p::Mode mode) {
    host_send(p::StateCommand{p::Command::select_mode, mode});
    host_send(p::StateCommand{p::Command::enable, mode});
    run_ms();
    ASSERT_EQ(joint.state(), app::DriveState::enabled);
    host_error_reports();  // drain
  }
  void send_torque(float nm) {
    p::TorqueSetpoint sp;
    sp.torque_nm = nm;
    sp.sequence = ++seq;
    host_send(sp);
  }
  void send_position(float rad, float rad_s = 0.0f) {
    p::PositionSetpoint sp;
    sp.angle_rad = rad;
    sp.velocity_rad_s = rad_s;
    sp.sequence = ++seq;
    host_send(sp);
  }
  // The one error_report of the last tick, checked: `id` refused for `reason`, `count` so far.
  void expect_one_report(uint32_t id, p::ErrorReason reason, uint32_t count) {
    const std::vector<p::ErrorReport> reports = host_error_reports();
    ASSERT_EQ(reports.size(), 1u);
    EXPECT_EQ(reports[0].rejected_id, id);
    EXPECT_EQ(reports[0].reason, reason);
    EXPECT_EQ(reports[0].rejected_count, count);
    EXPECT_EQ(endpoint.rejected_count(), count);
    uint32_t bits = 0;
    ASSERT_TRUE(
        endpoint.read_parameter(static_cast<uint16_t>(p::ParamId::rx_rejected_count), bits));
    EXPECT_EQ(bits, count);
  }
};

TEST_F(CanEndpointRefusalTest, ATorqueAboveTheReferenceLimitIsRefusedAndNeverReachesTheDrive) {
  enable(p::Mode::torque);
  send_torque(41.0f);  // torque_ref_limit_nm is 40; the protocol's range is wider
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::refused, 1);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 0.0f);
  EXPECT_EQ(joint.command_counters().rejected, 1u);
  send_torque(39.0f);  // within the limit: taken
  run_ms();
  EXPECT_TRUE(host_error_reports().empty());
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 39.0f);
  // The heartbeat carries the count (every 100 ticks).
  std::optional<p::Heartbeat> hb;
  for (int i = 0; i < 100 && !hb; ++i) {
    run_ms();
    hb = host_last<p::Heartbeat>();
  }
  ASSERT_TRUE(hb.has_value());
  EXPECT_EQ(hb->rx_rejected_count, 1u);
}

TEST_F(CanEndpointRefusalTest, APositionBeyondTheAngleLimitsIsRefused) {
  enable(p::Mode::position);
  send_position(3.5f);  // max_angle_rad is 3
  run_ms();
  expect_one_report(p::PositionSetpoint::can_id(kNode), p::ErrorReason::refused, 1);
  EXPECT_FLOAT_EQ(joint.telemetry().angle_ref_rad, 0.0f);
  send_position(0.5f, 9.0f);  // a velocity feed-forward beyond the over-speed limit (8 rad/s)
  run_ms();
  expect_one_report(p::PositionSetpoint::can_id(kNode), p::ErrorReason::refused, 2);
  EXPECT_FLOAT_EQ(joint.telemetry().angle_ref_rad, 0.0f);
}

TEST_F(CanEndpointRefusalTest, ASetpointInAStateThatTakesNoneIsRefused) {
  send_torque(1.0f);  // disabled
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::refused, 1);
  enable(p::Mode::torque);
  host_send(p::StateCommand{p::Command::quick_stop, p::Mode::torque});
  run_ms();
  ASSERT_EQ(joint.state(), app::DriveState::quick_stop);
  send_torque(1.0f);
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::refused, 2);
  EXPECT_EQ(joint.command_counters().rejected, 2u);
}

TEST_F(CanEndpointRefusalTest, ASetpointOfTheOtherModeIsRefused) {
  enable(p::Mode::position);
  send_torque(1.0f);
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::refused, 1);
  host_send(p::StateCommand{p::Command::select_mode, p::Mode::torque});
  run_ms();
  send_position(0.1f);
  run_ms();
  expect_one_report(p::PositionSetpoint::can_id(kNode), p::ErrorReason::refused, 2);
  send_torque(1.0f);  // the mode's own kind is taken
  run_ms();
  EXPECT_TRUE(host_error_reports().empty());
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f);
}

TEST_F(CanEndpointRefusalTest, AStateCommandNotAllowedNowIsRefused) {
  host_send(p::StateCommand{p::Command::quick_stop, p::Mode::torque});  // disabled: nothing to stop
  run_ms();
  expect_one_report(p::StateCommand::can_id(kNode), p::ErrorReason::refused, 1);
  EXPECT_EQ(joint.state(), app::DriveState::disabled);
}

TEST_F(CanEndpointRefusalTest, AStaleSetpointIsAnsweredAsStale) {
  enable(p::Mode::torque);
  p::TorqueSetpoint sp;
  sp.torque_nm = 1.0f;
  sp.sequence = 7;
  host_send(sp);
  run_ms();
  sp.torque_nm = 2.0f;  // the same sequence number: a stale repeat
  host_send(sp);
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::stale, 1);
  EXPECT_FLOAT_EQ(joint.telemetry().torque_ref_nm, 1.0f);
}

TEST_F(CanEndpointRefusalTest, OneReportPerTickTheRestCounted) {
  enable(p::Mode::torque);
  for (int i = 0; i < 3; ++i) send_torque(45.0f);
  run_ms();
  expect_one_report(p::TorqueSetpoint::can_id(kNode), p::ErrorReason::refused, 3);
  // A frame the decoder rejects and a refusal in one tick: the decoder's report alone.
  const uint8_t bytes[2] = {0x10, 0x00};
  host_send_raw(p::TorqueSetpoint::can_id(kNode), bytes);
  send_torque(45.0f);
  run_ms();
  const std::vector<p::ErrorReport> reports = host_error_reports();
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0].reason, p::ErrorReason::wrong_length);
  EXPECT_EQ(endpoint.rejected_count(), 5u);
}

TEST_F(CanEndpointRefusalTest, ARefusedBroadcastIsCountedNotAnswered) {
  enable(p::Mode::torque);
  p::TorqueGroup g;
  g.group = 0;  // node 3 is slot 2
  g.sequence = 1;
  g.torque_nm = {0.5f, 1.0f, 40.5f, 2.0f};  // the group's range ends at 40.955 Nm
  host_send(g, p::kBroadcastNode);
  run_ms();
  EXPECT_TRUE(host_error_reports().empty());
  EXPECT_EQ(endpoint.rejected_count(), 1u);
  EXPECT_EQ(joint.command_counters().rejected, 1u);
}

// ---- Parameters ----------------------------------------------------------------------------

class CanEndpointParamTest : public CanEndpointTest {
 protected:
  // Sends a request, runs one tick, returns the answer (none if the joint stayed silent).
  std::optional<p::ParamResponse> read(p::ParamId id) {
    host_send(p::ParamRead{static_cast<uint16_t>(id)});
    run_ms();
    return host_last<p::ParamResponse>();
  }
  std::optional<p::ParamResponse> write(p::ParamId id, p::ParamType type, uint32_t bits) {
    return write_raw(static_cast<uint16_t>(id), type, bits);
  }
  std::optional<p::ParamResponse> write_raw(uint16_t id, p::ParamType type, uint32_t bits) {
    p::ParamWrite w;
    w.param_id = id;
    w.type = type;
    w.value = bits;
    host_send(w);
    run_ms(2);  // a joint parameter: prepared in the main loop after the first tick
    return host_last<p::ParamResponse>();
  }
  std::optional<p::ParamResponse> write_float(p::ParamId id, float v) {
    return write(id, p::ParamType::float32, p::param_bits(v));
  }
};

TEST_F(CanEndpointParamTest, EveryParameterOfTheSpecIsReadableWithItsType) {
  for (const p::ParamInfo& info : p::kParameters) {
    const auto r = read(static_cast<p::ParamId>(info.id));
    ASSERT_TRUE(r.has_value()) << info.name;
    EXPECT_EQ(r->status, p::ParamStatus::ok) << info.name;
    EXPECT_EQ(r->type, info.type) << info.name;
    EXPECT_EQ(r->param_id, info.id);
    if (info.writable && info.id != static_cast<uint16_t>(p::ParamId::store_parameters)) {
      EXPECT_TRUE(p::param_value_in_range(info, r->value))
          << info.name << ": the default must lie inside the spec's range";
    }
  }
}

TEST_F(CanEndpointParamTest, ReadsAnswerWhatTheJointRuns) {
  const auto kp = read(p::ParamId::pi_kp);
  ASSERT_TRUE(kp.has_value());
  EXPECT_EQ(p::param_float(kp->value), static_cast<float>(joint.config().control.pi.kp));
  const auto version = read(p::ParamId::firmware_version);
  ASSERT_TRUE(version.has_value());
  EXPECT_EQ(version->value, app::kFirmwareVersion);
  EXPECT_NE(app::kFirmwareVersion, 0u) << "the build passes the project version";
  const auto accepted = read(p::ParamId::rx_accepted_count);
  ASSERT_TRUE(accepted.has_value());
  EXPECT_EQ(accepted->value, 2u) << "the frames accepted before this read";
}

TEST_F(CanEndpointParamTest, AWriteWithTheDriveOffChangesTheRunningConfiguration) {
  const auto r = write_float(p::ParamId::pi_kp, 0.02f);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, p::ParamStatus::ok);
  EXPECT_EQ(p::param_float(r->value), 0.02f);
  EXPECT_EQ(joint.config().control.pi.kp, static_cast<double>(0.02f));
  const auto reaction = write(p::ParamId::command_timeout_reaction, p::ParamType::uint8, 2);
  ASSERT_TRUE(reaction.has_value());
  EXPECT_EQ(reaction->status, p::ParamStatus::ok);
  EXPECT_EQ(joint.config().safety.command_timeout_reaction, app::Reaction::hold_position);
  const auto offset =
      write(p::ParamId::torque_sensor_offset_code, p::ParamType::int32, p::param_bits(-1234));
  ASSERT_TRUE(offset.has_value());
  EXPECT_EQ(offset->status, p::ParamStatus::ok);
  EXPECT_EQ(joint.config().torque_sensor.offset_code, -1234);
}

TEST_F(CanEndpointParamTest, GainsDoNotChangeUnderARunningLoop) {
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  run_ms();
  ASSERT_EQ(joint.state(), app::DriveState::enabled);
  const double before = joint.config().control.pi.kp;
  const auto r = write_float(p::ParamId::pi_kp, 0.02f);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, p::ParamStatus::refused);
  EXPECT_EQ(p::param_float(r->value), static_cast<float>(before)) << "answers the value in force";
  EXPECT_EQ(joint.config().control.pi.kp, before);
  EXPECT_EQ(joint.state(), app::DriveState::enabled) << "a refused write changes nothing";
}

TEST_F(CanEndpointParamTest, BadWritesAreRefusedWithTheirReasonAndChangeNothing) {
  const app::JointConfig before = joint.config();
  struct Case {
    uint16_t id;
    p::ParamType type;
    uint32_t bits;
    p::ParamStatus expected;
  };
  const Case cases[] = {
      {200, p::ParamType::uint8, 1, p::ParamStatus::unknown_param},
      {static_cast<uint16_t>(p::ParamId::firmware_version), p::ParamType::uint32, 7,
       p::ParamStatus::read_only},
      {static_cast<uint16_t>(p::ParamId::pi_kp), p::ParamType::uint32, 1,
       p::ParamStatus::type_mismatch},
      {static_cast<uint16_t>(p::ParamId::pi_kp), p::ParamType::float32, p::param_bits(101.0f),
       p::ParamStatus::out_of_range},
      {static_cast<uint16_t>(p::ParamId::pi_kp), p::ParamType::float32,
       p::param_bits(std::numeric_limits<float>::quiet_NaN()), p::ParamStatus::out_of_range},
      {static_cast<uint16_t>(p::ParamId::compensation), p::ParamType::uint8, 3,
       p::ParamStatus::out_of_range},
      // In range for the parameter, inconsistent with another one: tau_r bound above the
      // over-torque limit, min angle above max angle.
      {static_cast<uint16_t>(p::ParamId::torque_ref_limit_nm), p::ParamType::float32,
       p::param_bits(100.0f), p::ParamStatus::refused},
      {static_cast<uint16_t>(p::ParamId::min_angle_rad), p::ParamType::float32, p::param_bits(4.0f),
       p::ParamStatus::refused},
      {static_cast<uint16_t>(p::ParamId::can_fd), p::ParamType::boolean, 1,
       p::ParamStatus::refused},  // the port is classic only
      {static_cast<uint16_t>(p::ParamId::store_parameters), p::ParamType::boolean, 1,
       p::ParamStatus::refused},  // no storage on this endpoint
  };
  for (const Case& c : cases) {
    const auto r = write_raw(c.id, c.type, c.bits);
    ASSERT_TRUE(r.has_value()) << c.id;
    EXPECT_EQ(r->status, c.expected) << "param " << c.id;
    EXPECT_EQ(r->param_id, c.id);
  }
  const app::JointConfig& after = joint.config();
  EXPECT_EQ(after.control.pi.kp, before.control.pi.kp);
  EXPECT_EQ(after.control.compensation, before.control.compensation);
  EXPECT_EQ(after.control.torque_ref_limit_nm, before.control.torque_ref_limit_nm);
  EXPECT_EQ(after.limits.min_angle_rad, before.limits.min_angle_rad);
  EXPECT_FALSE(endpoint.config().fd);
}

TEST_F(CanEndpointParamTest, EveryWritableParameterTakesItsRangeEndsOrRefusesThemConsistently) {
  for (const p::ParamInfo& info : p::kParameters) {
    if (!info.writable || info.id == static_cast<uint16_t>(p::ParamId::store_parameters) ||
        info.id == static_cast<uint16_t>(p::ParamId::can_fd)) {
      continue;
    }
    for (const double end : {info.min, info.max}) {
      const uint32_t bits =
          info.type == p::ParamType::float32 ? p::param_bits(static_cast<float>(end))
          : info.type == p::ParamType::int32 ? p::param_bits(static_cast<int32_t>(end))
                                             : static_cast<uint32_t>(end);
      const auto before = read(static_cast<p::ParamId>(info.id));
      ASSERT_TRUE(before.has_value());
      const auto r = write_raw(info.id, info.type, bits);
      ASSERT_TRUE(r.has_value()) << info.name;
      ASSERT_TRUE(r->status == p::ParamStatus::ok || r->status == p::ParamStatus::refused)
          << info.name << " = " << end;
      const auto now = read(static_cast<p::ParamId>(info.id));
      ASSERT_TRUE(now.has_value());
      if (r->status == p::ParamStatus::ok) {
        EXPECT_EQ(now->value, bits) << info.name << " = " << end << " reads back exactly";
      } else {
        EXPECT_EQ(now->value, before->value) << info.name << ": refused, unchanged";
      }
      write_raw(info.id, info.type, before->value);  // restore for the next parameter
    }
  }
}

TEST_F(CanEndpointParamTest, TelemetryRatesAndNodeId) {
  ASSERT_EQ(write(p::ParamId::telemetry_fast_divider, p::ParamType::uint16, 0)->status,
            p::ParamStatus::ok);
  run_ms(5);
  EXPECT_FALSE(host_last<p::TelemetryFast>().has_value()) << "0 = off";
  ASSERT_EQ(write(p::ParamId::telemetry_fast_divider, p::ParamType::uint16, 2)->status,
            p::ParamStatus::ok);
  int fast = 0;
  for (int i = 0; i < 10; ++i) {
    run_ms();
    fast += host_last<p::TelemetryFast>().has_value() ? 1 : 0;
  }
  EXPECT_EQ(fast, 5);
  const auto hb = write(p::ParamId::heartbeat_period_ms, p::ParamType::uint16, 250);
  ASSERT_EQ(hb->status, p::ParamStatus::ok);
  EXPECT_EQ(hb->value, 250u);
  EXPECT_EQ(endpoint.config().heartbeat_divider, 250u);
  const auto node = write(p::ParamId::node_id, p::ParamType::uint8, 9);
  ASSERT_EQ(node->status, p::ParamStatus::ok);
  EXPECT_EQ(node->value, 9u);
  EXPECT_EQ(endpoint.pending_node(), 9);
  EXPECT_EQ(read(p::ParamId::node_id)->value, 9u) << "still answering as node 3 until reset";
}

TEST_F(CanEndpointParamTest, StoreIsAnsweredWhenTheMainLoopHasStored) {
  app::CanEndpoint<hal::VirtualCanPort, app::Joint<FakeHal, float>> storing{
      joint_port, joint, app::CanEndpointConfig{.node = kNode, .storage_available = true}};
  p::ParamWrite w;
  w.param_id = static_cast<uint16_t>(p::ParamId::store_parameters);
  w.type = p::ParamType::boolean;
  w.value = 1;
  host_send(w);
  bus.advance_by(500);
  storing.service_rx(bus.now_us());
  bus.advance_by(500);
  EXPECT_FALSE(host_last<p::ParamResponse>().has_value()) << "not stored yet";
  ASSERT_TRUE(storing.take_store_request());
  EXPECT_FALSE(storing.take_store_request()) << "once per request";
  storing.complete_store(p::ParamStatus::storage_error);
  bus.advance_by(500);
  const auto r = host_last<p::ParamResponse>();
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->status, p::ParamStatus::storage_error);
}

// One binding (endpoint_parameters.hpp) serves param_read, param_write, the store and the load:
// what comes back after a store and a reboot is what param_read answered before it.
TEST_F(CanEndpointParamTest, EndpointParametersComeBackFromTheStoreAsParamReadAnsweredThem) {
  ASSERT_EQ(write(p::ParamId::node_id, p::ParamType::uint8, 17)->status, p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::telemetry_fast_divider, p::ParamType::uint16, 3)->status,
            p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::telemetry_slow_divider, p::ParamType::uint16, 40)->status,
            p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::heartbeat_period_ms, p::ParamType::uint16, 37)->status,
            p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::raw_stream, p::ParamType::boolean, 1)->status, p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::raw_stream, p::ParamType::boolean, 0)->status, p::ParamStatus::ok);
  ASSERT_EQ(write(p::ParamId::can_fd, p::ParamType::boolean, 1)->status, p::ParamStatus::refused)
      << "the port has no FD";
  sim::SimFlash flash = sim::SimFlash::stm32f405();
  app::ParamPersistence<sim::SimFlash> persistence(flash,
                                                   {.bank_a_sector = 10, .bank_b_sector = 11});
  ASSERT_TRUE(persistence.save(joint.config(), endpoint.parameters()).ok());
  app::JointConfig j = joint.config();
  app::CanEndpointConfig booted{};  // the defaults of the next boot
  ASSERT_EQ(persistence.load(j, booted).status, app::ParamLoadStatus::loaded);
  EXPECT_EQ(booted.node, 17) << "the node id as written";
  EXPECT_EQ(endpoint.config().node, kNode) << "in effect only after the reboot";
  EXPECT_EQ(booted.heartbeat_divider, 37);
  const uint32_t period_us = app::period_us_of(joint.config().control.period_s);
  int bound = 0;
  for (const p::ParamInfo& info : p::kParameters) {
    if (!app::is_endpoint_parameter(info.id)) continue;
    ++bound;
    uint32_t after = 0;
    ASSERT_TRUE(app::read_endpoint_parameter(booted, period_us, info.id, after)) << info.name;
    const auto before = read(static_cast<p::ParamId>(info.id));
    ASSERT_TRUE(before.has_value()) << info.name;
    EXPECT_EQ(after, before->value) << info.name;
  }
  EXPECT_EQ(bound, 6);
}

TEST_F(CanEndpointParamTest, AStoredFdSettingOnAPortWithoutFdRefusesOnlyTheFdWrite) {
  // can_fd = 1 loaded from a store made on an FD board: the other writes still go through.
  app::CanEndpoint<hal::VirtualCanPort, app::Joint<FakeHal, float>> loaded{
      joint_port, joint, app::CanEndpointConfig{.node = kNode, .fd = true}};
  p::ParamWrite w;
  w.param_id = static_cast<uint16_t>(p::ParamId::telemetry_slow_divider);
  w.type = p::ParamType::uint16;
  w.value = 7;
  host_send(w);
  w.param_id = static_cast<uint16_t>(p::ParamId::can_fd);
  w.type = p::ParamType::boolean;
  w.value = 1;
  host_send(w);
  bus.advance_by(500);
  loaded.service_rx(bus.now_us());
  bus.advance_by(500);
  EXPECT_EQ(loaded.config().telemetry_slow_divider, 7);
  EXPECT_EQ(host_last<p::ParamResponse>()->status, p::ParamStatus::refused) << "the FD write";
}

// ---- The raw-tick stream -------------------------------------------------------------------

struct RawTickCollector {
  std::optional<p::RawTick> raw;
  std::optional<p::RawTickTorque> torque;
  std::optional<p::RawTickOutput> output;
  void on(const p::RawTick& m, uint8_t) { raw = m; }
  void on(const p::RawTickTorque& m, uint8_t) { torque = m; }
  void on(const p::RawTickOutput& m, uint8_t) { output = m; }
  template <class M>
  void on(const M&, uint8_t) {}
};

TEST_F(CanEndpointParamTest, RawTickCarriesTheTicksInputsAndOutputBitExactly) {
  hal.motor_encoder.counts = -123456;  // from the first tick on: no jump, no over-speed
  hal.link_encoder.code = 0x5ABCD;     // 19-bit code (-1.83 rad)
  hal.torque_sensor.code = -4321;
  ASSERT_EQ(write(p::ParamId::raw_stream, p::ParamType::boolean, 1)->status, p::ParamStatus::ok);
  host_send(p::StateCommand{p::Command::enable, p::Mode::torque});
  p::TorqueSetpoint sp;
  sp.torque_nm = 1.5f;
  sp.sequence = ++seq;
  host_send(sp);
  run_ms(2);  // the enable takes effect from the tick after the one that takes it
  RawTickCollector v;
  hal::CanFrame f;
  while (host.receive(f) == hal::CanStatus::ok) p::decode_frame(f.id, f.payload(), v);
  const auto& [raw, torque, output] = v;
  ASSERT_TRUE(raw && torque && output);
  const auto tick = static_cast<uint8_t>(joint.telemetry().tick & 0xFF);
  EXPECT_EQ(raw->seq, tick);
  EXPECT_EQ(torque->seq, tick);
  EXPECT_EQ(output->seq, tick);
  EXPECT_EQ(raw->motor_counts, -123456);
  EXPECT_EQ(raw->link_code, 0x5ABCDu);
  EXPECT_EQ(torque->torque_code, -4321);
  EXPECT_EQ(std::bit_cast<uint32_t>(output->motor_torque_nm),
            std::bit_cast<uint32_t>(joint.telemetry().motor_torque_nm));
  EXPECT_EQ(std::bit_cast<uint32_t>(torque->applied_torque_nm),
            std::bit_cast<uint32_t>(hal.drive.last));
  EXPECT_NE(joint.telemetry().motor_torque_nm, 0.0f);
  EXPECT_EQ(output->command_count, joint.command_counters().taken() & 0xFF);
  EXPECT_EQ(output->command_count, 2) << "enable, setpoint (raw_stream is the endpoint's)";
}

}  // namespace
