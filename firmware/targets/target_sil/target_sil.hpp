// The target-SIL: the firmware's Joint application on the MCU, ticked by the real timer
// interrupt at 1 kHz, against the simulated flexible joint (sim_hal) compiled for the MCU in place
// of the sensor drivers. It runs the host SIL's `paper` scenario (tools/joint_sil) step for step
// and prints the same metrics, so the two can be compared (tests/qemu).
//
// Who runs what, per control period k (the host SIL's order, tools/joint_sil/sil_runner.cpp):
//   main loop, before tick k: the plant holds x_k; sensors sampled from x_k (latched), the true
//                             joint torque noted, setpoint k submitted through the SPSC queue
//   timer interrupt k:        Joint::tick() reads the latched sensors, commands the drive
//   main loop, after tick k:  drive model updated with the command, metrics sample k,
//                             plant advanced to x_{k+1}
// Sampling the sensors (and the clock) before the interrupt instead of inside it gives the same
// values (the plant does not move in between, and only the torque sensor draws random numbers,
// once per tick, in the same order); it keeps the plant's double-precision sensor models out of
// the measured tick, as on the board where a read is a register access.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "app/joint.hpp"
#include "sim_hal/flexible_joint_plant.hpp"
#include "sim_hal/sensed_plant.hpp"
#include "sim_hal/sensor_models.hpp"

namespace tjc::target {

// The simulated joint with latched sensor ports (hal::JointHal).
class SilBundle {
 public:
  struct Params {
    sim::PlantParams plant{};
    sim::MotorEncoderParams motor_encoder{};
    sim::LinkEncoderParams link_encoder{};
    sim::TorqueSensorParams torque_sensor{};
    sim::DriveParams drive{};
    double period_s = 1e-3;
    int substeps = 10;
    uint64_t seed = 1;
  };

  explicit SilBundle(const Params& p)
      : plant_(p.plant, p.period_s, p.substeps),
        motor_model_(p.motor_encoder),
        link_model_(p.link_encoder),
        torque_model_(p.torque_sensor, p.seed),
        drive_model_(p.drive),
        max_drive_nm_(static_cast<float>(p.drive.max_torque_nm)),
        sensed_(plant_, p.motor_encoder, p.link_encoder, p.torque_sensor),
        hal{{this}, {this}, {this}, {this}, {this}} {}
  SilBundle(const SilBundle&) = delete;
  SilBundle& operator=(const SilBundle&) = delete;

  struct MotorEncoderPort {
    SilBundle* s;
    int32_t read_counts() { return s->motor_counts_; }
  };
  struct LinkEncoderPort {
    SilBundle* s;
    uint32_t read_code() { return s->link_code_; }
    uint32_t counts_per_rev() const { return s->link_model_.code_count(); }
  };
  struct TorqueSensorPort {
    SilBundle* s;
    int32_t read_code() { return s->torque_code_; }
    int32_t full_scale_code() const { return s->torque_model_.max_code(); }
  };
  struct DrivePort {
    SilBundle* s;
    float apply(float torque_nm) {
      s->command_nm_ = torque_nm;
      s->drive_on_ = true;
      // |torque| against the limit on the bit patterns (sign-magnitude orders like the values):
      // no soft-float compares on a core without an FPU.
      const auto bits = std::bit_cast<uint32_t>(torque_nm);
      const uint32_t max = std::bit_cast<uint32_t>(s->max_drive_nm_);
      return (bits & 0x7FFF'FFFFu) > max ? std::bit_cast<float>((bits & 0x8000'0000u) | max)
                                         : torque_nm;
    }
    void disable() { s->drive_on_ = false; }
  };
  struct ClockPort {
    SilBundle* s;
    uint64_t now_us() { return s->now_us_; }
  };
  struct Hal {
    MotorEncoderPort motor_encoder;
    LinkEncoderPort link_encoder;
    TorqueSensorPort torque_sensor;
    DrivePort drive;
    ClockPort clock;
  };

  // Before a tick: sample the sensors from the plant's state, each as old as its delay_ticks
  // (sim_hal's SilJoint, the same rule). Not inlined, nor advance(): inlined into the interrupt
  // handler they stop the build under -fno-reorder-blocks (docs/FIRMWARE.md, "Code generation").
  [[gnu::noinline]] void sample_sensors() {
    motor_counts_ = motor_model_.counts(sensed_.motor_angle_rad());
    link_code_ = link_model_.code(sensed_.link_angle_rad());
    torque_code_ = torque_model_.sample(sensed_.joint_torque_nm());
    // soft-float double, not in the tick; time >= 0 and far below 2^52 us, so + 0.5 is exact.
    // NOLINTNEXTLINE(bugprone-incorrect-roundings)
    now_us_ = static_cast<uint64_t>(plant_.time_s() * 1e6 + 0.5);
  }
  // After a tick: the drive takes the command (SilJoint: update(command) or update(0) when off),
  // then the plant moves one period with what the drive holds.
  [[gnu::noinline]] void advance() {
    const double held = drive_model_.update(drive_on_ ? static_cast<double>(command_nm_) : 0.0);
    plant_.step(held);
    sensed_.ticked();
  }
  const sim::FlexibleJointPlant& plant() const { return plant_; }

