// jointctl: the joint protocol from a shell. Talks to joints on a SocketCAN interface (--can) or
// to simulated joints in-process (--sil N). Subcommands run in the order given, so one line can
// enable a joint, command it and stream its telemetry:
//   jointctl --sil 1 mode torque enable torque 2.0 --hold 0.5 stream --duration 0.2 -o t.csv
// Exit status: the tools' convention (tool_common/exit_codes.hpp, docs/JOINTCTL.md): 2 usage,
// 3 no answer, 4 refused by the joint, 5 joint in fault, 6 bus error, 7 protocol mismatch,
// 8 input file, 9 output file.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cmd_calibrate.hpp"
#include "cmd_commission.hpp"
#include "cmd_dashboard.hpp"
#include "cmd_identify.hpp"
#include "cmd_params_toml.hpp"
#include "cmd_update.hpp"
#include "exit_status.hpp"
#include "joint_client.hpp"
#include "recording_bus.hpp"
#include "sil_config.hpp"
#include "sil_transport.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"
#ifdef TJC_HAVE_SOCKETCAN
#include "socketcan_transport.hpp"
#endif

namespace {

using namespace tjc;
namespace p = tjc::protocol;

using tools::kFault, tools::kInput, tools::kMismatch, tools::kNoAnswer, tools::kOk, tools::kOutput,
    tools::kRefused, tools::kTransport, tools::kUsage;

int fail(const client::ClientError& e) {
  std::fprintf(stderr, "jointctl: %s\n", e.message.c_str());
  return jointctl::exit_code(e.code);
}

// Telemetry as CSV, one row per telemetry_fast frame (the --telemetry file and `stream`).
class TelemetryCsv {
 public:
  explicit TelemetryCsv(tools::OutputFile& out) : out_(out) {
    out_.write(
        "time_s,node,state,mode,joint_torque_nm,link_angle_rad,link_velocity_rad_s,"
        "motor_torque_nm,dob_estimate_nm,seq\n");
  }
  void on_frame(const hal::CanFrame& f) {
    if (p::function_of(f.id) != p::TelemetryFast::kFunction || f.extended || f.remote) return;
    p::TelemetryFast t;
    if (p::decode(f.payload(), &t) != p::DecodeStatus::ok) return;
    // motor_torque_nm and dob_estimate_nm exist only in the FD layout: empty, never 0, on a
    // classic frame.
    char fd_only[64] = ",";
    if (t.fd) {
      std::snprintf(fd_only, sizeof fd_only, "%.6g,%.6g", static_cast<double>(t.motor_torque_nm),
                    static_cast<double>(t.dob_estimate_nm));
    }
    char line[256];
    std::snprintf(line, sizeof line, "%.6f,%u,%s,%s,%.6g,%.7g,%.6g,%s,%u\n",
                  static_cast<double>(f.timestamp_us) * 1e-6, p::node_of(f.id),
                  std::string(p::to_string(t.state)).c_str(),
                  std::string(p::to_string(t.mode)).c_str(), static_cast<double>(t.joint_torque_nm),
                  static_cast<double>(t.link_angle_rad), static_cast<double>(t.link_velocity_rad_s),
                  fd_only, t.seq);
    out_.write(line);
    ++rows_;
  }
  uint64_t rows() const { return rows_; }

