#include "cmd_identify.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <optional>
#include <span>
#include <vector>

#include "app/joint_parameters.hpp"
#include "can_replay/log_io.hpp"
#include "cmd_calibrate.hpp"
#include "cmd_params_toml.hpp"
#include "commission/raw_stream.hpp"
#include "commission/report.hpp"
#include "exit_status.hpp"
#include "sil_config.hpp"
#include "temporary_params.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/shipped_files.hpp"
#include "tool_common/spawn.hpp"

namespace tjc::jointctl {

namespace {

namespace p = tjc::protocol;
using client::JointClient;
using commission::CommissionResult;
using commission::RawTick;

constexpr size_t kRestTicks = 1000;    // 1 s at rest
constexpr size_t kLockedTicks = 4000;  // 4 excitation periods
constexpr double kLockedWindowRad = 0.02;
// The free-link experiment's bounds (the in-process SIL's identify_on_sil uses the same).
constexpr double kFreeWindowRad = 0.5;
constexpr double kFreeVelocityRadS = 3.0;
// Lost ticks are interpolated; more than this share of a record and the fit is refused.
constexpr double kMaxFilled = 0.01;

int say(const client::ClientError& e, const char* who) {
  std::fprintf(stderr, "jointctl: %s: %s\n", who, e.message.c_str());
  return exit_code(e.code);
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[240];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

sil::SilConfig load_like(const std::string& sil_config, int* rc) {
  sil::SilConfig c = sil::default_config();
  *rc = tools::kOk;
  if (sil_config.empty()) return c;
  for (const auto& i : sil::load_config_file(sil_config, &c)) {
    std::fprintf(stderr, "jointctl: %s\n", i.to_string().c_str());
    *rc = tools::kInput;
  }
  return c;
}

// The share of a record that was interpolated, as a problem (empty when within kMaxFilled).
std::string filled_problem(size_t filled, size_t ticks, const char* what) {
  if (ticks > 0 && static_cast<double>(filled) <= kMaxFilled * static_cast<double>(ticks))
    return {};
  return fmt("the %s record lost %.0f of %.0f ticks (allowed 1 %%): the bus or the host did not "
             "keep up with the raw stream",
             static_cast<double>(filled), static_cast<double>(ticks)) +
         (what[0] != '\0' ? std::string(" (") + what + ")" : std::string());
}

// The longest run of enabled ticks (the experiment proper, without the enable and disable).
std::vector<RawTick> enabled_run(const std::vector<RawTick>& ticks) {
  size_t best_a = 0, best_n = 0;
  for (size_t i = 0; i < ticks.size();) {
    size_t j = i;
    while (j < ticks.size() && ticks[j].state == static_cast<uint8_t>(app::DriveState::enabled))
      ++j;
    if (j - i > best_n) {
      best_a = i;
      best_n = j - i;
    }
    i = std::max(j, i + 1);
  }
  std::vector<RawTick> v(ticks.begin() + static_cast<long>(best_a),
                         ticks.begin() + static_cast<long>(best_a + best_n));
  for (RawTick& t : v) t.t_s -= v.empty() ? 0.0 : ticks[best_a].t_s;
  return v;
}

// The joint's configuration as its parameters say (the fields they do not carry from `like`).
client::Result<app::JointConfig> read_config(JointClient& c, uint8_t node,
                                             const sil::SilConfig& like) {
  app::JointConfig j = sil::joint_config_for(like, control::Compensation::dob);
  for (const p::ParamInfo& info : p::kParameters) {
    if (!info.writable || !app::is_joint_parameter(info.id)) continue;
    const auto v = c.get_param(node, info.id);
    if (!v) return v.error();
    app::write_joint_parameter(j, info.id, v->bits);
  }
  return j;
}

// Writes every joint parameter whose value in `to` differs from `from`, in id order (through
// `temp`, to be restored, or for good).
template <class Write>
client::Status write_differences(const app::JointConfig& from, const app::JointConfig& to,
                                 Write write, int* written) {
  for (const p::ParamInfo& info : p::kParameters) {
    if (!info.writable || !app::is_joint_parameter(info.id)) continue;
    uint32_t a = 0, b = 0;
    app::read_joint_parameter(from, info.id, a);
    app::read_joint_parameter(to, info.id, b);
    if (a == b) continue;
    if (client::Status s = write(info, b); !s) return s;
    ++*written;
  }
  return client::Done{};
}

struct BusRun {
  int rc = tools::kOk;  // a bus or joint error (the run did not finish)
  commission::IdentifyRun run;
  commission::FreeFit free;  // free_link: the fit (run.id is not set)
  app::JointConfig board{};
};

// The rest and then the locked (or, free_link, the free) experiments on the joint. The joint is
// left disabled with its parameters as they were. `free`: an earlier free-link run's fit to
// combine with the locked one (n from the encoders).
BusRun identify_on_bus(JointClient& c, uint8_t node, const sil::SilConfig& like,
                       commission::SensorScales* scales, bool free_link,
                       const commission::FreeFit* free) {
  BusRun out;
  const char* who = "identify";
  const auto first = c.next_telemetry(node);
  if (!first) {
    out.rc = say(first.error(), who);
    return out;
  }
  if (first->state == p::State::enabled || first->state == p::State::quick_stop) {
    std::fprintf(stderr, "jointctl: identify: node %u has its drive enabled: disable it first\n",
                 node);
    out.rc = tools::kRefused;
    return out;
  }
  if (first->state == p::State::fault) {
    std::fprintf(stderr, "jointctl: identify: node %u is in fault: clear the faults first\n", node);
    out.rc = tools::kFault;
    return out;
  }
  const auto board = read_config(c, node, like);
  if (!board) {
    out.rc = say(board.error(), who);
    return out;
  }
  out.board = *board;
  scales->max_motor_torque_nm = board->control.pi.output_max_nm;
  const double T = scales->period_s;

  commission::RawTickAssembler raw(node, T);
  const auto previous = c.on_frame;
  c.on_frame = [&](const hal::CanFrame& f) {
    if (previous) previous(f);
    if (!f.extended && !f.remote) raw.on_frame(f.id, f.payload());
  };
  struct Unhook {
    JointClient& c;
    std::function<void(const hal::CanFrame&)> previous;
    ~Unhook() { c.on_frame = previous; }
  } unhook{c, previous};

  commission::IdentifyRun& run = out.run;
  TemporaryParams temp(c, node, who);
  int written = 0;
  client::Status s = write_differences(
      *board, commission::identification_config(*board),
      [&](const p::ParamInfo& info, uint32_t bits) {
        return temp.set(std::string(info.name).c_str(), bits);
      },
      &written);
  if (s) s = temp.set("raw_stream", 1u);
  if (!s) {
    out.rc = say(s.error(), who);
    return out;
  }
  run.log.push_back(
      fmt("identification controller: %.0f parameters changed for the run "
          "(PI 0.04 / 0.5, no compensation, model-based checks off), raw stream on",
          written));

  uint64_t next_heartbeat = 0;
  const auto heartbeat = [&]() -> client::Status {
    if (c.bus().now_us() < next_heartbeat) return client::Done{};
    next_heartbeat = c.bus().now_us() + 20'000;
    return c.host_heartbeat(node);
  };
  // Waits until `ticks` raw ticks were seen since the record began (bus time bounded: a joint far
  // slower than real time still finishes, a silent one does not hang).
  const auto collect = [&](uint64_t ticks, const std::function<client::Status()>& each,
                           std::string* problem) -> client::Status {
    const uint64_t deadline = c.bus().now_us() + 60'000'000 + (ticks - raw.seen()) * 50'000;
    while (raw.seen() < ticks) {
      if (c.bus().now_us() > deadline) {
        *problem = fmt("the raw stream stopped (%.0f of %.0f ticks)",
                       static_cast<double>(raw.seen()), static_cast<double>(ticks));
        return client::Done{};
      }
      if (client::Status hs = heartbeat(); !hs) return hs;
      c.listen(500);
      if (client::Status es = each(); !es) return es;
      if (!problem->empty()) return client::Done{};
    }
    return client::Done{};
  };

  // 1. Rest, drive off. One record from here on (raw_stream was the last write): the attempts'
  // fits decide the amplitude, the identification is made from the whole record exactly as
  // --from-log makes it from a log of the run.
  raw.clear();
  std::string problem;
  s = collect(
      kRestTicks, [] { return client::Status(client::Done{}); }, &problem);
  if (!s) {
    out.rc = say(s.error(), who);
    return out;
  }
  const std::vector<RawTick> rest_ticks = raw.ticks();
  commission::RestFit rf = fit_rest(commission::to_signals(rest_ticks, *scales));
  if (!problem.empty()) rf.problem = problem;
  if (const std::string lost = filled_problem(raw.filled(), rest_ticks.size(), "rest");
      rf.problem.empty() && !lost.empty()) {
    rf.problem = lost;
  }
  run.log.push_back(fmt("rest: %.0f ticks, drive off: offset %.4f Nm, noise %.4f Nm",
                        static_cast<double>(rest_ticks.size()), rf.offset_nm.value, rf.noise_nm));

  // 2. Locked multisines, halving the amplitude while the drive saturates; or free ones, halving
  // it while the drive saturates or the link leaves its window or speed.
  commission::LockedFit lf;
  commission::FreeFit& ff = out.free;
  if (rf.problem.empty()) {
    for (double peak = free_link ? 0.8 : 4.0; peak >= (free_link ? 0.19 : 0.49); peak /= 2) {
      const commission::Multisine ms =
          free_link ? commission::free_excitation(peak) : commission::locked_excitation(peak);
      if (s = c.select_mode(node, p::Mode::torque); !s) break;
      if (s = c.torque(node, 0.0f); !s) break;
      const size_t attempt_from = raw.ticks().size();
      if (s = c.enable(node); !s) break;
      const client::JointView& v = c.view(node);
      const double q0 = v.fast ? static_cast<double>(v.fast->link_angle_rad) : 0.0;
      const uint64_t start_us = c.bus().now_us();
      uint64_t sent_for = ~uint64_t{0};
      problem.clear();
      bool bounded = false;  // free: it left the window or speed (a smaller amplitude may not)
      s = collect(
          raw.seen() + kLockedTicks + 50,
          [&]() -> client::Status {
            if (v.fast && v.fast->state == p::State::fault) {
              const uint16_t faults = v.fault_report ? v.fault_report->faults : uint16_t{0};
              problem = "the joint faulted (" + client::fault_names(faults) + ")";
            } else if (v.error_report && v.error_time_us >= start_us) {
              problem = "the joint refused a setpoint: " + client::describe(*v.error_report);
            } else if (v.fast && !free_link &&
                       std::fabs(static_cast<double>(v.fast->link_angle_rad) - q0) >
                           kLockedWindowRad) {
              problem = fmt("the link moved more than %.3g rad: it is not locked (fixture?)",
                            kLockedWindowRad);
            } else if (v.fast && free_link &&
                       std::fabs(static_cast<double>(v.fast->link_angle_rad) - q0) >
                           kFreeWindowRad) {
              problem = fmt("the link left its window (+-%.3g rad)", kFreeWindowRad);
              bounded = true;
            } else if (v.fast && free_link &&
                       std::fabs(static_cast<double>(v.fast->link_velocity_rad_s)) >
                           kFreeVelocityRadS) {
              problem = fmt("the link exceeded %.3g rad/s", kFreeVelocityRadS);
              bounded = true;
            }
            if (!problem.empty()) return client::Done{};
            // One setpoint per tick the joint has run, a tick ahead of it.
            const uint64_t k = raw.seen();
            if (k == sent_for) return client::Done{};
            sent_for = k;
            return c.torque(node, static_cast<float>(ms(static_cast<double>(k + 1) * T)));
          },
          &problem);
      // Unload the spring before the drive goes off (friction would hold it wound, and the next
      // rest record would read the wound torque as the sensor's offset): zero torque for 0.3 s.
      if (s && problem.empty() && !free_link) {
        const uint64_t until = raw.seen() + 300;
        std::string late;
        s = collect(
            until, [&] { return c.torque(node, 0.0f); }, &late);
      }
      (void)c.disable(node);
      c.listen(20'000);
      if (!s) break;
      const std::vector<RawTick> record = enabled_run(std::vector<RawTick>(
          raw.ticks().begin() + static_cast<long>(attempt_from), raw.ticks().end()));
      const commission::Signals sig = commission::to_signals(record, *scales);
      std::string& why = free_link ? ff.problem : lf.problem;
      if (free_link) {
        ff = fit_free(sig, rf.offset_nm.value);
      } else {
        lf = fit_locked(sig, rf.offset_nm.value, ms);
      }
      if (!problem.empty()) why = problem;
      if (const std::string lost = filled_problem(raw.filled(), raw.ticks().size(),
                                                  free_link ? "rest and free" : "rest and locked");
          why.empty() && !lost.empty()) {
        why = lost;
      }
      run.log.push_back(fmt(free_link ? "free multisine 2-20 Hz, peak %.2f Nm, %.0f ticks enabled: "
                                      : "locked multisine 3-100 Hz, peak %.2f Nm, %.0f ticks "
                                        "enabled: ",
                            peak, static_cast<double>(record.size())) +
                        (why.empty() ? "fitted" : why));
      if (!problem.empty() && !bounded) break;
      if (why.find("saturated") == std::string::npos && !bounded) break;
      // The next, smaller attempt starts with the link at rest.
      const uint64_t give_up = c.bus().now_us() + 5'000'000;
      uint64_t still_since = c.bus().now_us();
      while (c.bus().now_us() < give_up && c.bus().now_us() - still_since < 100'000) {
        if (client::Status hs = heartbeat(); !hs) break;
        c.listen(5'000);
        if (v.fast && std::fabs(static_cast<double>(v.fast->link_velocity_rad_s)) > 0.02)
          still_since = c.bus().now_us();
      }
    }
  } else {
    (free_link ? ff.problem : lf.problem) = "not run (the rest record is not usable)";
  }
  const bool restored = temp.restore();
  if (!s) {
    out.rc = say(s.error(), who);
    return out;
  }
  if (!restored) {
    out.rc = tools::kNegative;
    return out;
  }
  // Read back: the joint's drive is off and every parameter is what it was. After ~0.7 s of the
  // joint's time (its frames counted): the drift rule latches a fault half a second late.
  {
    const uint64_t frames = c.view(node).frames, give_up = c.bus().now_us() + 10'000'000;
    while (c.view(node).frames < frames + 700 && c.bus().now_us() < give_up) c.listen(5'000);
  }
  const auto now = c.next_telemetry(node);
  const auto after = read_config(c, node, like);
  const auto stream = c.get_param(node, static_cast<uint16_t>(p::ParamId::raw_stream));
  if (!now || !after || !stream) {
    out.rc = say(!now ? now.error() : !after ? after.error() : stream.error(), who);
    return out;
  }
  int differ = 0;
  (void)write_differences(
      *after, out.board,
      [](const p::ParamInfo&, uint32_t) { return client::Status(client::Done{}); }, &differ);
  if (differ != 0 || stream->bits != 0 || now->state == p::State::enabled) {
    std::fprintf(stderr,
                 "jointctl: identify: node %u: %d parameters differ from before the run%s\n", node,
                 differ, now->state == p::State::enabled ? ", drive enabled" : "");
    out.rc = tools::kNegative;
    return out;
  }
  run.log.push_back(std::string("the joint is left ") +
                    (now->state == p::State::fault ? "in fault (drive off)"
                                                   : std::string(p::to_string(now->state))) +
                    ", its parameters as before (read back)");
  raw.flush();
  if (free_link) {
    if (ff.problem.empty() && !rf.problem.empty()) ff.problem = "rest: " + rf.problem;
    return out;
  }
  const commission::RecordParts parts = commission::split_record(raw.ticks(), 200, 3000);
  if (rf.problem.empty() && lf.problem.empty() && parts.problem.empty()) {
    run.id = commission::identify_locked(parts.rest, parts.locked, *scales, free);
  } else {
    run.id = commission::combine(rf, lf, free, *scales);
  }
  return out;
}

// A torque step on the locked joint with the parameters it has now, from its telemetry: 0.1 s at
// zero, `step_nm` for 0.5 s, zero for 0.3 s (the spring unloaded), then the disable. Ticks are
// counted in telemetry_fast frames (1 kHz), not host time.
struct StepCheck {
  double overshoot_pct = 0;
  size_t samples = 0;
  std::string problem;  // a fault, a refused setpoint, a link that moved, no telemetry
};
client::Status locked_step(JointClient& c, uint8_t node, double step_nm, StepCheck* out) {
  uint64_t frames = 0;
  double peak = -1e300;
  bool stepping = false;
  const auto previous = c.on_frame;
  c.on_frame = [&](const hal::CanFrame& f) {
    if (previous) previous(f);
    if (f.extended || f.remote || p::node_of(f.id) != node ||
        p::function_of(f.id) != p::TelemetryFast::kFunction) {
      return;
    }
    p::TelemetryFast t;
    if (p::decode(f.payload(), &t) != p::DecodeStatus::ok) return;
    ++frames;
    if (stepping && t.state == p::State::enabled) {
      peak = std::max(peak, static_cast<double>(t.joint_torque_nm));
      ++out->samples;
    }
  };
  struct Unhook {
    JointClient& c;
    std::function<void(const hal::CanFrame&)> previous;
    ~Unhook() { c.on_frame = previous; }
  } unhook{c, previous};
  client::Status s = c.select_mode(node, p::Mode::torque);
  if (s) s = c.torque(node, 0.0f);
  if (s) s = c.enable(node);
  const client::JointView& v = c.view(node);
  const double q0 = v.fast ? static_cast<double>(v.fast->link_angle_rad) : 0.0;
  const uint64_t start_us = c.bus().now_us();
  const uint64_t deadline = start_us + 120'000'000;
  uint64_t next_heartbeat = 0;
  const uint64_t f0 = frames;
  while (s && frames - f0 < 900 && out->problem.empty()) {
    if (c.bus().now_us() > deadline) out->problem = "no telemetry";
    const uint64_t k = frames - f0;
    stepping = k >= 100 && k < 600;
    s = c.torque(node, stepping ? static_cast<float>(step_nm) : 0.0f);
    if (s && c.bus().now_us() >= next_heartbeat) {
      next_heartbeat = c.bus().now_us() + 20'000;
      s = c.host_heartbeat(node);
    }
    c.listen(1'000);
    if (v.fast && v.fast->state == p::State::fault) {
      c.listen(20'000);  // its fault_report or a telemetry_slow: the fault's name
      const uint16_t faults =
          v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
      out->problem = "the joint faulted (" + client::fault_names(faults) + ")";
    } else if (v.error_report && v.error_time_us >= start_us) {
      out->problem = "the joint refused a setpoint: " + client::describe(*v.error_report);
    } else if (v.fast &&
               std::fabs(static_cast<double>(v.fast->link_angle_rad) - q0) > kLockedWindowRad) {
      out->problem = "the link moved: it is not locked (fixture?)";
    }
  }
  (void)c.disable(node);
  if (!s) return s;
  if (out->problem.empty() && out->samples == 0) out->problem = "no telemetry while enabled";
  out->overshoot_pct = std::max(0.0, 100.0 * (peak - step_nm) / step_nm);
  return client::Done{};
}

int write_text(const std::string& path, const std::string& text) {
  tools::OutputFile f;
  if (!f.open(path)) {
    std::fprintf(stderr, "jointctl: %s\n", f.error().c_str());
    return tools::kOutput;
  }
  f.write(text);
  if (!f.close()) {
    std::fprintf(stderr, "jointctl: %s\n", f.error().c_str());
    return tools::kOutput;
  }
  return tools::kOk;
}

// --free FILE: the free run's fit (nullptr without one; *rc set when the file is refused).
std::optional<commission::FreeFit> load_free(const std::string& path, int* rc) {
  *rc = tools::kOk;
  if (path.empty()) return std::nullopt;
  std::string text;
  commission::FreeFit f;
  std::string e = tools::read_regular_file(path, tools::kMaxConfigBytes, &text);
  if (e.empty()) e = commission::free_from_toml(text, path, &f);
  if (!e.empty()) {
    std::fprintf(stderr, "jointctl: --free: %s\n", e.c_str());
    *rc = tools::kInput;
    return std::nullopt;
  }
  return f;
}

// identify --link free: the fit, written to DIR/free.toml when it is usable.
int write_free(const CommissionArgs& a, const BusRun& bus) {
  const commission::FreeFit& f = bus.free;
  if (!f.problem.empty()) {
    std::fprintf(stderr, "jointctl: identify: free: %s\n", f.problem.c_str());
    std::fprintf(stderr, "jointctl: identify: nothing written\n");
    return tools::kNegative;
  }
  std::printf(
      "free: gear ratio %.5g +- %.2g (from the encoders), g ks %.5g +- %.2g Nm/rad, g kd %.4g "
      "Nm s/rad, the link over %.3f rad\n",
      f.gear_ratio.value, f.gear_ratio.sigma, f.stiffness.value, f.stiffness.sigma, f.damping.value,
      f.link_range_rad);
  if (const int rc = write_text(a.report_dir + "/free.toml", commission::free_to_toml(f));
      rc != tools::kOk) {
    return rc;
  }
  std::printf("free fit: %s/free.toml (give it to the locked run: identify/commission --free)\n",
              a.report_dir.c_str());
  return tools::kOk;
}

// The identified joint's locked response tau / u at f (the loop model's plant, the fitted delay).
std::complex<double> model_response(const commission::IdentifiedModel& m, double f) {
  const commission::LoopPlant lp = commission::loop_plant_of(m, commission::SensorScales{});
  return commission::plant_response(lp, f) *
         std::polar(1.0, -2 * 3.14159265358979323846 * f * m.delay_s.value);
}

}  // namespace

std::string write_plots(const std::string& dir, const CommissionResult& c) {
  const commission::LockedFit& lf = c.identify.id.locked;
  const commission::IdentifiedModel& m = c.identify.id.model;
  if (lf.lines_hz.empty() || lf.period_time_s.empty() || !c.identify.id.ok()) {
    return "no locked fit to plot";
  }
  std::string bode = "f_hz,measured_db,measured_deg,model_db,model_deg,error_pct\n";
  for (size_t i = 0; i < lf.lines_hz.size(); ++i) {
    const std::complex<double> meas = lf.tau[i] / m.torque_gain.value / lf.u[i];
    const std::complex<double> model = model_response(m, lf.lines_hz[i]);
    bode += fmt("%.6g,%.6g,%.6g,", lf.lines_hz[i], 20 * std::log10(std::abs(meas)),
                std::arg(meas) * 57.2957795) +
            fmt("%.6g,%.6g,%.6g\n", 20 * std::log10(std::abs(model)), std::arg(model) * 57.2957795,
                100 * std::abs(meas - model) / std::abs(model));
  }
  std::string time = "t_s,u_measured_nm,u_model_nm\n";
  for (size_t k = 0; k < lf.period_time_s.size(); ++k) {
    time += fmt("%.6g,%.8g,%.8g\n", lf.period_time_s[k], lf.period_u_nm[k], lf.period_model_nm[k]);
  }
  const std::string bode_csv = dir + "/identify_bode.csv", time_csv = dir + "/identify_time.csv";
  for (const auto& [path, text] : {std::pair{bode_csv, bode}, std::pair{time_csv, time}}) {
    tools::OutputFile f;
    if (!f.open(path)) return f.error();
    f.write(text);
    if (!f.close()) return f.error();
  }
  // One plotter process with an argv (no shell); -B: no bytecode written beside the script (an
  // installed share/tjc/plot is the package's, left as the package put it).
  return tools::run_helper(
      {"/usr/bin/python3", "-B",
       tools::shipped_plot_script("plot_identify.py", TJC_IDENTIFY_PLOT_SCRIPT), "--bode", bode_csv,
       "--time", time_csv, "--out-dir", dir},
      {true});
}

int add_plots(const CommissionArgs& a, const CommissionResult& c) {
  if (!c.ok() || a.no_plots) return tools::kOk;
  if (const std::string e = write_plots(a.report_dir, c); !e.empty()) {
    std::fprintf(stderr, "jointctl: plotting the report failed: %s\n", e.c_str());
    return tools::kHelper;
  }
  return write_text(a.report_dir + "/report.md",
                    commission::report_markdown(c) +
                        "\n## Plots\n\nThe frequency response's model is the linear one tune "
                        "designs on: below ~20 Hz the difference is mostly the Coulomb friction it "
                        "does not have (the time-domain fit's motor equation has it).\n\n"
                        "![Measured vs model frequency response, locked link]"
                        "(bode.png)\n\n![Time-domain fit, the last excitation period]"
                        "(time_fit.png)\n\n![Residuals](residuals.png)\n");
}

int write_identification(const CommissionArgs& a, const CommissionResult& c) {
  if (const int rc = write_text(a.report_dir + "/report.md", commission::report_markdown(c));
      rc != tools::kOk) {
    return rc;
  }
  if (!c.ok()) {
    for (const auto& p : c.problems) std::fprintf(stderr, "jointctl: identify: %s\n", p.c_str());
    std::fprintf(stderr, "jointctl: identify: nothing written but report.md\n");
    return tools::kNegative;
  }
  if (const int rc = add_plots(a, c); rc != tools::kOk) return rc;
  if (const int rc =
          write_text(a.report_dir + "/model.toml", commission::model_to_toml(c.identify.id.model));
      rc != tools::kOk) {
    return rc;
  }
  std::printf("model: %s/model.toml\n", a.report_dir.c_str());
  return tools::kOk;
}

std::optional<int> run_commission_on_bus(const CommissionArgs& a, const CLI::App* sub,
                                         JointClient& c, uint8_t node,
                                         const std::string& sil_config) {
  const bool identify = sub == a.identify, commission = sub == a.commission;
  if (!identify && !commission) return std::nullopt;
  int rc = tools::kOk;
  const sil::SilConfig like = load_like(sil_config, &rc);
  if (rc != tools::kOk) return rc;
  commission::SensorScales scales = commission::scales_of(like);
  const bool free_link = identify && a.link == "free";
  const std::optional<commission::FreeFit> free = load_free(a.free_path, &rc);
  if (rc != tools::kOk) return rc;
  if (free_link && free) {
    std::fprintf(stderr, "jointctl: identify: --link free makes the free fit; --free takes one\n");
    return tools::kUsage;
  }
  if (free_link) {
    // Its own run: the fixture must be off (the fit refuses a link that does not move, the
    // locked run one that does), with nobody at a prompt to say so.
    std::fprintf(stderr,
                 "identify: node %u: rest, then a free multisine (the fixture removed; the link "
                 "within +-%.2g rad and %.2g rad/s) ...\n",
                 node, kFreeWindowRad, kFreeVelocityRadS);
    const BusRun bus = identify_on_bus(c, node, like, &scales, true, nullptr);
    if (bus.rc != tools::kOk) return bus.rc;
    for (const auto& l : bus.run.log) std::printf("%s\n", l.c_str());
    return write_free(a, bus);
  }
  if (commission) {
    // 1. calibrate, as `jointctl calibrate --link-locked` (the link is already in the fixture):
    // the torque sensor's offset at rest and the motor's and sensor's directions; a joint whose
    // sensors disagree with the drive is refused before anything is identified.
    CalibrateOptions co;
    co.link_locked = true;
    co.dry_run = a.dry_run;
    co.no_store = !a.store;
    std::fprintf(stderr, "commission: node %u: calibrate (link in the fixture) ...\n", node);
    if (const int crc = run_calibrate(c, node, co); crc != tools::kOk) {
      std::fprintf(stderr, "jointctl: commission: calibrate failed; nothing identified\n");
      return crc;
    }
  }
  std::fprintf(stderr, "%s: node %u: rest, then a locked multisine (link in the fixture) ...\n",
               identify ? "identify" : "commission", node);
  BusRun bus = identify_on_bus(c, node, like, &scales, false, free ? &*free : nullptr);
  if (bus.rc != tools::kOk) return bus.rc;
  CommissionResult r;
  r.identify = bus.run;
  r.problems = r.identify.id.problems;
  for (const auto& l : r.identify.log) std::printf("%s\n", l.c_str());
  if (identify || !r.ok()) return write_identification(a, r);

  // Tune on the identified model; the predictions are the SIL's on the identified joint.
  commission::TuneOptions topts;
  topts.bandwidth_hz = a.bandwidth_hz;
  topts.coarse = a.coarse;
  const commission::IdentifiedModel& m = r.identify.id.model;
  r.tune = commission::tune(m, scales, topts);
  if (!r.tune.ok) {
    r.problems.push_back("tune: " + r.tune.failure);
  } else {
    const sil::SilConfig identified = commission::identified_joint(like, m);
    commission::choose_on_sil(identified, bus.board, m, scales, &r.tune);
    r.tuned = commission::tuned_joint_config(bus.board, m, scales, r.tune.design);
    if (const control::ConfigError e = app::validate(r.tuned)) {
      r.problems.push_back(std::string("tune: the design is not a valid configuration: ") +
                           e.field);
    } else {
      r.verification = commission::verify(identified, r.tuned, {true, false, false});
      std::printf(
          "predicted on the identified joint: overshoot %.1f / %.1f / %.1f %% (0.2 / 2 / "
          "5 Nm), bandwidth %.1f Hz at 0.5 Nm\n",
          r.verification.overshoot_pct[0], r.verification.overshoot_pct[1],
          r.verification.overshoot_pct[2], r.verification.bandwidth_hz[0]);
    }
  }
  for (const auto& p : r.problems) std::fprintf(stderr, "jointctl: commission: %s\n", p.c_str());
  if (std::string e = commission::write_report(a.report_dir, like, r); !e.empty()) {
    std::fprintf(stderr, "jointctl: %s\n", e.c_str());
    return tools::kOutput;
  }
  if (const int prc = add_plots(a, r); prc != tools::kOk) return prc;
  if (!r.ok()) return tools::kNegative;
  if (a.dry_run) {
    std::printf("commission: dry run: nothing written to the joint\n");
    return tools::kOk;
  }
  // Written as temporary parameters: kept once a locked step on the joint confirms them.
  int written = 0;
  TemporaryParams tuned(c, node, "commission");
  client::Status s = write_differences(
      bus.board, r.tuned,
      [&](const p::ParamInfo& info, uint32_t bits) {
        return tuned.set(std::string(info.name).c_str(), bits);
      },
      &written);
  if (!s) return say(s.error(), "commission");
  StepCheck step;
  if (s = locked_step(c, node, 2.0, &step); !s) return say(s.error(), "commission");
  const double predicted = r.verification.overshoot_pct[1];
  std::printf(
      "on the joint: 2 Nm locked step, overshoot %.1f %% (predicted %.1f %%), %zu "
      "telemetry samples%s%s\n",
      step.overshoot_pct, predicted, step.samples, step.problem.empty() ? "" : ": ",
      step.problem.c_str());
  const double allowed = std::max(30.0, predicted + 15.0);
  if (!step.problem.empty() || step.overshoot_pct > allowed) {
    std::fprintf(stderr,
                 "jointctl: commission: the tuned parameters fail on the joint (%s); the previous "
                 "ones are restored\n",
                 step.problem.empty()
                     ? fmt("overshoot %.1f %% > %.0f %%", step.overshoot_pct, allowed).c_str()
                     : step.problem.c_str());
    (void)tuned.restore();  // clears a fault first; says which it could not
    // Read back: every parameter as it was before the tuned set (the calibration stays), shown.
    const auto after = read_config(c, node, like);
    if (!after) return say(after.error(), "commission");
    int differ = 0;
    (void)write_differences(
        *after, bus.board,
        [&](const p::ParamInfo& info, uint32_t) {
          std::fprintf(stderr, "jointctl: commission: %s was not restored\n",
                       std::string(info.name).c_str());
          return client::Status(client::Done{});
        },
        &differ);
    std::printf("commission: %d tuned parameters rolled back; read back, %d differ from before:\n",
                written, differ);
    if (client::Status ps = print_params_toml(c, node); !ps) return say(ps.error(), "commission");
    return tools::kNegative;
  }
  tuned.keep();
  if (a.store) {
    const auto v = c.set_param(node, static_cast<uint16_t>(p::ParamId::store_parameters), 1);
    if (!v) return say(v.error(), "commission");
  }
  std::printf("commission: %d parameters written%s\n", written, a.store ? ", stored" : "");
  return tools::kOk;
}

int run_identify_from_log(const CommissionArgs& a, uint8_t node, const std::string& sil_config) {
  int rc = tools::kOk;
  const sil::SilConfig like = load_like(sil_config, &rc);
  if (rc != tools::kOk) return rc;
  commission::SensorScales scales = commission::scales_of(like);
  const std::optional<commission::FreeFit> free = load_free(a.free_path, &rc);
  if (rc != tools::kOk) return rc;
  can_log::LogReader reader;
  if (!reader.open_file(a.from_log)) {
    std::fprintf(stderr, "jointctl: identify: %s\n", reader.open_error().c_str());
    return tools::kInput;
  }
  commission::RawTickAssembler raw(node, scales.period_s);
  can_log::LogFrame f;
  uint64_t rejected_lines = 0;
  for (;;) {
    const can_log::ReadStatus st = reader.next(f);
    if (st == can_log::ReadStatus::end) break;
    if (st == can_log::ReadStatus::error) {
      const can_log::LogError& e = reader.error();
      if (++rejected_lines <= 10) {
        std::fprintf(stderr, "jointctl: %s:%llu: %s (%s)\n", a.from_log.c_str(),
                     static_cast<unsigned long long>(e.line), std::string(e.message).c_str(),
                     std::string(can_log::to_string(e.kind)).c_str());
      }
      if (!e.frame_valid) continue;
    }
    if (f.error || f.extended || f.remote) continue;
    raw.on_frame(f.id, std::span<const uint8_t>(f.data.data(), f.length));
  }
  raw.flush();
  const std::vector<RawTick>& ticks = raw.ticks();
  std::printf(
      "%s: %llu lines, %llu frames; node %u: %zu raw ticks (%zu lost and interpolated), "
      "%llu lines rejected, %zu raw-stream frames that do not decode\n",
      a.from_log.c_str(), static_cast<unsigned long long>(reader.line_number()),
      static_cast<unsigned long long>(reader.frames()), node, ticks.size(), raw.filled(),
      static_cast<unsigned long long>(rejected_lines), raw.rejected());
  if (ticks.empty()) {
    std::fprintf(stderr,
                 "jointctl: identify: %s has no raw ticks of node %u (record an identify run "
                 "with jointctl --record, or candump -L while it runs)\n",
                 a.from_log.c_str(), node);
    return tools::kInput;
  }
  CommissionResult r;
  const commission::RecordParts parts = commission::split_record(ticks, 200, 3000);
  if (!parts.problem.empty()) {
    r.problems.push_back("log: " + parts.problem);
  } else if (const std::string lost =
                 filled_problem(raw.filled(), ticks.size(), a.from_log.c_str());
             !lost.empty()) {
    r.problems.push_back("log: " + lost);
  } else {
    r.identify.id =
        commission::identify_locked(parts.rest, parts.locked, scales, free ? &*free : nullptr);
    r.problems = r.identify.id.problems;
    r.identify.log.push_back("from " + a.from_log + ": rest " + std::to_string(parts.rest.size()) +
                             " ticks, locked " + std::to_string(parts.locked.size()) + " ticks");
  }
  for (const auto& l : r.identify.log) std::printf("%s\n", l.c_str());
  return write_identification(a, r);
}

}  // namespace tjc::jointctl
