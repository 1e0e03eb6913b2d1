// canif: brings up a SocketCAN interface through libsocketcan and reports it.
//   canif IFACE [--bitrate N] [--sample-point X] [--restart-ms N] [--up | --down]
// Without options it only reports: up/down, controller state, bit rate and sample point,
// restart-ms, error counters. Changing the bit timing or restart-ms needs the interface down: canif
// stops it for the change and starts it again when it was up (or --up is given).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <string>

#include "hal/socketcan_interface.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"

namespace {

using namespace tjc::hal;

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;   // the kernel refused an operation (message says why)
constexpr int kExitUsage = 2;    // bad arguments
constexpr int kExitNoIface = 3;  // no such interface, not CAN, or no CAN support

int report(const CanInterface& iface) {
  const auto up = iface.is_up();
  std::printf("%s: %s", iface.name().c_str(), up.value.value_or(false) ? "up" : "down");
  const auto state = iface.state();
  std::printf(", state %s", state ? to_string(*state.value) : "n/a");
  const auto bt = iface.bit_timing();
  if (bt) {
    std::printf(", bitrate %u bit/s, sample point %.3f", bt.value->bitrate,
                static_cast<double>(bt.value->sample_point_permille) / 1000.0);
  } else {
    std::printf(", bitrate n/a");
  }
  const auto restart = iface.restart_ms();
  if (restart) {
    std::printf(", restart-ms %u", *restart.value);
  }
  const auto counters = iface.error_counters();
  if (counters) {
    std::printf(", error counters tx %u rx %u", unsigned{counters.value->tx},
                unsigned{counters.value->rx});
  } else {
    std::printf(", error counters n/a");
  }
  std::printf("\n");
  if (bt) {
    std::printf(
        "  bit timing: tq %u ns, prop-seg %u, phase-seg1 %u, phase-seg2 %u, sjw %u, brp %u\n",
        bt.value->tq_ns, bt.value->prop_seg, bt.value->phase_seg1, bt.value->phase_seg2,
        bt.value->sjw, bt.value->brp);
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "canif: configure a SocketCAN interface through libsocketcan and report its state, bit\n"
      "rate and error counters. Changing the bit timing or restart-ms needs root (CAP_NET_ADMIN)\n"
      "and the interface down: canif stops it for the change and restarts it if it was up.\n"
      "Exit status: 0 ok, 1 the kernel refused an operation, 2 bad arguments, 3 no such CAN\n"
      "interface (or no CAN support in the kernel)."};
  std::string name;
  std::optional<uint32_t> bitrate, dbitrate, restart_ms;
  std::optional<double> sample_point;
  bool up = false, down = false;
  cli.add_option("IFACE", name, "the CAN interface, e.g. can0")->required();
  cli.add_option("--bitrate", bitrate, "nominal bit rate in bit/s (e.g. 1000000)")
      ->check(CLI::Range(1u, 8'000'000u));
  cli.add_option("--sample-point", sample_point, "sample point, 0 < X < 1 (e.g. 0.875)")
      ->check(tjc::tools::finite_range(0.001, 0.999));  // CLI::Range lets NaN through
  cli.add_option("--dbitrate", dbitrate, "CAN FD data bit rate in bit/s (see below)")
      ->check(CLI::Range(1u, 20'000'000u));
  cli.add_option("--restart-ms", restart_ms, "automatic restart after bus-off, ms (0: off)")
      ->check(CLI::Range(0u, 3'600'000u));
  auto* up_flag = cli.add_flag("--up", up, "start the interface (after configuring it)");
  cli.add_flag("--down", down, "stop the interface")->excludes(up_flag);
  tjc::tools::check_stdout_at_exit("canif");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return cli.exit(e);
  } catch (const CLI::ParseError& e) {
    cli.exit(e);
    return kExitUsage;
  }
  if (sample_point && !bitrate) {
    std::fprintf(stderr, "canif: --sample-point needs --bitrate\n");
    return kExitUsage;
  }
  if (dbitrate) {
    // libsocketcan (0.0.12, Debian 12) has no call for the data-phase bit timing.
    std::fprintf(stderr,
                 "canif: --dbitrate: libsocketcan has no call for the CAN FD data bit rate; use "
                 "iproute2: ip link set %s type can bitrate N dbitrate %u fd on\n",
                 name.c_str(), *dbitrate);
    return kExitFailed;
  }

  const CanInterface iface(name);
  if (const CanControlError e = iface.check()) {
    std::fprintf(stderr, "canif: %s\n", e.message.c_str());
    return kExitNoIface;
  }
  auto failed = [&](const CanControlError& e) {
    std::fprintf(stderr, "canif: %s\n", e.message.c_str());
    return kExitFailed;
  };
  const bool configure = bitrate || restart_ms;
  const bool was_up = iface.is_up().value.value_or(false);
  if ((down || configure) && was_up) {
    if (const auto e = iface.stop()) return failed(e);
    if (configure && !down) std::printf("%s: stopped to change the configuration\n", name.c_str());
  }
  if (bitrate) {
    const uint32_t sp = sample_point ? static_cast<uint32_t>(*sample_point * 1000.0 + 0.5) : 0u;
    if (const auto e = iface.set_bitrate(*bitrate, sp)) return failed(e);
  }
  if (restart_ms) {
    if (const auto e = iface.set_restart_ms(*restart_ms)) return failed(e);
  }
  if (up || (configure && was_up && !down)) {
    if (const auto e = iface.start()) return failed(e);
  }
  return report(iface);
}
