#include "cmd_calibrate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "calibration.hpp"
#include "exit_status.hpp"
#include "temporary_params.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/numbers.hpp"

namespace tjc::jointctl {

namespace {

namespace p = tjc::protocol;
using client::JointClient;

int say_error(const client::ClientError& e) {
  std::fprintf(stderr, "jointctl: calibrate: %s\n", e.message.c_str());
  return exit_code(e.code);
}

uint16_t id_of(const char* name) {
  const p::ParamInfo* info = JointClient::find_param(name);
  return info != nullptr ? info->id : uint16_t{0};
}

// What the joint sends while calibrate listens, as the firmware reports it.
struct Record {
  std::vector<double> torque, link, velocity;  // telemetry_fast
  std::vector<double> motor;                   // telemetry_slow
  void clear() { *this = Record{}; }
};

double mean_tail(const std::vector<double>& v, std::size_t n) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  n = std::min(n, v.size());
  double s = 0;
  for (std::size_t i = v.size() - n; i < v.size(); ++i) s += v[i];
  return s / static_cast<double>(n);
}
double mean_all(const std::vector<double>& v) {
  return mean_tail(v, v.size());
}

}  // namespace

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& o) {
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "torque-sensor offset and link zero at rest (drive off), encoder and sensor directions "
      "from a small motor-torque pulse; writes and stores them");
  cmd->add_option("--rest", o.rest_s, "seconds at rest to average over")
      ->check(tools::finite_range(0.2, 60.0))
      ->capture_default_str();
  cmd->add_option("--pulse", o.pulse_nm, "motor torque of the direction pulse, Nm (motor side)")
      ->check(tools::finite_range(0.001, 0.1))
      ->capture_default_str();
  cmd->add_option("--pulse-time", o.pulse_s, "length of the pulse, s")
      ->check(tools::finite_range(0.02, 0.5))
      ->capture_default_str();
  cmd->add_option("--max-noise", o.max_noise_nm, "largest torque noise at rest (std dev), Nm")
      ->check(tools::finite_range(1e-4, 10.0))
      ->capture_default_str();
  cmd->add_option("--max-drift", o.max_drift_nm, "largest drift of the torque at rest, Nm")
      ->check(tools::finite_range(1e-4, 10.0))
      ->capture_default_str();
  cmd->add_flag("--keep-link-zero", o.keep_link_zero,
                "the link is not at its zero now: leave link_zero_offset_rad as it is");
  cmd->add_flag("--link-locked", o.link_locked,
                "the link is in its fixture: its encoder's direction is not checked and the "
                "link zero is kept (commission runs calibrate so)");
  cmd->add_flag("--dry-run", o.dry_run, "measure and report; write and store nothing");
  cmd->add_flag("--no-store", o.no_store, "write the parameters but do not store them");
  return cmd;
}

