// Sensor and drive models. Everything here must stay bit-reproducible: basic IEEE operations only
// (std::floor, std::fmod, std::sqrt and std::round are exact), no libm transcendental functions.

#include "sim_hal/sensor_models.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <numbers>
#include <string>

namespace tjc::sim {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31U);
}

void check_delay(int delay_ticks, ParamErrors& errors) {
  if (delay_ticks < 0 || delay_ticks > kMaxSampleDelayTicks) {
    errors.push_back({"delay_ticks", static_cast<double>(delay_ticks),
                      "0 .. " + std::to_string(kMaxSampleDelayTicks)});
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------- Rng

Rng::Rng(std::uint64_t seed) {
  for (auto& word : s_) word = splitmix64(seed);
}

std::uint64_t Rng::next_u64() {
  const std::uint64_t result = std::rotl(s_[1] * 5U, 7) * 9U;
  const std::uint64_t t = s_[1] << 17U;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = std::rotl(s_[3], 45);
  return result;
}

double Rng::uniform() {
  constexpr double kTwoPowMinus53 = 1.0 / 9007199254740992.0;
  return static_cast<double>(next_u64() >> 11U) * kTwoPowMinus53;
}

double Rng::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = 0.0;
  double u2 = 0.0;
  double s = 0.0;
  do {
    u1 = 2.0 * uniform() - 1.0;
    u2 = 2.0 * uniform() - 1.0;
    s = u1 * u1 + u2 * u2;
  } while (s >= 1.0 || s == 0.0);
  const double factor = std::sqrt(-2.0 * detail::log_positive(s) / s);
  spare_ = u2 * factor;
  has_spare_ = true;
  return u1 * factor;
}

namespace detail {

double log_positive(double x) {
  assert(x > 0.0 && std::isfinite(x));
  // x = m 2^e with m in [sqrt(1/2), sqrt(2)); log m = 2 atanh(f), f = (m - 1) / (m + 1), |f| <=
  // 0.172.
  auto bits = std::bit_cast<std::uint64_t>(x);
  int e = static_cast<int>((bits >> 52U) & 0x7FFU) - 1023;
  if (e == -1023) {            // subnormal: normalise first (exact)
    x *= 18014398509481984.0;  // 2^54
    bits = std::bit_cast<std::uint64_t>(x);
    e = static_cast<int>((bits >> 52U) & 0x7FFU) - 1023 - 54;
  }
  double m = std::bit_cast<double>((bits & 0x000FFFFFFFFFFFFFULL) | 0x3FF0000000000000ULL);
  if (m > 1.4142135623730951) {
    m *= 0.5;
    ++e;
  }
  const double f = (m - 1.0) / (m + 1.0);
  const double f2 = f * f;
  // atanh series to f^23: the first omitted term is < 2e-19 relative.
  double p = 1.0 / 23.0;
  p = p * f2 + 1.0 / 21.0;
  p = p * f2 + 1.0 / 19.0;
  p = p * f2 + 1.0 / 17.0;
  p = p * f2 + 1.0 / 15.0;
  p = p * f2 + 1.0 / 13.0;
  p = p * f2 + 1.0 / 11.0;
  p = p * f2 + 1.0 / 9.0;
  p = p * f2 + 1.0 / 7.0;
  p = p * f2 + 1.0 / 5.0;
  p = p * f2 + 1.0 / 3.0;
  const double log_m = 2.0 * f + 2.0 * f * f2 * p;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // low bits zero: e * kLn2Hi is exact
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const double de = e;
  return de * kLn2Hi + (de * kLn2Lo + log_m);
}

}  // namespace detail

// ------------------------------------------------------------------------------ motor encoder

ParamErrors validate(const MotorEncoderParams& p) {
  ParamErrors errors;
  if (p.counts_per_rev <= 0) {
    errors.push_back({"counts_per_rev", static_cast<double>(p.counts_per_rev), "> 0"});
  }
  check_delay(p.delay_ticks, errors);
  return errors;
}

MotorEncoderModel::MotorEncoderModel(const MotorEncoderParams& params)
    : params_(params),
      counts_per_rad_(params.counts_per_rev / kTwoPi),
      rad_per_count_(kTwoPi / params.counts_per_rev) {
  assert(validate(params).empty());
}

std::int32_t MotorEncoderModel::counts(double motor_angle_rad) const {
  double c = std::floor(motor_angle_rad * counts_per_rad_);
  if (std::isnan(c)) return 0;
  // Only the count modulo 2^32 matters; fmod is exact and keeps the int64 conversion defined.
  constexpr double kTwoPow32 = 4294967296.0;
  if (std::isinf(c)) c = 0.0;
  c = std::fmod(c, kTwoPow32);
  // C++20: conversion to a narrower signed type is modulo 2^N, exactly the counter's wrap.
  return static_cast<std::int32_t>(static_cast<std::int64_t>(c));
}

std::int32_t MotorEncoderModel::difference(std::int32_t newer, std::int32_t older) {
  // Unsigned subtraction wraps by definition; converting back is modulo 2^32 (C++20).
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(newer) -
                                   static_cast<std::uint32_t>(older));
}

