// What the joint application needs from hardware, as C++20 concepts. A HAL bundle is a struct
// with one member per device; the application is a template over it, so on the MCU every call is
// direct and inlinable, and in the SIL or a test the same code runs against a simulation or fake.
#pragma once

#include <concepts>
#include <cstdint>

namespace tjc::hal {

// Incremental motor encoder: a free-running 32-bit counter that wraps; consumers difference it
// (int32 subtraction modulo 2^32 gives the increment whatever the wrap).
template <class T>
concept MotorEncoder = requires(T& e) {
  { e.read_counts() } -> std::same_as<int32_t>;
};

// Absolute single-turn link encoder: a code in [0, counts_per_rev).
template <class T>
concept LinkEncoder = requires(T& e, const T& ce) {
  { e.read_code() } -> std::same_as<uint32_t>;
  { ce.counts_per_rev() } -> std::same_as<uint32_t>;
};

// Joint torque sensor: the raw converter code (ADC or SPI bridge amplifier); the application owns
// the calibration. `full_scale_code` is the largest magnitude the converter can report.
template <class T>
concept TorqueSensor = requires(T& s, const T& cs) {
  { s.read_code() } -> std::same_as<int32_t>;
  { cs.full_scale_code() } -> std::same_as<int32_t>;
};

// Motor drive with a torque (current) loop of its own. `apply` takes a motor torque in Nm and
// returns the torque the drive will hold (after its own saturation), which the disturbance
// observer needs; `disable` removes torque.
template <class T>
concept MotorDrive = requires(T& d, float torque_nm) {
  { d.apply(torque_nm) } -> std::same_as<float>;
  { d.disable() } -> std::same_as<void>;
};

// A drive whose reply is finite for every input (it answers with its own limits, 0 for NaN),
// declared by `static constexpr bool kReplyAlwaysFinite = true`: the application then need not
// test the reply. Drives that pass on a value from elsewhere (a simulation, another controller)
// leave it out and are tested.
template <class T>
concept FiniteReplyDrive = MotorDrive<T> && requires {
  requires T::kReplyAlwaysFinite;
};

// Monotonic microsecond clock.
template <class T>
concept Clock = requires(T& c) {
  { c.now_us() } -> std::same_as<uint64_t>;
};

// A clock that also reads its low 32 bits alone, `now_us32()`, without what extending them to
// 64 costs (the control tick needs only differences).
template <class T>
concept LowWordClock = Clock<T> && requires(T& c) {
  { c.now_us32() } -> std::same_as<uint32_t>;
};

// Optional in a bundle: `tick_probe`, whose actuated() the control tick calls once it has
// actuated and taken its snapshot, before the commands it applies at its end. A board's timing
// probe: a timer's count, a pin for a scope.
template <class H>
concept HasTickProbe = requires(H& h) {
  h.tick_probe.actuated();
};

// The bundle the application is instantiated with.
template <class H>
concept JointHal = requires(H& h) {
  requires MotorEncoder<decltype(h.motor_encoder)>;
  requires LinkEncoder<decltype(h.link_encoder)>;
  requires TorqueSensor<decltype(h.torque_sensor)>;
  requires MotorDrive<decltype(h.drive)>;
  requires Clock<decltype(h.clock)>;
};

}  // namespace tjc::hal
