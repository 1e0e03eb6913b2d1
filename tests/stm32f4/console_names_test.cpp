// The board console's names of the joint's state, mode and faults (console_names.hpp): the
// spec's names, as jointctl and can_replay print them.
#include "console_names.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <string_view>

#include "protocol/protocol.hpp"

namespace {

// The text sink the board's target::Text stands for.
struct StringText {
  std::string s;
  StringText& operator<<(std::string_view v) {
    s.append(v);
    return *this;
  }
  StringText& operator<<(uint32_t v) {
    s.append(std::to_string(v));
    return *this;
  }
};

std::string faults(uint32_t bits) {
  StringText t;
  return tjc::board::put_fault_names(t, bits).s;
}

TEST(ConsoleNames, FaultBitsByTheSpecsNames) {
  EXPECT_EQ(faults(0), "none");
  // The QEMU self-test's tick 2000: bits 12 and 14.
  EXPECT_EQ(faults(20480), "dob_bound|control_overrun");
  EXPECT_EQ(faults(1u << 15 | 1u), "over_torque|watchdog_reset");
  EXPECT_EQ(faults(1u << 16 | 1u << 31), "bit16|bit31");
  // Every fault the spec names, alone, by its name in the generated tables.
  int named = 0;
  for (const tjc::protocol::EnumValueInfo& v : tjc::protocol::kEnumValues) {
    if (v.enum_name != "fault") continue;
    EXPECT_EQ(faults(1u << v.value), std::string(v.name));
    ++named;
  }
  EXPECT_EQ(named, 16);
}

TEST(ConsoleNames, StateModeAndFaults) {
  tjc::app::Telemetry tm;
  tm.state = tjc::app::DriveState::fault;
  tm.mode = tjc::app::ControlMode::position;
  tm.faults = 20480;
  StringText t;
  EXPECT_EQ(tjc::board::put_joint_status(t, tm).s,
            "state=fault mode=position faults=dob_bound|control_overrun");
  tm.state = tjc::app::DriveState::quick_stop;
  tm.mode = tjc::app::ControlMode::torque;
  tm.faults = 0;
  StringText u;
  EXPECT_EQ(tjc::board::put_joint_status(u, tm).s, "state=quick_stop mode=torque faults=none");
}

TEST(ConsoleNames, StatusLineOnlyOnChange) {
  tjc::board::StatusLine line;
  tjc::app::Telemetry tm;
  EXPECT_TRUE(line.changed(tm));  // the first: the state at the main loop's start
  EXPECT_FALSE(line.changed(tm));
  tm.link_angle_rad = 1.0f;  // not state, mode or faults
  EXPECT_FALSE(line.changed(tm));
  tm.mode = tjc::app::ControlMode::position;
  EXPECT_TRUE(line.changed(tm));
  EXPECT_FALSE(line.changed(tm));
  tm.faults = 1u << 15;
  EXPECT_TRUE(line.changed(tm));
  tm.state = tjc::app::DriveState::fault;
  EXPECT_TRUE(line.changed(tm));
  EXPECT_FALSE(line.changed(tm));
}

}  // namespace
