// The host library against the firmware's application over the in-process bus: simulated joints
// (the SIL plant, Joint and CanEndpoint), with lost and delayed frames.
#include "joint_client.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "sil_transport.hpp"

namespace {

using namespace tjc;
namespace p = tjc::protocol;

class JointClientTest : public ::testing::Test {
 protected:
  explicit JointClientTest(std::vector<uint8_t> nodes = {1, 2})
      : transport(sil::default_config(), nodes, {}), client(transport) {}
  sil::SilBus& world() { return transport.world(); }

  client::SilTransport transport;
  client::JointClient client;
};

TEST_F(JointClientTest, DiscoversEveryJointWithItsVersion) {
  const auto nodes = client.discover();
  ASSERT_TRUE(nodes) << nodes.error().message;
  ASSERT_EQ(nodes->size(), 2u);
  EXPECT_EQ((*nodes)[0].node, 1);
  EXPECT_EQ((*nodes)[1].node, 2);
  for (const auto& n : *nodes) {
    EXPECT_TRUE(n.compatible());
    EXPECT_TRUE(n.raw_capable);
  }
}

TEST_F(JointClientTest, EnableCommandAndReadTelemetry) {
  ASSERT_TRUE(client.select_mode(1, p::Mode::torque));
  ASSERT_TRUE(client.enable(1));
  EXPECT_EQ(world().board(0).joint().state(), app::DriveState::enabled);
  EXPECT_EQ(world().board(1).joint().state(), app::DriveState::disabled) << "only node 1";
  for (int i = 0; i < 300; ++i) {  // 0.3 s of 2 Nm at 1 kHz
    ASSERT_TRUE(client.torque(1, 2.0f));
    client.listen(1000);
  }
  const auto t = client.next_telemetry(1);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->state, p::State::enabled);
  EXPECT_NEAR(t->joint_torque_nm, 2.0f, 0.3f) << "the free link accelerates under 2 Nm";
  ASSERT_TRUE(client.disable(1));
  EXPECT_EQ(world().board(0).joint().state(), app::DriveState::disabled);
}

TEST_F(JointClientTest, PositionModeWithTheTunedGainsSetOverTheBus) {
  // Table 2's PD gains ring for seconds and sag under gravity; configs/tuned.toml's gains and
  // the gravity feed-forward m g lc, written as parameters, settle in a fraction of a second.
  const sim::PlantParams& plant = world().board(0).sim().plant().params();
  const double mgl = plant.link_mass_kg * plant.gravity_m_s2 * plant.link_com_m;
  const std::pair<p::ParamId, double> tuned[] = {{p::ParamId::pi_kp, 0.05},
                                                 {p::ParamId::pi_ki, 0.3},
                                                 {p::ParamId::pd_kp_nm_per_rad, 60},
                                                 {p::ParamId::pd_kd_nm_s_per_rad, 6},
                                                 {p::ParamId::gravity_torque_nm, mgl}};
  for (const auto& [id, value] : tuned) {
    const auto r =
        client.set_param(1, static_cast<uint16_t>(id), p::param_bits(static_cast<float>(value)));
    ASSERT_TRUE(r) << r.error().message;
  }
  ASSERT_TRUE(client.select_mode(1, p::Mode::position));
  ASSERT_TRUE(client.enable(1));
  for (int i = 0; i < 1500; ++i) {
    ASSERT_TRUE(client.position(1, 0.5f));
    client.listen(1000);
  }
  const auto t = client.next_telemetry(1);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->mode, p::Mode::position);
  EXPECT_NEAR(t->link_angle_rad, 0.5f, 0.02f);
}

TEST_F(JointClientTest, SilenceAfterEnableIsAFaultThatOnlyClearFaultsReleases) {
  ASSERT_TRUE(client.enable(1));
  client.listen(100'000);  // no setpoints: the 50 ms command timeout trips
  const client::Status again = client.enable(1);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, client::ErrorCode::fault);
  EXPECT_NE(again.error().message.find("command_timeout"), std::string::npos)
      << again.error().message;
  const client::Status disable = client.disable(1);
  ASSERT_FALSE(disable);
  EXPECT_EQ(disable.error().code, client::ErrorCode::fault);
  ASSERT_TRUE(client.clear_faults(1));
  ASSERT_TRUE(client.enable(1));
}

TEST_F(JointClientTest, QuickStopFromEnabledOnly) {
  const client::Status refused = client.quick_stop(1);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, client::ErrorCode::refused);
  EXPECT_NE(refused.error().message.find("stays disabled"), std::string::npos);
  ASSERT_TRUE(client.enable(1));
  ASSERT_TRUE(client.quick_stop(1));
  EXPECT_EQ(world().board(0).joint().state(), app::DriveState::quick_stop);
}

