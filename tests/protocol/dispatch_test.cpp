// decode_frame: dispatch by function code to the visitor, node scopes, unknown ids, visitors that
// take only some messages, and the error policy around it (what is answered, what is counted).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "protocol_test_support.hpp"

namespace {

using namespace tjc::protocol;
using namespace tjc::protocol::test;

struct Recorder {
  int calls = 0;
  std::string_view last;
  uint8_t node = 0xFF;
  template <class Msg>
  void on(const Msg&, uint8_t n) {
    ++calls;
    last = Msg::kName;
    node = n;
  }
};

// What a joint's receive path would take: only what the host sends it.
struct JointSide {
  int setpoints = 0;
  float torque = 0;
  void on(const TorqueSetpoint& m, uint8_t) { ++setpoints, torque = m.torque_nm; }
};

std::array<uint8_t, kMaxFdLength> encoded(const auto& m, bool fd, uint8_t& length) {
  std::array<uint8_t, kMaxFdLength> buf{};
  EXPECT_EQ(encode(m, buf, fd, &length), EncodeStatus::ok);
  return buf;
}

TEST(Dispatch, EveryMessageReachesItsVisitorWithItsNode) {
  for_each_message_type([](auto type) {
    using Msg = typename decltype(type)::type;
    for (const bool fd : {false, true}) {
      for (const uint8_t node : {uint8_t{0}, uint8_t{1}, uint8_t{17}, uint8_t{63}}) {
        if (!Msg::node_allowed(node)) continue;
        uint8_t length = 0;
        const auto buf = encoded(Msg{}, fd, length);
        Recorder r;
        EXPECT_EQ(decode_frame(Msg::can_id(node), std::span<const uint8_t>(buf.data(), length), r),
                  DecodeStatus::ok)
            << Msg::kName;
        EXPECT_EQ(r.calls, 1);
        EXPECT_EQ(r.last, Msg::kName);
        EXPECT_EQ(r.node, node);
      }
    }
  });
}

TEST(Dispatch, NodesOutsideTheMessageScopeAreUnknownIds) {
  for_each_message_type([](auto type) {
    using Msg = typename decltype(type)::type;
    uint8_t length = 0;
    const auto buf = encoded(Msg{}, false, length);
    for (unsigned node = 0; node <= kMaxNode; ++node) {
      const auto n = static_cast<uint8_t>(node);
      Recorder r;
      const DecodeStatus s =
          decode_frame(Msg::can_id(n), std::span<const uint8_t>(buf.data(), length), r);
      EXPECT_EQ(s, node_in_scope(Msg::kNodes, n) ? DecodeStatus::ok : DecodeStatus::unknown_id)
          << Msg::kName << " node " << node;
      EXPECT_EQ(r.calls, s == DecodeStatus::ok ? 1 : 0);
    }
  });
  // The scopes themselves.
  EXPECT_FALSE(TorqueSetpoint::node_allowed(0));
  EXPECT_TRUE(TorqueGroup::node_allowed(0));
  EXPECT_FALSE(TorqueGroup::node_allowed(1));
  EXPECT_TRUE(StateCommand::node_allowed(0) && StateCommand::node_allowed(63));
  EXPECT_FALSE(TelemetryFast::node_allowed(0));
}

TEST(Dispatch, FunctionCodesNotInTheSpecAndExtendedIdsAreUnknown) {
  const std::array<uint8_t, 8> data{};
  int reserved = 0;
  for (unsigned fn = 0; fn < kFunctionCount; ++fn) {
    if (find_message(static_cast<uint8_t>(fn)) != nullptr) continue;
    ++reserved;
    for (unsigned node = 0; node <= kMaxNode; ++node) {
      for (std::size_t n = 0; n <= data.size(); ++n) {
        Recorder r;
        EXPECT_EQ(decode_frame(make_can_id(static_cast<uint8_t>(fn), static_cast<uint8_t>(node)),
                               std::span<const uint8_t>(data.data(), n), r),
                  DecodeStatus::unknown_id);
        EXPECT_EQ(r.calls, 0);
      }
    }
  }
  EXPECT_EQ(reserved, static_cast<int>(kFunctionCount - kMessages.size()));
  Recorder r;
  for (const uint32_t id : {0x800u, 0x801u, 0x1FFFFFFFu, 0xFFFFFFFFu}) {
    EXPECT_EQ(decode_frame(id, data, r), DecodeStatus::unknown_id) << id;
  }
  EXPECT_EQ(r.calls, 0);
}

TEST(Dispatch, DecodeErrorsPropagateAndTheVisitorIsNotCalled) {
  Recorder r;
  const std::array<uint8_t, 8> zeros{};
  EXPECT_EQ(decode_frame(TorqueSetpoint::can_id(3), std::span<const uint8_t>(zeros.data(), 2), r),
            DecodeStatus::wrong_length);
  std::array<uint8_t, 1> cmd{0x0F};  // command 15: not a command
  EXPECT_EQ(decode_frame(StateCommand::can_id(3), cmd, r), DecodeStatus::bad_enum);
  std::array<uint8_t, 3> sp{0x00, 0x80, 0x00};  // torque raw -32768: below -65.5 Nm
  EXPECT_EQ(decode_frame(TorqueSetpoint::can_id(3), sp, r), DecodeStatus::out_of_range);
  EXPECT_EQ(r.calls, 0);
}

TEST(Dispatch, AVisitorWithoutAnOverloadIgnoresTheMessageWithoutDecodingIt) {
  JointSide joint;
  TorqueSetpoint sp;
  sp.torque_nm = 2.5f;
  uint8_t length = 0;
  const auto buf = encoded(sp, false, length);
  EXPECT_EQ(
      decode_frame(TorqueSetpoint::can_id(4), std::span<const uint8_t>(buf.data(), length), joint),
      DecodeStatus::ok);
  EXPECT_EQ(joint.setpoints, 1);
  EXPECT_EQ(joint.torque, 2.5f);
  // Another joint's telemetry, even a malformed one, is not this receiver's business.
  const std::array<uint8_t, 3> junk{1, 2, 3};
  EXPECT_EQ(decode_frame(TelemetryFast::can_id(2), junk, joint), DecodeStatus::ignored);
  EXPECT_EQ(joint.setpoints, 1);
}

TEST(Dispatch, EncodeFrameChecksTheNodeAndFillsIdLengthAndFormat) {
  Frame f;
  TorqueSetpoint sp;
  EXPECT_EQ(encode_frame(sp, 0, false, f), EncodeStatus::bad_node);
  EXPECT_EQ(encode_frame(sp, 64, false, f), EncodeStatus::bad_node);
  ASSERT_EQ(encode_frame(sp, 5, false, f), EncodeStatus::ok);
  EXPECT_EQ(f.id, (3u << 6) | 5u);
  EXPECT_EQ(f.length, 3);
  EXPECT_FALSE(f.fd);
  TorqueGroup g;
  ASSERT_EQ(encode_frame(g, kBroadcastNode, true, f), EncodeStatus::ok);
  EXPECT_EQ(f.id, 2u << 6);
  EXPECT_EQ(f.length, 16);
  EXPECT_TRUE(f.fd);
  g.torque_nm[0] = 99.0f;
  EXPECT_EQ(encode_frame(g, kBroadcastNode, false, f), EncodeStatus::out_of_range);
  EXPECT_EQ(f.id, 2u << 6);  // unchanged
}

// The example in docs/PROTOCOL.md ("Using the codec"), as written there.
TEST(Dispatch, TheDocumentedExampleWorksAsDocumented) {
  uint8_t seq = 9;
  TorqueSetpoint sp;
  sp.torque_nm = 1.25f;
  sp.sequence = seq++;
  Frame frame;
  ASSERT_EQ(encode_frame(sp, 3, /*fd=*/false, frame), EncodeStatus::ok);
  EXPECT_EQ(frame.id, 0x0C3u);
  EXPECT_EQ(frame.length, 3);
  EXPECT_EQ(frame.data[0], 0x71);
  EXPECT_EQ(frame.data[1], 0x02);
  EXPECT_EQ(frame.data[2], 9);

  struct Telemetry {
    int fast = 0, heartbeats = 0;
    void on(const TelemetryFast&, uint8_t) { ++fast; }
    void on(const Heartbeat&, uint8_t) { ++heartbeats; }
  } visitor;
  Frame rx;
  TelemetryFast t;
  t.joint_torque_nm = 3.0f;
  ASSERT_EQ(encode_frame(t, 2, false, rx), EncodeStatus::ok);
  EXPECT_EQ(decode_frame(rx.id, std::span<const uint8_t>(rx.data.data(), rx.length), visitor),
            DecodeStatus::ok);
  EXPECT_EQ(
      decode_frame(frame.id, std::span<const uint8_t>(frame.data.data(), frame.length), visitor),
      DecodeStatus::ignored);  // a setpoint: no on() for it
  EXPECT_EQ(visitor.fast, 1);
  EXPECT_EQ(visitor.heartbeats, 0);
}

TEST(ErrorPolicy, OnlyRejectedHostFramesAddressedToThisJointAreAnswered) {
  constexpr uint8_t own = 7;
  EXPECT_TRUE(should_answer_error(TorqueSetpoint::can_id(own), own));
  EXPECT_TRUE(should_answer_error(ParamWrite::can_id(own), own));
  EXPECT_TRUE(should_answer_error(make_can_id(31, own), own));        // function not in the spec
  EXPECT_FALSE(should_answer_error(TorqueSetpoint::can_id(8), own));  // another joint's
  EXPECT_FALSE(should_answer_error(StateCommand::can_id(kBroadcastNode), own));
  EXPECT_FALSE(should_answer_error(TorqueGroup::can_id(kBroadcastNode), own));
  EXPECT_FALSE(should_answer_error(TelemetryFast::can_id(own), own));  // joint->host
  EXPECT_FALSE(should_answer_error(0x800u | TorqueSetpoint::can_id(own), own));
  EXPECT_FALSE(should_answer_error(TorqueSetpoint::can_id(0), 0));
}

TEST(ErrorPolicy, ReasonsReportsAndCounters) {
  EXPECT_EQ(to_error_reason(DecodeStatus::wrong_length), ErrorReason::wrong_length);
  EXPECT_EQ(to_error_reason(DecodeStatus::out_of_range), ErrorReason::out_of_range);
  EXPECT_EQ(to_error_reason(DecodeStatus::bad_enum), ErrorReason::bad_enum);
  EXPECT_EQ(to_error_reason(DecodeStatus::unknown_id), ErrorReason::unknown_id);

  const ErrorReport r =
      make_error_report(TorqueSetpoint::can_id(7), ErrorReason::wrong_length, 5, 42);
  EXPECT_EQ(r.rejected_id, TorqueSetpoint::can_id(7));
  EXPECT_EQ(r.received_length, 5);
  EXPECT_EQ(r.rejected_count, 42);
  std::array<uint8_t, 8> buf{};
  EXPECT_EQ(encode(r, buf, false, nullptr), EncodeStatus::ok);
  EXPECT_EQ(make_error_report(0x7FF, ErrorReason::unknown_id, 200, 0).received_length, 64);

  RxCounters c;
  for (const DecodeStatus s :
       {DecodeStatus::ok, DecodeStatus::ok, DecodeStatus::ignored, DecodeStatus::wrong_length,
        DecodeStatus::out_of_range, DecodeStatus::bad_enum, DecodeStatus::unknown_id}) {
    c.count(s);
  }
  EXPECT_EQ(c.accepted, 2u);
  EXPECT_EQ(c.ignored, 1u);
  EXPECT_EQ(c.rejected(), 4u);
  EXPECT_EQ(to_string(DecodeStatus::bad_enum), "bad_enum");
  EXPECT_EQ(to_string(EncodeStatus::out_of_range), "out_of_range");
  EXPECT_EQ(to_string(State::quick_stop), "quick_stop");
}

TEST(ErrorPolicy, StateAndModeMatchTheApplicationsValues) {
  // app::DriveState and app::ControlMode use these numbers (firmware/app/include/app/joint.hpp);
  // the protocol does not include the app, so the numbers are pinned here.
  EXPECT_EQ(static_cast<int>(State::disabled), 0);
  EXPECT_EQ(static_cast<int>(State::ready), 1);
  EXPECT_EQ(static_cast<int>(State::enabled), 2);
  EXPECT_EQ(static_cast<int>(State::quick_stop), 3);
  EXPECT_EQ(static_cast<int>(State::fault), 4);
  EXPECT_EQ(static_cast<int>(Mode::torque), 0);
  EXPECT_EQ(static_cast<int>(Mode::position), 1);
}

}  // namespace