 private:
  sim::FlexibleJointPlant plant_;
  sim::MotorEncoderModel motor_model_;
  sim::LinkEncoderModel link_model_;
  sim::TorqueSensorModel torque_model_;
  sim::DriveModel drive_model_;
  float max_drive_nm_;
  sim::SensedPlant sensed_;
  int32_t motor_counts_ = 0;
  uint32_t link_code_ = 0;
  int32_t torque_code_ = 0;
  uint64_t now_us_ = 0;
  float command_nm_ = 0.0f;
  bool drive_on_ = false;

 public:
  Hal hal;
};
static_assert(hal::JointHal<SilBundle::Hal>);

// tools/joint_sil/metrics.cpp for a scenario without a step, computed as the samples arrive.
class StreamingMetrics {
 public:
  StreamingMetrics(double dt, double start_s)
      : start_s_(start_s),
        hp1_(Biquad::butterworth_high_pass(2.0, dt, 0.54119610)),
        hp2_(Biquad::butterworth_high_pass(2.0, dt, 1.30656296)) {}
  void add(double t_s, double q, double q_ref, double tau, double tau_true, double tau_ref,
           uint8_t status, uint16_t fault) {
    const double oscillation = hp2_.step(hp1_.step(tau_ref - tau_true));
    if (t_s < start_s_) return;
    ++counted_;
    sq_osc_ += oscillation * oscillation;
    osc_peak_ = std::fmax(osc_peak_, std::fabs(oscillation));
    const double e = tau_ref - tau_true;
    const double em = tau_ref - tau;
    sq_ += e * e;
    sq_meas_ += em * em;
    max_err_ = std::fmax(max_err_, std::fabs(e));
    const double ep = q_ref - q;
    sq_pos_ += ep * ep;
    max_pos_ = std::fmax(max_pos_, std::fabs(ep));
    if (status & app::kStatusOutputSaturated) ++saturated_;
    if (fault) ++fault_ticks_;
  }
  struct Field {
    const char* name;
    double value;
  };
  // The order of metric_fields() (NaN for the step metrics, as the host writes null).
  template <class F>
  void for_each(F&& f) const {
    const double n = static_cast<double>(counted_ > 0 ? counted_ : 1);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Field fields[] = {{"rms_torque_error_nm", std::sqrt(sq_ / n)},
                            {"max_torque_error_nm", max_err_},
                            {"rms_torque_error_measured_nm", std::sqrt(sq_meas_ / n)},
                            {"oscillation_peak_nm", osc_peak_},
                            {"oscillation_rms_nm", std::sqrt(sq_osc_ / n)},
                            {"rms_position_error_rad", std::sqrt(sq_pos_ / n)},
                            {"max_position_error_rad", max_pos_},
                            {"overshoot_pct", nan},
                            {"rise_time_s", nan},
                            {"settling_time_s", nan},
                            {"saturation_fraction", static_cast<double>(saturated_) / n},
                            {"fault_ticks", static_cast<double>(fault_ticks_)}};
    for (const Field& x : fields) f(x);
  }

 private:
  struct Biquad {
    double b0, b1, b2, a1, a2, z1 = 0, z2 = 0;
    static Biquad butterworth_high_pass(double cutoff_hz, double dt, double inv_q) {
      const double k = std::tan(3.14159265358979323846 * cutoff_hz * dt);
      const double norm = 1.0 / (1.0 + inv_q * k + k * k);
      return {norm, -2.0 * norm, norm, 2.0 * (k * k - 1.0) * norm,
              (1.0 - inv_q * k + k * k) * norm};
    }
    double step(double x) {
      const double y = b0 * x + z1;
      z1 = b1 * x - a1 * y + z2;
      z2 = b2 * x - a2 * y;
      return y;
    }
  };
  double start_s_;
  Biquad hp1_{}, hp2_{};
  double sq_ = 0, sq_meas_ = 0, sq_osc_ = 0, sq_pos_ = 0;
  double max_err_ = 0, osc_peak_ = 0, max_pos_ = 0;
  uint32_t counted_ = 0, saturated_ = 0, fault_ticks_ = 0;
};

// The paper scenario's reference (tools/joint_sil/scenarios.cpp, same expressions).
struct PaperReference {
  double angle_rad, velocity_rad_s;
};
inline PaperReference paper_reference(double t) {
  constexpr double kPi = 3.14159265358979323846;
  return {0.5 * std::sin(2 * kPi * 0.5 * t), 0.5 * 2 * kPi * 0.5 * std::cos(2 * kPi * 0.5 * t)};
}

}  // namespace tjc::target