TEST_F(JointClientTest, ParametersRoundTripAndRefusals) {
  const p::ParamInfo* kp = client::JointClient::find_param("pi_kp");
  ASSERT_NE(kp, nullptr);
  const auto bits = client::JointClient::parse_param_value(*kp, "0.02");
  ASSERT_TRUE(bits);
  const auto written = client.set_param(1, kp->id, *bits);
  ASSERT_TRUE(written) << written.error().message;
  EXPECT_FLOAT_EQ(p::param_float(written->bits), 0.02f);
  EXPECT_EQ(world().board(0).joint().config().control.pi.kp, static_cast<double>(0.02f));
  const auto read = client.get_param(1, kp->id);
  ASSERT_TRUE(read);
  EXPECT_EQ(read->bits, *bits);
  EXPECT_EQ(read->to_string(), "0.0199999996 Nm/Nm");

  // Checked on the host before sending: range and syntax.
  const auto too_big = client::JointClient::parse_param_value(*kp, "500");
  ASSERT_FALSE(too_big);
  EXPECT_EQ(too_big.error().code, client::ErrorCode::invalid_argument);
  EXPECT_NE(too_big.error().message.find("outside 0..100"), std::string::npos);
  EXPECT_FALSE(client::JointClient::parse_param_value(*kp, "0.02x"));
  EXPECT_EQ(client::JointClient::find_param("no_such_param"), nullptr);
  EXPECT_EQ(client::JointClient::find_param("18"), kp);

  // Refused by the joint: gains do not change under a running loop.
  ASSERT_TRUE(client.enable(1));
  ASSERT_TRUE(client.torque(1, 0.0f));
  const auto refused = client.set_param(1, kp->id, p::param_bits(0.03f));
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, client::ErrorCode::refused);
  EXPECT_EQ(world().board(0).joint().config().control.pi.kp, static_cast<double>(0.02f));
}

TEST_F(JointClientTest, LatencyOfTheEchoIsTheBusPlusTheWaitForTheNextServiceCall) {
  world().bus().set_latency(200, 0);  // each way
  const auto st = client.latency(1, 50);
  ASSERT_TRUE(st) << st.error().message;
  EXPECT_EQ(st->received, 50);
  // 2 x 200 us latency + the two frames (~80 and ~130 us at 1 Mbit/s) + up to one period waiting
  // for the joint's next service_rx + waiting behind the two joints' telemetry on the bus.
  EXPECT_GE(st->min_us, 400 + 80 + 130);
  EXPECT_LE(st->max_us, 400 + 80 + 130 + 1000 + 4 * 135);
}

TEST_F(JointClientTest, LostFramesAreRetriedForIdempotentRequests) {
  world().bus().set_loss_probability(0.3);
  int ok = 0;
  for (int i = 0; i < 20; ++i) {
    const auto v = client.get_param(2, static_cast<uint16_t>(p::ParamId::pi_ki));
    if (v) ++ok;
  }
  // 3 attempts, each lost with probability 1 - 0.7^2 = 0.51: about 87 % of reads succeed.
  EXPECT_GE(ok, 12);
  const auto st = client.latency(2, 100);
  ASSERT_TRUE(st);
  EXPECT_LT(st->received, 70) << "echoes are counted, not retried";
  EXPECT_GT(st->received, 30);
}

TEST_F(JointClientTest, ADeadBusIsATimeoutWithAMessage) {
  world().bus().set_loss_probability(1.0);
  const auto v = client.get_param(1, static_cast<uint16_t>(p::ParamId::pi_ki));
  ASSERT_FALSE(v);
  EXPECT_EQ(v.error().code, client::ErrorCode::timeout);
  EXPECT_NE(v.error().message.find("does not answer"), std::string::npos);
  const client::Status e = client.enable(1);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, client::ErrorCode::timeout);
  const auto nodes = client.discover();
  ASSERT_TRUE(nodes);
  EXPECT_TRUE(nodes->empty());
}

TEST_F(JointClientTest, DelayedFramesDoNotConfuseTheStateWait) {
  world().bus().set_latency(5000, 3000);  // 5-8 ms each way: telemetry from before the command
  ASSERT_TRUE(client.enable(1)) << "arrives after it was sent";
  ASSERT_TRUE(client.disable(1));
  ASSERT_TRUE(client.enable(1));
}

TEST(FaultNames, NamesEveryBitWithTheSpecsNames) {
  EXPECT_EQ(client::fault_names(0), "none");
  EXPECT_EQ(client::fault_names(app::kFaultCommandTimeout | app::kFaultOverTorque),
            "over_torque,command_timeout");
  EXPECT_EQ(client::fault_names(app::kFaultWatchdogReset | app::kFaultCanBusOff),
            "can_bus_off,watchdog_reset");
  // Every bit of the 16-bit fault word has its name from the spec (enum fault), none is unknown.
  for (unsigned bit = 0; bit < 16; ++bit) {
    const std::string name = client::fault_names(static_cast<uint16_t>(1u << bit));
    EXPECT_EQ(name, std::string(app::kFaultTable[bit].name)) << "bit " << bit;
    EXPECT_EQ(name.find("0x"), std::string::npos);
  }
}

}  // namespace

namespace {

// jointctl prints a refusal by name from the codec's tables (issue 19).
TEST(ErrorReportText, NamesTheRejectedMessageAndTheReason) {
  tjc::protocol::ErrorReport r;
  r.rejected_id = static_cast<uint16_t>(tjc::protocol::TorqueSetpoint::can_id(1));
  r.reason = tjc::protocol::ErrorReason::refused;
  r.received_length = 4;
  const std::string text = tjc::client::describe(r);
  EXPECT_NE(text.find("rejected torque_setpoint"), std::string::npos) << text;
  EXPECT_NE(text.find(": refused"), std::string::npos) << text;
  EXPECT_NE(text.find("4 bytes"), std::string::npos) << text;
  r.rejected_id = static_cast<uint16_t>(tjc::protocol::PositionSetpoint::can_id(2));
  r.reason = tjc::protocol::ErrorReason::stale;
  EXPECT_NE(tjc::client::describe(r).find("position_setpoint"), std::string::npos);
  EXPECT_NE(tjc::client::describe(r).find("stale"), std::string::npos);
  r.rejected_id = 0x7FF;  // function 31: none in the spec
  EXPECT_NE(tjc::client::describe(r).find("unknown message"), std::string::npos);
}

}  // namespace
