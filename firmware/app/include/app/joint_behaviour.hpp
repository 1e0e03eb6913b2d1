// The joint's behaviour: what its tick does in each drive state (drive on or off, which loop,
// damping, holding, the quick stop's ramp), as one rule over the state, the mode, whether the
// quick stop holds and the fault's reaction. app::Joint keeps the rule's answer for its tick.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "app/joint_config.hpp"
#include "app/joint_types.hpp"
#include "control/joint_controller.hpp"

namespace tjc::app::behaviour {

// What the tick does in a state: behaviour_of() gives the rules. One byte of flags.
class Behaviour {
 public:
  enum : uint8_t { kActive = 1, kPosition = 2, kDamping = 4, kHolding = 8, kRamping = 16 };
  constexpr Behaviour() noexcept = default;  // off
  constexpr explicit Behaviour(unsigned bits) noexcept : bits_(static_cast<uint8_t>(bits)) {}
  constexpr bool active() const noexcept { return (bits_ & kActive) != 0; }  // drive on
  constexpr control::LoopMode loop() const noexcept {
    return (bits_ & kPosition) != 0 ? control::LoopMode::position : control::LoopMode::torque;
  }
  constexpr bool damping() const noexcept { return (bits_ & kDamping) != 0; }  // tau_r = -d q'
  // Position loop on hold_angle_ (loop() is position).
  constexpr bool holding() const noexcept { return (bits_ & kHolding) != 0; }
  // The quick-stop ramp: damping until slow enough to hold.
  constexpr bool ramping() const noexcept { return (bits_ & kRamping) != 0; }
  friend constexpr bool operator==(Behaviour, Behaviour) noexcept = default;

 private:
  uint8_t bits_ = 0;
};

// The behaviours there are (quick stop: the ramp until slow enough, then holding).
inline constexpr Behaviour kOff{0};
inline constexpr Behaviour kRunTorque{Behaviour::kActive};
inline constexpr Behaviour kRunPosition{Behaviour::kActive | Behaviour::kPosition};
inline constexpr Behaviour kDamp{Behaviour::kActive | Behaviour::kDamping};
inline constexpr Behaviour kHold{Behaviour::kActive | Behaviour::kPosition | Behaviour::kHolding};
inline constexpr Behaviour kRamp{Behaviour::kActive | Behaviour::kDamping | Behaviour::kRamping};

// The rules: what the tick does in each state (the mode counts only when enabled; quick stop,
// in the state or as a fault's reaction, ramps until it holds).
constexpr Behaviour behaviour_of(DriveState state, ControlMode mode, bool holding,
                                 Reaction reaction) noexcept {
  switch (state) {
    case DriveState::enabled:
      return mode == ControlMode::position ? kRunPosition : kRunTorque;
    case DriveState::quick_stop:
      return holding ? kHold : kRamp;
    case DriveState::fault:
      switch (reaction) {
        case Reaction::damp:
          return kDamp;
        case Reaction::hold_position:
          return kHold;
        case Reaction::quick_stop:
          return holding ? kHold : kRamp;
        case Reaction::zero_torque:
          break;
      }
      return kOff;
    case DriveState::disabled:
    case DriveState::ready:
      break;
  }
  return kOff;
}
constexpr std::size_t rule_index(DriveState state, ControlMode mode, bool holding,
                                 Reaction reaction) noexcept {
  return ((static_cast<std::size_t>(state) * 2u + static_cast<std::size_t>(mode)) * 2u +
          (holding ? 1u : 0u)) *
             4u +
         static_cast<std::size_t>(reaction);
}
// behaviour_of() for every combination (Joint::update_behaviour()).
inline constexpr std::size_t kRuleCount =
    std::size_t{5} * 2 * 2 * 4;  // state, mode, hold, reaction
inline constexpr std::array<Behaviour, kRuleCount> kRules = [] {
  std::array<Behaviour, kRuleCount> rules{};
  for (unsigned s = 0; s < 5; ++s) {
    for (unsigned m = 0; m < 2; ++m) {
      for (unsigned h = 0; h < 2; ++h) {
        for (unsigned r = 0; r < 4; ++r) {
          const auto state = static_cast<DriveState>(s);
          const auto mode = static_cast<ControlMode>(m);
          const auto reaction = static_cast<Reaction>(r);
          rules[rule_index(state, mode, h != 0, reaction)] =
              behaviour_of(state, mode, h != 0, reaction);
        }
      }
    }
  }
  return rules;
}();
constexpr bool fault_rules_ignore_the_mode() noexcept {
  for (unsigned h = 0; h < 2; ++h) {
    for (unsigned r = 0; r < 4; ++r) {
      const auto reaction = static_cast<Reaction>(r);
      if (behaviour_of(DriveState::fault, ControlMode::torque, h != 0, reaction) !=
          behaviour_of(DriveState::fault, ControlMode::position, h != 0, reaction)) {
        return false;
      }
    }
  }
  return true;
}
static_assert(fault_rules_ignore_the_mode());
// How the fault state starts with `reaction`.
constexpr Behaviour fault_rule(Reaction reaction) noexcept {
  return kRules[rule_index(DriveState::fault, ControlMode::torque, false, reaction)];
}

}  // namespace tjc::app::behaviour
