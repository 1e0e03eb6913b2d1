// busload: the worst-case CAN bus load of a configuration of joints, message rates and classic or
// CAN FD bit rates, against the protocol's two targets (docs/PROTOCOL.md, "Bus load").
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "bus_load.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"

namespace {

using namespace tjc::busload;

std::string format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string mbit(double bitrate) {
  return format("%g", bitrate / 1e6);
}

std::string sent(const StreamLoad& s) {
  switch (s.scope) {
    case Scope::per_joint:
      return "per joint";
    case Scope::per_group:
      return "per " + std::to_string(s.joints_per_frame) + " joints";
    case Scope::per_bus:
      return "per bus";
  }
  return "?";
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x",
                    static_cast<unsigned>(static_cast<unsigned char>(ch)));
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  return std::isfinite(v) ? format("%.10g", v) : "null";
}

void print_table(const BusConfig& c, const Report& r) {
  const std::string bus =
      c.fd ? "CAN FD " + mbit(c.arbitration_bitrate) + "/" + mbit(c.data_bitrate) + " Mbit/s"
           : "classic CAN " + mbit(c.arbitration_bitrate) + " Mbit/s";
  std::printf("busload: %d joint%s, %s, worst-case bit stuffing, interframe space included\n",
              c.joints, c.joints == 1 ? "" : "s", bus.c_str());
  std::printf("%-18s %-14s %9s %10s %5s %10s %9s %11s %8s\n", "message", "sent", "rate Hz",
              "frames/s", "bytes", c.fd ? "bits a+d" : "bits", "us/frame", "us/s", "load %");
  for (const StreamLoad& s : r.streams) {
    const std::string bits =
        c.fd ? std::to_string(s.arbitration_bits) + "+" + std::to_string(s.data_bits)
             : std::to_string(s.bits_per_frame);
    std::printf("%-18s %-14s %9.10g %10.10g %5u %10s %9.2f %11.1f %8.3f\n", s.message.c_str(),
                sent(s).c_str(), s.rate_hz, s.frames_per_s, s.payload_bytes, bits.c_str(),
                s.us_per_frame, s.us_per_s, s.percent);
  }
  std::printf("total: %.10g frames/s, %.1f us/s, %.3f %% of the bus%s\n", r.total_frames_per_s,
              r.total_us_per_s, r.total_percent, r.total_percent > 100.0 ? " (does not fit)" : "");
  for (const TargetCheck& t : r.targets) {
    std::printf("target %s: %.3f %% <= %g %%: %s\n", t.description.c_str(), t.percent,
                t.limit_percent, t.met ? "PASS" : "FAIL");
  }
}

void print_json(const BusConfig& c, const Report& r) {
  std::string out =
      "{\"joints\": " + std::to_string(c.joints) + ", \"fd\": " + (c.fd ? "true" : "false") +
      ", \"arbitration_bitrate\": " + json_number(c.arbitration_bitrate) +
      ", \"data_bitrate\": " + (c.fd ? json_number(c.data_bitrate) : "null") + ",\n \"streams\": [";
  for (std::size_t i = 0; i < r.streams.size(); ++i) {
    const StreamLoad& s = r.streams[i];
    out += std::string(i == 0 ? "" : ",") + "\n  {\"message\": " + json_string(s.message) +
           ", \"scope\": " + json_string(scope_name(s.scope)) +
           ", \"joints_per_frame\": " + std::to_string(s.joints_per_frame) +
           ", \"rate_hz\": " + json_number(s.rate_hz) +
           ", \"frames_per_s\": " + json_number(s.frames_per_s) +
           ", \"payload_bytes\": " + std::to_string(s.payload_bytes) +
           ", \"arbitration_bits\": " + std::to_string(s.arbitration_bits) +
           ", \"data_bits\": " + std::to_string(s.data_bits) +
           ", \"bits_per_frame\": " + std::to_string(s.bits_per_frame) +
           ", \"us_per_frame\": " + json_number(s.us_per_frame) +
           ", \"us_per_s\": " + json_number(s.us_per_s) +
           ", \"percent\": " + json_number(s.percent) + "}";
  }
  out += "],\n \"total\": {\"frames_per_s\": " + json_number(r.total_frames_per_s) +
         ", \"us_per_s\": " + json_number(r.total_us_per_s) +
         ", \"percent\": " + json_number(r.total_percent) + "},\n \"targets\": [";
  for (std::size_t i = 0; i < r.targets.size(); ++i) {
    const TargetCheck& t = r.targets[i];
    out += std::string(i == 0 ? "" : ",") + "\n  {\"description\": " + json_string(t.description) +
           ", \"percent\": " + json_number(t.percent) +
           ", \"limit_percent\": " + json_number(t.limit_percent) +
           ", \"met\": " + (t.met ? "true" : "false") + "}";
  }
  out += "]}\n";
  std::fputs(out.c_str(), stdout);
}

