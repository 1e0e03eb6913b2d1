// The joint's state, mode and latched faults as the console prints them: by the protocol spec's
// names (the generated to_string of its enums state, mode and fault), so the console says what
// jointctl and can_replay say and cannot drift from them. Header-only over any text sink with
// << for std::string_view and uint32_t (target::Text on the board; a string in the host tests).
#pragma once

#include <cstdint>
#include <string_view>

#include "app/joint_types.hpp"
#include "protocol/joint_protocol.hpp"

namespace tjc::board {

// The app's enums carry the spec's values (joint_protocol.toml: "the values of app::DriveState").
static_assert(static_cast<uint8_t>(app::DriveState::fault) ==
              static_cast<uint8_t>(protocol::State::fault));
static_assert(static_cast<uint8_t>(app::DriveState::quick_stop) ==
              static_cast<uint8_t>(protocol::State::quick_stop));
static_assert(static_cast<uint8_t>(app::ControlMode::position) ==
              static_cast<uint8_t>(protocol::Mode::position));

// The latched fault bits joined by '|' ("over_torque|control_overrun"), "none" for no bit, and
// "bitK" for a bit the spec gives no name.
template <class Text>
Text& put_fault_names(Text& t, uint32_t faults) {
  if (faults == 0) return t << std::string_view("none");
  bool first = true;
  for (uint32_t bit = 0; bit < 32; ++bit) {
    if ((faults & (uint32_t{1} << bit)) == 0) continue;
    if (!first) t << std::string_view("|");
    first = false;
    const auto fault = static_cast<protocol::Fault>(bit);
    if (protocol::is_valid(fault)) {
      t << protocol::to_string(fault);
    } else {
      t << std::string_view("bit") << bit;
    }
  }
  return t;
}

// "state=fault mode=torque faults=over_torque" ("?" for a value the spec does not name).
template <class Text>
Text& put_joint_status(Text& t, const app::Telemetry& tm) {
  t << std::string_view("state=") << protocol::to_string(static_cast<protocol::State>(tm.state))
    << std::string_view(" mode=") << protocol::to_string(static_cast<protocol::Mode>(tm.mode))
    << std::string_view(" faults=");
  return put_fault_names(t, tm.faults);
}

// The console's "joint: ..." line, printed by the main loop when the state, the mode or the
// latched faults change (and once at its start).
class StatusLine {
 public:
  // True when tm's state, mode or faults differ from the last changed() that returned true.
  bool changed(const app::Telemetry& tm) {
    const auto now = static_cast<uint32_t>(static_cast<uint32_t>(tm.state) |
                                           static_cast<uint32_t>(tm.mode) << 8 |
                                           static_cast<uint32_t>(tm.faults) << 16);
    if (printed_ && now == last_) return false;
    printed_ = true;
    last_ = now;
    return true;
  }

 private:
  bool printed_ = false;
  uint32_t last_ = 0;
};

}  // namespace tjc::board
