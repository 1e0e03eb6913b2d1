#pragma once
// Seeded, deterministic models of the joint's sensors and drive: what the firmware would read
// from the hardware, computed from the plant's true state.
//
// Determinism: no global state; the random numbers use only integer operations and IEEE
// +, -, *, /, sqrt (the library is built with -ffp-contract=off), so one seed gives bit-identical
// output with any conforming compiler on any 64-bit machine. That is why the Gaussian is hand-made
// and not std::normal_distribution, whose algorithm differs between standard libraries.

#include <array>
#include <cstdint>

#include "sim_hal/param_error.hpp"

namespace tjc::sim {

// xoshiro256** (Blackman & Vigna), seeded through splitmix64 so any 64-bit seed is fine.
class Rng {
 public:
  explicit Rng(std::uint64_t seed);

  std::uint64_t next_u64();
  double uniform();   // [0, 1), 53 random bits
  double gaussian();  // standard normal (Marsaglia's polar method)

 private:
  std::array<std::uint64_t, 4> s_{};
  double spare_ = 0.0;  // the polar method makes two normals per accepted pair
  bool has_spare_ = false;
};

// The last kMaxDelayTicks + 1 values of something sampled once per control tick, for a sensor
// or a drive that hands its value on some ticks late (the board's sample and set-value delays).
// Starts filled with `initial`: before the first push the past is the initial value.
template <class T>
class DelayLine {
 public:
  static constexpr int kMaxDelayTicks = 15;

  explicit DelayLine(const T& initial = T{}) { ring_.fill(initial); }
  void push(const T& value) {
    head_ = (head_ + 1U) & (kSize - 1U);
    ring_[head_] = value;
  }
  // The value pushed `delay` pushes before the newest (0: the newest).
  // Precondition: 0 <= delay <= kMaxDelayTicks.
  const T& at(int delay) const {
    return ring_[(head_ - static_cast<std::uint32_t>(delay)) & (kSize - 1U)];
  }

 private:
  static constexpr std::uint32_t kSize = 16;  // power of two > kMaxDelayTicks
  static_assert(kSize > static_cast<std::uint32_t>(kMaxDelayTicks));
  std::array<T, kSize> ring_{};
  std::uint32_t head_ = 0;
};
// The range every sample delay (delay_ticks) is validated against.
inline constexpr int kMaxSampleDelayTicks = DelayLine<double>::kMaxDelayTicks;

namespace detail {
// Natural log for x > 0 from basic operations only (what gaussian() uses); |rel. error| < 4e-16.
double log_positive(double x);
}  // namespace detail

// Incremental motor encoder: a 32-bit hardware counter that wraps. Consumers difference
// consecutive readings with MotorEncoderModel::difference(), never use them as absolute angles.
struct MotorEncoderParams {
  std::int32_t counts_per_rev = 16384;  // after quadrature decoding
  // Ticks between the sample and the tick that reads it. The board: 0 (the tick reads TIM8's
  // counter itself).
  int delay_ticks = 0;
  // Mounted the other way: counts down as the motor turns forwards (SilJoint applies it).
  bool inverted = false;
};
ParamErrors validate(const MotorEncoderParams& params);

class MotorEncoderModel {
 public:
  // Precondition: validate(params) is empty.
  explicit MotorEncoderModel(const MotorEncoderParams& params = {});

  // floor(angle * counts_per_rev / 2 pi), wrapped modulo 2^32 into int32 like the counter
  // register. NaN and infinities read as 0.
  std::int32_t counts(double motor_angle_rad) const;
  // newer - older modulo 2^32: correct across the wrap as long as |true difference| < 2^31.
  static std::int32_t difference(std::int32_t newer, std::int32_t older);
  double counts_to_rad(double counts) const { return counts * rad_per_count_; }
  std::int32_t counts_per_rev() const { return params_.counts_per_rev; }