// ------------------------------------------------------------------------------- link encoder

ParamErrors validate(const LinkEncoderParams& p) {
  ParamErrors errors;
  if (p.bits < 1 || p.bits > 31) errors.push_back({"bits", static_cast<double>(p.bits), "1 .. 31"});
  if (!std::isfinite(p.zero_offset_rad)) {
    errors.push_back({"zero_offset_rad", p.zero_offset_rad, "finite"});
  }
  check_delay(p.delay_ticks, errors);
  return errors;
}

LinkEncoderModel::LinkEncoderModel(const LinkEncoderParams& params)
    : params_(params),
      code_count_(std::uint32_t{1} << static_cast<std::uint32_t>(params.bits)),
      rad_per_code_(kTwoPi / code_count_) {
  assert(validate(params).empty());
}

std::uint32_t LinkEncoderModel::code(double link_angle_rad) const {
  if (!std::isfinite(link_angle_rad)) return 0;
  double wrapped = std::fmod(link_angle_rad, kTwoPi);
  if (wrapped < 0.0) wrapped += kTwoPi;
  const double c = std::floor(wrapped / rad_per_code_);
  // wrapped + 2 pi can round up to 2 pi, and the division can land on code_count_: both mean 0.
  const auto code =
      static_cast<std::uint32_t>(std::clamp(c, 0.0, static_cast<double>(code_count_)));
  return code >= code_count_ ? 0U : code;
}

double LinkEncoderModel::code_to_rad(std::uint32_t code) const {
  return static_cast<double>(code & (code_count_ - 1U)) * rad_per_code_;
}

double LinkEncoderModel::code_to_rad_signed(std::uint32_t code) const {
  const std::uint32_t c = code & (code_count_ - 1U);
  const double angle = static_cast<double>(c) * rad_per_code_;
  return c >= code_count_ / 2U && code_count_ > 1U ? angle - kTwoPi : angle;
}

// ------------------------------------------------------------------------------ torque sensor

ParamErrors validate(const TorqueSensorParams& p) {
  ParamErrors errors;
  if (!(std::isfinite(p.range_nm) && p.range_nm > 0.0)) {
    errors.push_back({"range_nm", p.range_nm, "> 0 and finite"});
  }
  if (p.bits < 2 || p.bits > 31) errors.push_back({"bits", static_cast<double>(p.bits), "2 .. 31"});
  if (!(std::isfinite(p.noise_std_nm) && p.noise_std_nm >= 0.0)) {
    errors.push_back({"noise_std_nm", p.noise_std_nm, ">= 0 and finite"});
  }
  if (!std::isfinite(p.offset_nm)) errors.push_back({"offset_nm", p.offset_nm, "finite"});
  if (!(std::isfinite(p.gain_error) && p.gain_error > -1.0)) {
    errors.push_back({"gain_error", p.gain_error, "> -1 and finite"});
  }
  check_delay(p.delay_ticks, errors);
  return errors;
}

TorqueSensorModel::TorqueSensorModel(const TorqueSensorParams& params, std::uint64_t seed)
    : params_(params), rng_(seed), lsb_nm_(0.0), min_code_(0), max_code_(0) {
  assert(validate(params).empty());
  const std::int64_t half = std::int64_t{1} << (params.bits - 1);
  lsb_nm_ = params.range_nm / static_cast<double>(half);
  min_code_ = static_cast<std::int32_t>(-half);
  max_code_ = static_cast<std::int32_t>(half - 1);
}

std::int32_t TorqueSensorModel::quantise(double value_nm) const {
  if (std::isnan(value_nm)) return 0;
  // Clip in floating point first so the integer conversion is always defined.
  const double code = std::round(value_nm / lsb_nm_);
  return static_cast<std::int32_t>(
      std::clamp(code, static_cast<double>(min_code_), static_cast<double>(max_code_)));
}

std::int32_t TorqueSensorModel::sample(double true_torque_nm) {
  // Always draw, even with zero noise, so changing noise_std_nm does not shift the stream.
  const double noise_nm = params_.noise_std_nm * rng_.gaussian();
  const double torque = params_.inverted ? -true_torque_nm : true_torque_nm;
  return quantise(torque * (1.0 + params_.gain_error) + params_.offset_nm + noise_nm);
}

// ---------------------------------------------------------------------------------- drive

ParamErrors validate(const DriveParams& p) {
  ParamErrors errors;
  if (!(std::isfinite(p.max_torque_nm) && p.max_torque_nm > 0.0)) {
    errors.push_back({"max_torque_nm", p.max_torque_nm, "> 0 and finite"});
  }
  check_delay(p.delay_ticks, errors);
  return errors;
}

DriveModel::DriveModel(const DriveParams& params) : params_(params) {
  assert(validate(params).empty());
}

double DriveModel::update(double command_nm) {
  const double command = std::isnan(command_nm) ? 0.0 : command_nm;
  const double limited = std::clamp(command, -params_.max_torque_nm, params_.max_torque_nm);
  saturated_ = limited != command;
  commands_.push(limited);
  return commands_.at(params_.delay_ticks);
}

}  // namespace tjc::sim
