// The raw-tick stream as frames: assembled into ticks with their drive state, lost ticks filled
// and counted, frames that do not decode counted; a record cut into its rest and locked parts.
#include <gtest/gtest.h>

#include "commission/raw_stream.hpp"
#include "protocol/protocol.hpp"

namespace tjc::commission {
namespace {

namespace p = tjc::protocol;

template <class Msg>
void feed(RawTickAssembler& a, const Msg& m, uint8_t node = 1) {
  p::Frame f;
  ASSERT_EQ(p::encode_frame(m, node, false, f), p::EncodeStatus::ok);
  a.on_frame(f.id, std::span<const uint8_t>(f.data.data(), f.length));
}

// One classic-CAN tick: raw_tick, raw_tick_torque, raw_tick_output, telemetry_fast.
void tick(RawTickAssembler& a, uint32_t k, p::State state, bool torque_part = true) {
  p::RawTick r;
  r.seq = static_cast<uint8_t>(k);
  r.motor_counts = static_cast<int32_t>(10 * k) - 5;
  r.link_code = 1000 + k;
  feed(a, r);
  if (torque_part) {
    p::RawTickTorque t;
    t.seq = r.seq;
    t.torque_code = static_cast<int32_t>(3 * k);
    t.applied_torque_nm = 0.001f * static_cast<float>(k);
    feed(a, t);
  }
  p::RawTickOutput o;
  o.seq = r.seq;
  o.motor_torque_nm = 0.001f * static_cast<float>(k);
  feed(a, o);
  p::TelemetryFast tm;
  tm.seq = static_cast<uint8_t>(k & 0x0F);
  tm.state = state;
  feed(a, tm);
}

TEST(RawStream, AssemblesTicksFillsGapsAndCountsRejects) {
  RawTickAssembler a(1, 1e-3);
  for (uint32_t k = 250; k < 260; ++k) tick(a, k, p::State::disabled);  // seq wraps at 256
  for (uint32_t k = 263; k < 270; ++k) tick(a, k, p::State::enabled);   // 260..262 lost
  tick(a, 270, p::State::enabled, false);                               // half a tick
  tick(a, 271, p::State::enabled);
  // A raw_tick too short to decode, and another node's.
  a.on_frame(p::RawTick::can_id(1), std::span<const uint8_t>());
  p::RawTick other;
  feed(a, other, 2);
  a.flush();
  const auto& t = a.ticks();
  EXPECT_EQ(a.rejected(), 1u);
  EXPECT_EQ(a.filled(), 4u);  // three lost, one incomplete
  ASSERT_EQ(t.size(), 22u);   // 250..271
  for (size_t i = 0; i < 22; ++i) {
    const auto k = static_cast<int32_t>(250 + i);
    EXPECT_NEAR(t[i].t_s, 1e-3 * static_cast<double>(i), 1e-12);
    if (k != 270) {
      EXPECT_EQ(t[i].motor_counts, 10 * k - 5) << k;
      EXPECT_EQ(t[i].torque_code, 3 * k) << k;
    }
    EXPECT_EQ(t[i].state, k < 263 ? 0 : 2) << k;  // lost ticks hold the state before
  }
  EXPECT_EQ(t[11].link_code, 1261u);  // interpolated between 1259 and 1263
}

TEST(RawStream, SplitsARecordIntoRestAndLocked) {
  std::vector<RawTick> ticks(100);
  for (size_t i = 0; i < ticks.size(); ++i) {
    ticks[i].t_s = 1e-3 * static_cast<double>(i);
    // disabled 0..29, enabled 30..44 (a saturated try), disabled, enabled 60..94, disabled.
    const bool on = (i >= 30 && i < 45) || (i >= 60 && i < 95);
    ticks[i].state = static_cast<uint8_t>(on ? app::DriveState::enabled : app::DriveState::ready);
    ticks[i].motor_counts = static_cast<int32_t>(i);
  }
  RecordParts r = split_record(ticks, 20, 10);
  ASSERT_TRUE(r.problem.empty()) << r.problem;
  EXPECT_EQ(r.rest.size(), 30u);
  ASSERT_EQ(r.locked.size(), 35u);  // the last try
  EXPECT_EQ(r.locked.front().motor_counts, 60);
  EXPECT_EQ(r.locked.front().t_s, 0.0);
  EXPECT_NE(split_record(ticks, 40, 10).problem.find("no rest record"), std::string::npos);
  EXPECT_NE(split_record(ticks, 20, 50).problem.find("no locked record"), std::string::npos);
}

}  // namespace
}  // namespace tjc::commission