 private:
  MotorEncoderParams params_;
  double counts_per_rad_;
  double rad_per_count_;
};

// Absolute single-turn link encoder (e.g. a 19-bit magnetic or optical ring).
struct LinkEncoderParams {
  int bits = 19;
  int delay_ticks = 0;  // the board: 0 (the tick clocks the code out over SPI itself)
  // How it is mounted (SilJoint applies both): counting down as the link turns forwards, and the
  // angle it reads at the link's zero.
  bool inverted = false;
  double zero_offset_rad = 0.0;
};
// 1 <= bits <= 31, 0 <= delay_ticks <= kMaxSampleDelayTicks
ParamErrors validate(const LinkEncoderParams& params);

class LinkEncoderModel {
 public:
  explicit LinkEncoderModel(const LinkEncoderParams& params = {});

  // floor((angle mod 2 pi) / 2 pi * 2^bits), in 0 .. 2^bits - 1. NaN reads as 0.
  std::uint32_t code(double link_angle_rad) const;
  double code_to_rad(std::uint32_t code) const;             // [0, 2 pi)
  double code_to_rad_signed(std::uint32_t code) const;      // [-pi, pi)
  std::uint32_t code_count() const { return code_count_; }  // 2^bits

 private:
  LinkEncoderParams params_;
  std::uint32_t code_count_;
  double rad_per_code_;
};

// Joint torque sensor behind an ADC: gain error, offset, white Gaussian noise, rounding to the
// LSB and saturation at the converter's range.
struct TorqueSensorParams {
  double range_nm = 50.0;  // full scale: codes cover [-range, range)
  int bits = 16;
  double noise_std_nm = 0.05;
  double offset_nm = 0.0;
  double gain_error = 0.0;  // relative: 0.01 reads 1 % high
  bool inverted = false;    // wired the other way: the reading falls as the torque rises
  // Ticks between the sample and the tick that reads it. The board: 0 (the control timer
  // triggers the conversion 10 us before the tick, docs/FIRMWARE.md); 1 was the board before
  // that (the tick took the conversion it had started one period earlier).
  int delay_ticks = 0;
};
ParamErrors validate(const TorqueSensorParams& params);

class TorqueSensorModel {
 public:
  // Precondition: validate(params) is empty.
  TorqueSensorModel(const TorqueSensorParams& params, std::uint64_t seed);

  // One reading: round((tau (1 + gain_error) + offset + noise) / lsb), clipped to the code range.
  std::int32_t sample(double true_torque_nm);
  // The converter alone: round(value / lsb), clipped. NaN reads as 0.
  std::int32_t quantise(double value_nm) const;
  double code_to_nm(std::int32_t code) const { return code * lsb_nm_; }
  double lsb_nm() const { return lsb_nm_; }  // range / 2^(bits - 1)
  std::int32_t min_code() const { return min_code_; }
  std::int32_t max_code() const { return max_code_; }

 private:
  TorqueSensorParams params_;
  Rng rng_;
  double lsb_nm_;
  std::int32_t min_code_;
  std::int32_t max_code_;
};

// Motor drive: saturates the torque command and applies it delay_ticks control ticks later: the
// amplifier's set-value delay (the PWM period it measures the duty over, its input filter and
// current loop). The board's value, 1, is an upper bound until measured (docs/FIRMWARE.md,
// bring-up checklist).
struct DriveParams {
  double max_torque_nm = 0.3;
  int delay_ticks = 1;
};
ParamErrors validate(const DriveParams& params);  // 0 <= delay_ticks <= DriveModel::kMaxDelayTicks

class DriveModel {
 public:
  static constexpr int kMaxDelayTicks = kMaxSampleDelayTicks;

  // Precondition: validate(params) is empty. The pipeline starts filled with 0 Nm.
  explicit DriveModel(const DriveParams& params = {});

  // Accepts this tick's command; returns the torque the motor produces this tick: the saturated
  // command of delay_ticks ticks ago (delay 0: this one). NaN commands are taken as 0 Nm.
  double update(double command_nm);
  // Whether the command passed to the last update() was clipped.
  bool saturated() const { return saturated_; }

 private:
  DriveParams params_;
  DelayLine<double> commands_{0.0};
  bool saturated_ = false;
};

}  // namespace tjc::sim