int run_calibrate(JointClient& c, uint8_t node, const CalibrateOptions& options) {
  CalibrateOptions o = options;
  if (o.link_locked) o.keep_link_zero = true;  // the fixture's angle is not the link's zero
  // 1. Only a joint with its drive off.
  const auto first = c.next_telemetry(node);
  if (!first) return say_error(first.error());
  if (first->state == p::State::enabled || first->state == p::State::quick_stop) {
    std::fprintf(stderr,
                 "jointctl: calibrate: node %u has its drive enabled: disable it first (the "
                 "offset needs the drive off)\n",
                 node);
    return tools::kRefused;
  }
  if (first->state == p::State::fault) {
    std::fprintf(stderr, "jointctl: calibrate: node %u is in fault: clear the faults first\n",
                 node);
    return tools::kFault;
  }
  commission::SensorCalibration now;
  bool motor_inverted = false, link_inverted = false;
  double torque_ref_limit = 0;
  uint32_t fast_divider = 1;  // telemetry_fast every this many ticks
  for (const auto& [name, apply] :
       std::vector<std::pair<const char*, std::function<void(const client::ParamValue&)>>>{
           {"torque_sensor_offset_code",
            [&](const client::ParamValue& v) { now.offset_code = p::param_int(v.bits); }},
           {"torque_sensor_nm_per_code",
            [&](const client::ParamValue& v) { now.nm_per_code = v.as_double(); }},
           {"torque_sensor_inverted",
            [&](const client::ParamValue& v) { now.torque_inverted = v.bits != 0; }},
           {"link_zero_offset_rad",
            [&](const client::ParamValue& v) { now.link_zero_offset_rad = v.as_double(); }},
           {"motor_encoder_inverted",
            [&](const client::ParamValue& v) { motor_inverted = v.bits != 0; }},
           {"link_encoder_inverted",
            [&](const client::ParamValue& v) { link_inverted = v.bits != 0; }},
           {"torque_ref_limit_nm",
            [&](const client::ParamValue& v) { torque_ref_limit = v.as_double(); }},
           {"telemetry_fast_divider",
            [&](const client::ParamValue& v) { fast_divider = std::max<uint32_t>(1, v.bits); }}}) {
    const auto v = c.get_param(node, id_of(name));
    if (!v) return say_error(v.error());
    apply(*v);
  }

  // Everything the joint reports from now on, next to whatever else listens.
  Record rec;
  const auto previous = c.on_frame;
  c.on_frame = [&](const hal::CanFrame& f) {
    if (previous) previous(f);
    if (f.extended || f.remote || p::node_of(f.id) != node) return;
    const uint8_t function = p::function_of(f.id);
    if (function == p::TelemetryFast::kFunction) {
      p::TelemetryFast t;
      if (p::decode(f.payload(), &t) != p::DecodeStatus::ok) return;
      rec.torque.push_back(static_cast<double>(t.joint_torque_nm));
      rec.link.push_back(static_cast<double>(t.link_angle_rad));
      rec.velocity.push_back(static_cast<double>(t.link_velocity_rad_s));
    } else if (function == p::TelemetrySlow::kFunction) {
      p::TelemetrySlow t;
      if (p::decode(f.payload(), &t) == p::DecodeStatus::ok)
        rec.motor.push_back(static_cast<double>(t.motor_angle_rad));
    }
  };
  struct Unhook {
    JointClient& c;
    std::function<void(const hal::CanFrame&)> previous;
    ~Unhook() { c.on_frame = previous; }
  } unhook{c, previous};

  // 2. At rest: the offset, the link zero, and whether the sensor can be trusted for them.
  std::printf("calibrate: node %u at rest, drive off, for %.2g s\n", node, o.rest_s);
  // The windows are the joint's time, counted in its telemetry (1 ms ticks): a joint slower
  // than real time (a loaded SIL) gets the same record. Bounded by 10x the wall time.
  const auto telemetry_for = [&](double seconds) {
    return static_cast<std::size_t>(seconds * 1000.0 / fast_divider);
  };
  {
    const uint64_t give_up = c.bus().now_us() + static_cast<uint64_t>(10 * o.rest_s * 1e6);
    while (rec.torque.size() < telemetry_for(o.rest_s) && c.bus().now_us() < give_up)
      c.listen(2'000);
  }
  commission::RestLimits rest_limits;
  rest_limits.max_noise_nm = o.max_noise_nm;
  rest_limits.max_drift_nm = o.max_drift_nm;
  rest_limits.min_samples = std::max<std::size_t>(20, static_cast<std::size_t>(o.rest_s * 100));
  const commission::RestResult rest =
      commission::judge_rest({rec.torque, rec.link, rec.velocity}, rest_limits);
  if (!rest.error.empty()) {
    std::fprintf(stderr, "jointctl: calibrate: %s; nothing written\n", rest.error.c_str());
    return tools::kNegative;
  }
  const commission::ZeroResult zeros = commission::zeros_from_rest(rest, now, !o.keep_link_zero);
  if (!zeros.error.empty()) {
    std::fprintf(stderr, "jointctl: calibrate: %s; nothing written\n", zeros.error.c_str());
    return tools::kNegative;
  }
  std::printf(
      "  torque at rest: %.4f Nm (std %.3f Nm, drift %.4f Nm over %zu samples): offset code %d "
      "-> %d\n",
      rest.torque_mean_nm, rest.torque_std_nm, rest.torque_drift_nm, rest.samples, now.offset_code,
      zeros.offset_code);
  if (!o.keep_link_zero) {
    std::printf("  link at rest: %.5f rad: link_zero_offset_rad %.5f -> %.5f\n", rest.link_mean_rad,
                now.link_zero_offset_rad, zeros.link_zero_offset_rad);
  }

  // 3. The direction pulse: a positive motor torque of at most pulse_nm, whatever the sensors
  // say. The torque loop's output is bounded to [0, pulse] and asked for far more than it can
  // give, the compensation is off, and so are the checks that compare the sensors with each
  // other (a wrong direction is what this step looks for); the limits stay on.
  const double rest_motor = mean_all(rec.motor);
  const double rest_link = rest.link_mean_rad, rest_torque = rest.torque_mean_nm;
  commission::PulseDeltas d;
  {
    TemporaryParams temp(c, node, "calibrate");
    for (const auto& [name, bits] : std::vector<std::pair<const char*, uint32_t>>{
             {"compensation", 0u},
             {"deflection_mismatch_nm", p::param_bits(0.0f)},
             {"encoder_deflection_limit_nm", p::param_bits(0.0f)},
             {"torque_stuck_change_nm", p::param_bits(0.0f)},
             {"torque_noise_limit_nm", p::param_bits(0.0f)},
             {"dob_fault_limit_nm", p::param_bits(0.0f)},
             {"deflection_drift_nm", p::param_bits(0.0f)},
             {"torque_gain_drift", p::param_bits(0.0f)},
             // Locked, the spring must be unwound after the pulse (below): the loop may pull.
             {"pi_output_min_nm",
              p::param_bits(o.link_locked ? -static_cast<float>(o.pulse_nm) : 0.0f)},
             {"pi_output_max_nm", p::param_bits(static_cast<float>(o.pulse_nm))}}) {
      if (client::Status s = temp.set(name, bits); !s) return say_error(s.error());
    }
    if (client::Status s = c.select_mode(node, p::Mode::torque); !s) return say_error(s.error());
    if (client::Status s = c.enable(node); !s) return say_error(s.error());
    rec.clear();
    const auto ask = static_cast<float>(std::min(20.0, torque_ref_limit));
    const uint64_t start = c.bus().now_us();
    const uint64_t give_up = start + static_cast<uint64_t>(10 * o.pulse_s * 1e6);
    uint64_t next_heartbeat = start;
    bool faulted = false;
    while (rec.torque.size() < telemetry_for(o.pulse_s) && c.bus().now_us() < give_up) {
      if (client::Status s = c.torque(node, ask); !s) return say_error(s.error());
      if (c.bus().now_us() >= next_heartbeat) {
        if (client::Status s = c.host_heartbeat(node); !s) return say_error(s.error());
        next_heartbeat = c.bus().now_us() + 20'000;
      }
      c.listen(2'000);
      const client::JointView& v = c.view(node);
      if (v.fast && v.fast->state == p::State::fault) {
        faulted = true;
        break;
      }
    }
    // The readings at the end of the pulse (what follows is the link swinging back).
    d.joint_torque_nm = mean_tail(rec.torque, 10) - rest_torque;
    d.link_angle_rad = mean_tail(rec.link, 10) - rest_link;
    d.motor_angle_rad = mean_tail(rec.motor, 1) - rest_motor;
    // Locked, friction would hold the spring wound by up to n (Fc + Fs) once the drive is off,
    // and the next rest record (identify's) would read that as the sensor's offset: the torque
    // loop brings the joint torque back to what it read at rest first (the offset is not
    // written yet: the reading's zero is the old one), 0.6 s.
    if (o.link_locked && !faulted) {
      const std::size_t until = rec.torque.size() + telemetry_for(0.6);
      const uint64_t stop = c.bus().now_us() + 3'000'000;
      while (rec.torque.size() < until && c.bus().now_us() < stop) {
        if (client::Status s = c.torque(node, static_cast<float>(rest_torque)); !s)
          return say_error(s.error());
        if (c.bus().now_us() >= next_heartbeat) {
          if (client::Status s = c.host_heartbeat(node); !s) return say_error(s.error());
          next_heartbeat = c.bus().now_us() + 20'000;
        }
        c.listen(2'000);
        const client::JointView& v = c.view(node);
        if (v.fast && v.fast->state == p::State::fault) {
          faulted = true;
          break;
        }
      }
    }
    // restore() waits for the link to come to rest (temporary_params.hpp).
    if (!temp.restore()) {
      std::fprintf(stderr,
                   "jointctl: calibrate: node %u: the pulse's settings could not all be "
                   "restored (see above)\n",
                   node);
      return tools::kNegative;
    }
    if (faulted) {
      const client::JointView& v = c.view(node);
      std::fprintf(stderr,
                   "jointctl: calibrate: node %u faulted during the pulse (%s); nothing "
                   "written\n",
                   node, client::fault_names(v.fault_report ? v.fault_report->faults : 0).c_str());
      return tools::kFault;
    }
  }
  std::printf("  pulse %.3g Nm for %.3g s: motor %+.4f rad, link %+.5f rad, torque %+.4f Nm\n",
              o.pulse_nm, o.pulse_s, d.motor_angle_rad, d.link_angle_rad, d.joint_torque_nm);
  commission::PulseLimits pulse_limits;
  pulse_limits.link_locked = o.link_locked;
  const commission::DirectionResult dirs = commission::judge_directions(
      d, motor_inverted, link_inverted, now.torque_inverted, pulse_limits);
  if (!dirs.error.empty()) {
    std::fprintf(stderr, "jointctl: calibrate: %s; nothing written\n", dirs.error.c_str());
    return tools::kNegative;
  }
  std::printf(o.link_locked ? "  directions: motor encoder and torque sensor agree with the drive "
                              "(the link is locked: its encoder is not checked)\n"
                            : "  directions: motor encoder, link encoder and torque sensor agree "
                              "with the drive\n");

  // 4. Write and store.
  if (o.dry_run) {
    std::printf("calibrate: dry run: nothing written\n");
    return tools::kOk;
  }
  const auto write = [&](const char* name, uint32_t bits) -> int {
    const auto v = c.set_param(node, id_of(name), bits);
    return v ? tools::kOk : say_error(v.error());
  };
  if (int rc = write("torque_sensor_offset_code", p::param_bits(zeros.offset_code)); rc != 0) {
    return rc;
  }
  if (!o.keep_link_zero) {
    if (int rc = write("link_zero_offset_rad",
                       p::param_bits(static_cast<float>(zeros.link_zero_offset_rad)));
        rc != 0) {
      return rc;
    }
  }
  if (o.no_store) {
    std::printf("calibrate: written (not stored)\n");
    return tools::kOk;
  }
  if (int rc = write("store_parameters", 1u); rc != 0) {
    std::fprintf(stderr, "jointctl: calibrate: written but not stored\n");
    return rc;
  }
  std::printf("calibrate: written and stored\n");
  return tools::kOk;
}

}  // namespace tjc::jointctl