// "MESSAGE=HZ" -> (MESSAGE, HZ), or false.
bool split_rate(const std::string& arg, std::string& message, double& hz) {
  const std::size_t eq = arg.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == arg.size()) return false;
  message = arg.substr(0, eq);
  const std::string value = arg.substr(eq + 1);
  char* end = nullptr;
  hz = std::strtod(value.c_str(), &end);
  return end != nullptr && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "busload: worst-case CAN bus load of the joint protocol for a configuration (every\n"
      "stuffable bit stuffed, 11-bit ids, interframe space included; docs/PROTOCOL.md).\n"
      "Default traffic, torque mode, at the protocol's nominal rates: torque_group (one frame\n"
      "per 4 joints classic, 8 on CAN FD), host_heartbeat (one per bus), telemetry_fast,\n"
      "telemetry_slow and heartbeat (one per joint). Prints a table per message and the total,\n"
      "and the verdict against the protocol's targets where they apply: classic 1 Mbit/s, per\n"
      "joint, command share + telemetry_fast at 1 kHz <= 16 %; CAN FD 1/5 Mbit/s, 6 joints,\n"
      "torque_group + telemetry_fast at 1 kHz <= 50 %. Exit status 0, or 2 on bad arguments."};
  int joints = 1;
  bool fd = false, only_fast = false, json = false;
  double bitrate = 1e6, data_bitrate = 5e6;
  std::vector<std::string> rates;
  cli.add_option("--joints", joints, "joints on the bus (1..63)")
      ->check(CLI::Range(1, 63))
      ->capture_default_str();
  CLI::Option* fd_flag = cli.add_flag("--fd", fd, "CAN FD with bit-rate switch (FD layouts)");
  cli.add_option("--bitrate", bitrate,
                 "classic bit rate, or the FD arbitration (nominal) bit rate, in bit/s")
      ->check(tjc::tools::finite_range(1e3, 2e7))
      ->capture_default_str();
  cli.add_option("--data-bitrate", data_bitrate, "CAN FD data-phase bit rate in bit/s")
      ->check(tjc::tools::finite_range(1e3, 2e7))
      ->capture_default_str()
      ->needs(fd_flag);
  cli.add_option("--rate", rates,
                 "MESSAGE=HZ: set a message's rate, or add a message (one frame per joint); "
                 "repeatable")
      ->type_name("MESSAGE=HZ");
  cli.add_flag("--only-fast", only_fast,
               "only the 1 kHz command + telemetry pair (torque_group, telemetry_fast)");
  cli.add_flag("--json", json, "print the report as JSON instead of the table");
  tjc::tools::check_stdout_at_exit("busload");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    cli.exit(e);
    return 2;
  }

  BusConfig config = default_config(joints, fd);
  config.arbitration_bitrate = bitrate;
  config.data_bitrate = data_bitrate;
  config.streams = default_streams(fd, only_fast);
  for (const std::string& arg : rates) {
    std::string message;
    double hz = 0.0;
    if (!split_rate(arg, message, hz)) {
      std::fprintf(stderr, "busload: --rate %s: expected MESSAGE=HZ, e.g. telemetry_slow=200\n",
                   arg.c_str());
      return 2;
    }
    if (const auto error = set_rate(config, message, hz)) {
      std::fprintf(stderr, "busload: --rate %s: %s\n", arg.c_str(), error->c_str());
      return 2;
    }
  }
  const ComputeResult result = compute(config);
  if (!result) {
    std::fprintf(stderr, "busload: %s\n", result.error.c_str());
    return 2;
  }
  if (json) {
    print_json(config, *result.report);
  } else {
    print_table(config, *result.report);
  }
  return 0;
}