 private:
  tools::OutputFile& out_;
  uint64_t rows_ = 0;
};

struct Options {
  std::string can;
  int sil = 0;
  std::string sil_config;
  std::string sil_plant;
  bool fd = false;
  int node = 1;
  double timeout_ms = 100;
  std::string telemetry_csv;
  std::string record_log;
};

// A joint in fault: its fault_report names the fault, but it may still be on its way (the
// telemetry that shows the state can arrive first), so wait for it up to the request timeout.
int report_fault(client::JointClient& c, uint8_t node, uint64_t since_us) {
  const uint64_t deadline = c.bus().now_us() + c.options().timeout_us;
  while (!(c.view(node).fault_report && c.view(node).fault_time_us >= since_us) &&
         c.bus().now_us() < deadline) {
    c.listen(2'000);
  }
  const client::JointView& v = c.view(node);
  const uint16_t faults =
      v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
  std::fprintf(stderr, "jointctl: node %d faulted (%s)\n", node,
               client::fault_names(faults).c_str());
  return kFault;
}

// Setpoints at `rate_hz` for `hold_s` (at least one), with host heartbeats every 20 ms; stops
// early if the joint faults or answers a setpoint with an error_report.
template <class Send>
int hold(client::JointClient& c, uint8_t node, double hold_s, double rate_hz, Send send_one) {
  const auto interval = static_cast<uint64_t>(1e6 / rate_hz);
  const uint64_t start = c.bus().now_us();
  // An error_report the joint sent for this node since the first setpoint: name it and stop.
  const auto refused = [&] {
    const client::JointView& v = c.view(node);
    if (!v.error_report || v.error_time_us < start) return false;
    std::fprintf(stderr, "jointctl: node %d %s\n", node, client::describe(*v.error_report).c_str());
    return true;
  };
  const uint64_t end = start + static_cast<uint64_t>(hold_s * 1e6);
  uint64_t next_heartbeat = start;
  do {
    const uint64_t t = c.bus().now_us();
    if (client::Status s = send_one(); !s) return fail(s.error());
    if (t >= next_heartbeat) {
      if (client::Status s = c.host_heartbeat(node); !s) return fail(s.error());
      next_heartbeat = t + 20'000;
    }
    c.listen(interval);
    if (refused()) return kRefused;
    const client::JointView& v = c.view(node);
    if (v.fast && v.fast->state == p::State::fault) return report_fault(c, node, start);
  } while (c.bus().now_us() < end);
  // An answer to the last setpoint takes a bus round trip: wait for it before saying "done".
  c.listen(std::min<uint64_t>(c.options().timeout_us, 20'000));
  if (refused()) return kRefused;
  const client::JointView& v = c.view(node);
  if (v.fast && v.fast->state == p::State::fault) return report_fault(c, node, start);
  return kOk;
}

int list(client::JointClient& c) {
  const auto nodes = c.discover(std::max<uint64_t>(c.options().timeout_us, 50'000));
  if (!nodes) return fail(nodes.error());
  if (nodes->empty()) {
    std::fprintf(stderr, "jointctl: no joint answered the discovery request\n");
    return kNoAnswer;
  }
  std::printf("node  protocol  spec_hash   fd  raw  state\n");
  bool all_compatible = true;
  for (const client::NodeInfo& n : *nodes) {
    c.poll();
    const client::JointView& v = c.view(n.node);
    const std::string state = v.fast        ? std::string(p::to_string(v.fast->state))
                              : v.heartbeat ? std::string(p::to_string(v.heartbeat->state))
                                            : "?";
    std::printf("%4u  %u.%-6u  0x%08x  %-3s %-4s %s%s\n", n.node, n.protocol_major,
                n.protocol_minor, n.spec_hash, n.fd_capable ? "yes" : "no",
                n.raw_capable ? "yes" : "no", state.c_str(),
                n.compatible() ? "" : "  (INCOMPATIBLE: other protocol version or spec)");
    all_compatible = all_compatible && n.compatible();
  }
  return all_compatible ? kOk : kMismatch;
}

int show_param(const client::ParamValue& v) {
  std::printf("%-34s %s\n", std::string(v.info->name).c_str(), v.to_string().c_str());
  return kOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"jointctl: list, command and configure torque joints over CAN (or simulated ones)"};
  app.require_subcommand(1, 0);
  Options o;
  auto* can_opt = app.add_option("--can", o.can, "SocketCAN interface (e.g. can0, vcan0)");
  auto* sil_opt =
      app.add_option("--sil", o.sil, "simulate N joints (nodes 1..N) in-process instead")
          ->check(CLI::Range(1, 63));
  can_opt->excludes(sil_opt);
  app.add_option("--sil-config", o.sil_config, "joint_sil TOML configuration for --sil");
  app.add_option("--plant", o.sil_plant,
                 "with --sil: joint_sil plant TOML, the simulated joints apart from what "
                 "--sil-config tells their firmware")
      ->needs(sil_opt);
  app.add_flag("--fd", o.fd, "CAN FD layouts (the joints must be FD capable)");
  app.add_option("-n,--node", o.node, "joint node id")->check(CLI::Range(1, 63));
  app.add_option("--timeout", o.timeout_ms, "per-request timeout, ms")
      ->check(tools::finite_range(1.0, 60000.0));
  app.add_option("--telemetry", o.telemetry_csv,
                 "write every telemetry_fast frame of the whole run to this CSV");
  app.add_option("--record", o.record_log,
                 "write every frame of the whole run (sent and received) to this candump -L log");

  // Subcommands, each with its own options; run in command-line order.
  auto* cmd_list = app.add_subcommand("list", "discover the joints on the bus");
  auto* cmd_enable = app.add_subcommand("enable", "enable the drive (disabled/ready -> enabled)");
  auto* cmd_disable = app.add_subcommand("disable", "disable the drive (the link is free)");
  auto* cmd_qstop = app.add_subcommand("quick-stop", "damp, then hold where the link stops");
  auto* cmd_clear = app.add_subcommand("clear-faults", "fault -> disabled");
  auto* cmd_mode = app.add_subcommand("mode", "select the control mode");
  std::string mode_name;
  cmd_mode->add_option("mode", mode_name, "torque or position")
      ->required()
      ->check(CLI::IsMember({"torque", "position"}));

  auto* cmd_torque = app.add_subcommand("torque", "joint torque setpoints");
  float torque_nm = 0;
  double torque_hold = 0, torque_rate = 500;
  // Setpoint values: finite here; the protocol's ranges are checked by the client library.
  const CLI::Validator setpoint = tools::finite_range(-1e6, 1e6);
  cmd_torque->add_option("torque_nm", torque_nm, "joint torque, Nm")->required()->check(setpoint);
  cmd_torque->add_option("--hold", torque_hold, "keep sending for this long, s (0: one frame)")
      ->check(tools::finite_range(0.0, 3600.0));
  cmd_torque->add_option("--rate", torque_rate, "setpoints per second")
      ->check(tools::finite_range(1.0, 1000.0));

  auto* cmd_position = app.add_subcommand("position", "link position setpoints");
  float angle_rad = 0, velocity = 0, torque_ff = 0;
  double position_hold = 0, position_rate = 500;
  cmd_position->add_option("angle_rad", angle_rad, "link angle, rad")->required()->check(setpoint);
  cmd_position->add_option("--velocity", velocity, "velocity feed-forward, rad/s")->check(setpoint);
  cmd_position->add_option("--ff", torque_ff, "torque feed-forward, Nm")->check(setpoint);
  cmd_position->add_option("--hold", position_hold, "keep sending for this long, s")
      ->check(tools::finite_range(0.0, 3600.0));
  cmd_position->add_option("--rate", position_rate, "setpoints per second")
      ->check(tools::finite_range(1.0, 1000.0));

  auto* cmd_stream = app.add_subcommand("stream", "telemetry to CSV");
  double stream_s = 1.0;
  std::string stream_out = "-";
  cmd_stream->add_option("-d,--duration", stream_s, "seconds")
      ->check(tools::finite_range(0.0, 86400.0));
  cmd_stream->add_option("-o,--output", stream_out, "CSV file ('-': stdout)");

  auto* cmd_record = app.add_subcommand("record", "every frame on the bus to a candump -L log");
  double record_s = 1.0;
  std::string record_out;
  cmd_record->add_option("-d,--duration", record_s, "seconds")
      ->check(tools::finite_range(0.0, 86400.0));
  cmd_record->add_option("-o,--output", record_out, "candump log file ('-': stdout)")->required();

  auto* cmd_param = app.add_subcommand("param", "read a parameter, or write it with a value");
  std::string param_name, param_value;
  cmd_param->add_option("name", param_name, "parameter name or id (see `params`)")->required();
  cmd_param->add_option("value", param_value, "new value (in the parameter's unit)");
  auto* cmd_params = app.add_subcommand("params", "read every parameter");
  jointctl::ParamsToml params_toml;
  jointctl::add_params_toml(app, *cmd_params, params_toml);
  auto* cmd_store = app.add_subcommand("store", "store the parameters in non-volatile memory");
  auto* cmd_faults = app.add_subcommand("faults", "state and latched faults (exit 5 if any)");
  auto* cmd_latency = app.add_subcommand("latency", "round-trip time of echo requests");
  int latency_count = 100;
  double latency_interval_ms = 2;
  cmd_latency->add_option("-c,--count", latency_count, "requests")->check(CLI::Range(1, 1000000));
  cmd_latency->add_option("--interval", latency_interval_ms, "ms between requests")
      ->check(tools::finite_range(0.0, 10000.0));

  jointctl::DashboardArgs dashboard_args;
  auto* cmd_dashboard = jointctl::add_dashboard_command(app, dashboard_args);
  jointctl::CalibrateOptions calibrate_options;
  auto* cmd_calibrate = jointctl::add_calibrate_command(app, calibrate_options);
  const auto cmd_update = jointctl::add_update_command(app);
  jointctl::CommissionArgs commission_args;
  jointctl::add_commission_commands(app, commission_args);

  tools::check_stdout_at_exit("jointctl");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kOk : kUsage;
  }
  if (jointctl::update_inspect_only(app, *cmd_update))
    return jointctl::run_update_inspect(*cmd_update);
  if (const auto rc = jointctl::run_commission_commands(commission_args, o.sil, o.sil_config,
                                                        o.sil_plant, o.node)) {
    return *rc;
  }
  if (o.can.empty() && o.sil == 0) {
    std::fprintf(stderr, "jointctl: say where the joints are: --can IFACE or --sil N\n");
    return kUsage;
  }

  // The transport.
  std::unique_ptr<client::HostBus> bus;
  if (o.sil > 0) {
    sil::SilConfig config = sil::default_config();
    if (!o.sil_config.empty()) {
      const auto issues = sil::load_config_file(o.sil_config, &config);
      if (!issues.empty()) {
        for (const auto& i : issues) std::fprintf(stderr, "jointctl: %s\n", i.to_string().c_str());
        return kInput;
      }
    }
    if (!o.sil_plant.empty()) {
      const auto issues = sil::load_plant_file(o.sil_plant, &config);
      if (!issues.empty()) {
        for (const auto& i : issues) std::fprintf(stderr, "jointctl: %s\n", i.to_string().c_str());
        return kInput;
      }
    }
    std::vector<uint8_t> nodes;
    for (int i = 1; i <= o.sil; ++i) nodes.push_back(static_cast<uint8_t>(i));
    sil::SilBusOptions options;
    options.fd = o.fd;
    if (o.fd) options.bus.data_bitrate = 5'000'000;
    bus = std::make_unique<client::SilTransport>(config, nodes, options);
  } else {
#ifdef TJC_HAVE_SOCKETCAN
    auto opened = client::SocketCanTransport::open(o.can, o.fd);
    if (!opened) {
      std::fprintf(stderr, "jointctl: %s\n", opened.error().c_str());
      return kTransport;
    }
    bus = std::move(*opened);
#else
    std::fprintf(stderr, "jointctl: built without SocketCAN support (hal/socketcan)\n");
    return kTransport;
#endif
  }

  // No output may replace the input (--sil-config); each is checked before it is created.
  const std::vector<std::string> inputs{o.sil_config, o.sil_plant, params_toml.file};
  for (const auto& [option, path] :
       {std::pair<const char*, const std::string&>{"--telemetry", o.telemetry_csv},
        {"--record", o.record_log},
        {"stream -o", stream_out},
        {"record -o", record_out}}) {
    if (std::string e = tools::check_not_an_input(path, inputs, option); !e.empty()) {
      std::fprintf(stderr, "jointctl: %s\n", e.c_str());
      return kOutput;
    }
  }

  client::ClientOptions copts;
  copts.timeout_us = static_cast<uint64_t>(o.timeout_ms * 1000);
  // Every frame passes the recorder: --record's log for the whole run, `record`'s while it runs.
  const std::string log_iface = o.sil > 0 ? "sil" : o.can;
  client::FrameLog run_log;
  client::RecordingBus recorder(*bus);
  if (!o.record_log.empty()) {
    if (!run_log.open(o.record_log, log_iface)) {
      std::fprintf(stderr, "jointctl: --record: %s\n", run_log.error().c_str());
      return kOutput;
    }
    recorder.attach(&run_log);
  }
  client::JointClient c(recorder, copts);
  tools::OutputFile telemetry_file;
  std::optional<TelemetryCsv> telemetry;
  std::optional<TelemetryCsv> stream_csv;
  if (!o.telemetry_csv.empty()) {
    if (!telemetry_file.open(o.telemetry_csv)) {
      std::fprintf(stderr, "jointctl: --telemetry: %s\n", telemetry_file.error().c_str());
      return kOutput;
    }
    telemetry.emplace(telemetry_file);
  }
  c.on_frame = [&](const hal::CanFrame& f) {
    if (telemetry) telemetry->on_frame(f);
    if (stream_csv) stream_csv->on_frame(f);
  };
  const auto node = static_cast<uint8_t>(o.node);

  for (CLI::App* sub : app.get_subcommands()) {
    int rc = kOk;
    client::Status s = client::Done{};
    if (sub == cmd_list) {
      rc = list(c);
    } else if (sub == cmd_update->app) {
      rc = jointctl::run_update(*cmd_update, recorder, o.fd, o.node);
    } else if (sub == cmd_enable) {
      s = c.enable(node);
    } else if (sub == cmd_disable) {
      s = c.disable(node);
    } else if (sub == cmd_qstop) {
      s = c.quick_stop(node);
    } else if (sub == cmd_clear) {
      s = c.clear_faults(node);
    } else if (sub == cmd_mode) {
      s = c.select_mode(node, mode_name == "position" ? p::Mode::position : p::Mode::torque);
    } else if (sub == cmd_torque) {
      rc = hold(c, node, torque_hold, torque_rate, [&] { return c.torque(node, torque_nm); });
    } else if (sub == cmd_position) {
      rc = hold(c, node, position_hold, position_rate,
                [&] { return c.position(node, angle_rad, velocity, torque_ff); });
    } else if (sub == cmd_stream) {
      tools::OutputFile out;
      if (!out.open(stream_out)) {
        std::fprintf(stderr, "jointctl: stream: %s\n", out.error().c_str());
        return kOutput;
      }
      stream_csv.emplace(out);
      c.listen(static_cast<uint64_t>(stream_s * 1e6));
      const uint64_t rows = stream_csv->rows();
      stream_csv.reset();
      if (!out.close()) {
        std::fprintf(stderr, "jointctl: stream: %s\n", out.error().c_str());
        return kOutput;
      }
      if (rows == 0) {
        std::fprintf(stderr, "jointctl: no telemetry from any joint in %.3g s\n", stream_s);
        rc = kNoAnswer;
      }
    } else if (sub == cmd_record) {
      client::FrameLog log;
      if (!log.open(record_out, log_iface)) {
        std::fprintf(stderr, "jointctl: record: %s\n", log.error().c_str());
        return kOutput;
      }
      recorder.attach(&log);
      c.listen(static_cast<uint64_t>(record_s * 1e6));
      recorder.detach(&log);
      if (!log.close()) {
        std::fprintf(stderr, "jointctl: record: %s: %s\n", record_out.c_str(), log.error().c_str());
        return kOutput;
      }
      if (log.frames() == 0) {
        std::fprintf(stderr, "jointctl: record: no frame on the bus in %.3g s\n", record_s);
        rc = kNoAnswer;
      }
    } else if (sub == cmd_param) {
      const p::ParamInfo* info = client::JointClient::find_param(param_name);
      if (info == nullptr) {
        std::fprintf(stderr, "jointctl: no parameter '%s' (jointctl params lists them)\n",
                     param_name.c_str());
        return kUsage;
      }
      if (param_value.empty()) {
        const auto v = c.get_param(node, info->id);
        rc = v ? show_param(*v) : fail(v.error());
      } else {
        const auto bits = client::JointClient::parse_param_value(*info, param_value);
        if (!bits) return fail(bits.error());
        const auto v = c.set_param(node, info->id, *bits);
        rc = v ? show_param(*v) : fail(v.error());
      }
    } else if (sub == cmd_params && params_toml.format == "toml") {
      s = jointctl::print_params_toml(c, node);
    } else if (sub == params_toml.load) {
      rc = jointctl::run_load(c, node, params_toml, &s);
    } else if (sub == cmd_params) {
      for (const p::ParamInfo& info : p::kParameters) {
        const auto v = c.get_param(node, info.id);
        if (!v) return fail(v.error());
        show_param(*v);
      }
    } else if (sub == cmd_store) {
      const auto v = c.set_param(node, static_cast<uint16_t>(p::ParamId::store_parameters), 1);
      if (!v) return fail(v.error());
      std::printf("stored\n");
    } else if (sub == cmd_faults) {
      const auto t = c.next_telemetry(node);
      if (!t) return fail(t.error());
      c.listen(20'000);  // a telemetry_slow (100 Hz) with the fault bits
      const client::JointView& v = c.view(node);
      const uint16_t faults =
          v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
      const bool latched = v.fast->state == p::State::fault;
      std::printf("node %u: %s, faults: %s\n", node,
                  std::string(p::to_string(v.fast->state)).c_str(),
                  latched ? client::fault_names(faults).c_str() : "none");
      rc = latched ? kFault : kOk;
    } else if (sub == cmd_dashboard) {
      rc = jointctl::run_dashboard(c, recorder, *bus, log_iface, dashboard_args);
    } else if (sub == cmd_calibrate) {
      rc = jointctl::run_calibrate(c, node, calibrate_options);
    } else if (const auto crc =
                   jointctl::run_commission_on_bus(commission_args, sub, c, node, o.sil_config)) {
      rc = *crc;
    } else if (sub == cmd_latency) {
      const auto st =
          c.latency(node, latency_count, static_cast<uint64_t>(latency_interval_ms * 1000));
      if (!st) return fail(st.error());
      std::printf(
          "echo round trip, %d of %d answered: min %.0f us, median %.0f us, "
          "p99 %.0f us, max %.0f us, mean %.1f us\n",
          st->received, st->sent, st->min_us, st->median_us, st->p99_us, st->max_us, st->mean_us);
    }
    if (!s) return fail(s.error());
    if (rc != kOk) return rc;
  }
  if (!run_log.close()) {
    std::fprintf(stderr, "jointctl: --record: %s: %s\n", o.record_log.c_str(),
                 run_log.error().c_str());
    return kOutput;
  }
  if (telemetry) {
    telemetry.reset();
    if (!telemetry_file.close()) {
      std::fprintf(stderr, "jointctl: --telemetry: %s\n", telemetry_file.error().c_str());
      return kOutput;
    }
  }
  return kOk;
}
