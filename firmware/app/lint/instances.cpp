// Every member of the application's class templates instantiated once, over two minimal HAL
// bundles that between them take each `if constexpr` branch of the tick (a 64-bit clock and a
// drive reply the joint checks; a 32-bit clock, a drive whose reply is always finite and a tick
// probe), in float and in Q16. No other host unit under firmware/ includes these headers, so
// without this one the host build would not compile them with the project's warnings and
// scripts/lint.sh (clang-tidy, cppcheck) would not read them. Nothing links it.
#include <cstdint>
#include <span>

#include "app/can_endpoint.hpp"
#include "app/joint.hpp"
#include "app/param_persistence.hpp"
#include "app/param_store_flow.hpp"
#include "control/fixed_point.hpp"
#include "hal/can_port.hpp"
#include "hal/flash.hpp"
#include "hal/joint_hal.hpp"

namespace tjc::app::lint {

struct MotorEncoder {
  int32_t counts = 0;
  int32_t read_counts() const noexcept { return counts; }
};
struct LinkEncoder {
  uint32_t code = 0;
  uint32_t read_code() const noexcept { return code; }
  uint32_t counts_per_rev() const noexcept { return 1u << 19; }
};
struct TorqueSensor {
  int32_t code = 0;
  int32_t read_code() const noexcept { return code; }
  int32_t full_scale_code() const noexcept { return 32767; }
};
struct Drive {
  float last = 0;
  float apply(float nm) noexcept { return last = nm; }
  void disable() noexcept { last = 0; }
};
struct FiniteDrive : Drive {
  static constexpr bool kReplyAlwaysFinite = true;
};
struct Clock {
  uint64_t us = 0;
  uint64_t now_us() const noexcept { return us; }
};
struct LowWordClock : Clock {
  uint32_t now_us32() const noexcept { return static_cast<uint32_t>(us); }
};
struct TickProbe {
  uint32_t actuations = 0;
  void actuated() noexcept { ++actuations; }
};

struct PlainHal {
  MotorEncoder motor_encoder;
  LinkEncoder link_encoder;
  TorqueSensor torque_sensor;
  Drive drive;
  Clock clock;
};
struct BoardLikeHal {
  MotorEncoder motor_encoder;
  LinkEncoder link_encoder;
  TorqueSensor torque_sensor;
  FiniteDrive drive;
  LowWordClock clock;
  TickProbe tick_probe;
};
static_assert(hal::JointHal<PlainHal> && hal::JointHal<BoardLikeHal>);
static_assert(hal::LowWordClock<LowWordClock> && hal::FiniteReplyDrive<FiniteDrive>);
static_assert(hal::HasTickProbe<BoardLikeHal> && !hal::HasTickProbe<PlainHal>);

// A port that takes every frame and never receives one.
struct Port {
  hal::CanStatus send(const hal::CanFrame& /*frame*/) noexcept { return hal::CanStatus::ok; }
  hal::CanStatus receive(hal::CanFrame& /*frame*/) noexcept { return hal::CanStatus::would_block; }
  bool set_filters(std::span<const hal::CanFilter> /*filters*/) noexcept { return true; }
  hal::CanBusState state() const noexcept { return hal::CanBusState::error_active; }
  hal::CanErrorCounters error_counters() const noexcept { return {}; }
  bool poll_event(hal::CanEvent& /*event*/) noexcept { return false; }
  hal::CanPortStats stats() const noexcept { return {}; }
  bool fd_enabled() const noexcept { return false; }
};
static_assert(hal::CanPort<Port>);

// A flash that reads erased and refuses to be written.
struct Flash {
  uint32_t sector_count() const noexcept { return 2; }
  uint32_t sector_size(uint32_t /*sector*/) const noexcept { return 16384; }
  hal::FlashStatus erase_sector(uint32_t /*sector*/) noexcept {
    return hal::FlashStatus::hardware_error;
  }
  hal::FlashStatus program_word(uint32_t /*sector*/, uint32_t /*offset*/,
                                uint32_t /*word*/) noexcept {
    return hal::FlashStatus::hardware_error;
  }
  hal::FlashStatus read(uint32_t /*sector*/, uint32_t /*offset*/,
                        std::span<uint8_t> out) const noexcept {
    for (uint8_t& b : out) b = 0xFF;
    return hal::FlashStatus::ok;
  }
};
static_assert(hal::SectorFlash<Flash>);

}  // namespace tjc::app::lint

namespace tjc::app {

// The joint's members are in the tick's order, not the smallest: the state the tick reads first
// (within the FPU's 1020-byte load offsets), then the 32-byte aligned command queue, whose
// alignment leaves holes (without it the ticks are slower: docs/FIRMWARE.md, "Code generation").
// NOLINTBEGIN(clang-analyzer-optin.performance.Padding)
template class Joint<lint::PlainHal, float>;
template class Joint<lint::BoardLikeHal, float>;
template class Joint<lint::PlainHal, control::Fixed<16>>;
template class Joint<lint::BoardLikeHal, control::Fixed<16>>;
// NOLINTEND(clang-analyzer-optin.performance.Padding)
template class CanEndpoint<lint::Port, Joint<lint::BoardLikeHal, float>>;
template class ParamPersistence<lint::Flash>;
template class ParamStoreFlow<ParamPersistence<lint::Flash>, NoWatchdog>;
template bool ParamStoreFlow<ParamPersistence<lint::Flash>, NoWatchdog>::service(
    CanEndpoint<lint::Port, Joint<lint::BoardLikeHal, float>>&, Joint<lint::BoardLikeHal, float>&);

}  // namespace tjc::app
