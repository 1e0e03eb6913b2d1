#include "can_boards.hpp"

#include <time.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "booted_board.hpp"
#include "hal/socketcan_port.hpp"
#include "sil_board.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"

namespace tjc::sil {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

uint64_t realtime_us() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<uint64_t>(t.tv_sec) * 1'000'000u + static_cast<uint64_t>(t.tv_nsec) / 1000u;
}

}  // namespace

int run_boards_on_can(const SilConfig& config, control::Compensation compensation,
                      const CanBoardsOptions& o) {
  using Board = SilBoard<hal::SocketCanPort>;
  using Booted = BootedSilBoard<hal::SocketCanPort, sim::FileFlash>;
  // One socket per board, as separate boards have separate controllers.
  std::vector<std::unique_ptr<hal::SocketCanPort>> ports;
  std::vector<std::unique_ptr<sim::FileFlash>> stores;  // outlive the boards
  std::vector<std::unique_ptr<Board>> boards;
  std::vector<std::unique_ptr<sim::FileFlash>> boot_flashes;  // outlive the booted boards
  std::vector<std::unique_ptr<Booted>> booted;
  for (std::size_t i = 0; i < o.nodes.size(); ++i) {
    const uint8_t node = o.nodes[i];
    sim::FileFlash* store = nullptr;
    if (!o.param_stores.empty()) {
      // A directory, a FIFO (whose open would wait for a writer) or a device is no flash image.
      const std::string& path = o.param_stores.at(i);
      if (const std::string e = tools::check_regular_or_missing(path); !e.empty()) {
        std::fprintf(stderr, "joint_sil: --param-store %s\n", e.c_str());
        return tools::kInput;
      }
      sim::FileFlash::OpenResult f = sim::FileFlash::open(path);
      if (!f) {
        std::fprintf(stderr, "joint_sil: %s\n", f.error.c_str());
        return tools::kInput;
      }
      stores.push_back(std::move(f.flash));
      store = stores.back().get();
    }
    hal::SocketCanOptions so;
    so.fd = o.fd;
    hal::SocketCanOpenResult r = hal::SocketCanPort::open(o.interface, so);
    if (!r) {
      std::fprintf(stderr, "joint_sil: %s\n", r.error.c_str());
      return 6;
    }
    if (o.fd && !r.port->fd_enabled()) {
      std::fprintf(stderr, "joint_sil: %s is not CAN FD capable; drop --fd\n", o.interface.c_str());
      return 6;
    }
    ports.push_back(std::make_unique<hal::SocketCanPort>(std::move(*r.port)));
    app::CanEndpointConfig ep;
    ep.node = node;
    ep.fd = o.fd;
    if (!o.boot_flashes.empty()) {
      sim::FileFlash::OpenResult f = sim::FileFlash::open(o.boot_flashes.at(i), sil_boot_sectors());
      if (!f) {
        std::fprintf(stderr, "joint_sil: %s\n", f.error.c_str());
        return 2;
      }
      boot_flashes.push_back(std::move(f.flash));
      booted.push_back(std::make_unique<Booted>(config, compensation, *ports.back(), ep,
                                                o.link_locked, store, *boot_flashes.back()));
      booted.back()->start(realtime_us());
      const boot::BootDecision& d = booted.back()->decision();
      std::fprintf(stderr, "joint_sil: node %u: boot: %s (%s)\n", node,
                   d.jump ? "application" : "bootloader",
                   std::string(protocol::to_string(d.reason)).c_str());
      if (const control::ConfigError e = booted.back()->configure_error()) {
        std::fprintf(stderr, "joint_sil: configuration: %s\n", e.field);
        return 2;
      }
      continue;
    }
    boards.push_back(
        std::make_unique<Board>(config, compensation, *ports.back(), ep, o.link_locked, store));
    if (const control::ConfigError e = boards.back()->configure_error()) {
      std::fprintf(stderr, "joint_sil: configuration: %s\n", e.field);
      return 2;
    }
    if (store != nullptr) {
      // Printed even with --quiet: which parameters the joint runs with is not progress.
      std::fprintf(stderr, "joint_sil: node %u: %s (%s)\n", node,
                   describe(boards.back()->param_load()).c_str(), store->path().c_str());
    }
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!o.quiet) {
    std::fprintf(stderr, "joint_sil: %zu joint(s) on %s (%s), nodes", boards.size() + booted.size(),
                 o.interface.c_str(), o.fd ? "CAN FD" : "classic CAN");
    for (const uint8_t n : o.nodes) std::fprintf(stderr, " %u", n);
    std::fprintf(stderr, "; Ctrl-C stops\n");
  }

  const auto period_ns = static_cast<int64_t>(config.period_s * 1e9 + 0.5);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const timespec start = next;
  const uint64_t ticks =
      o.duration_s > 0 ? static_cast<uint64_t>(o.duration_s / config.period_s + 0.5) : UINT64_MAX;
  // A board's timer does not make up for lost periods in a burst: more than kMaxCatchUp periods
  // behind (a stalled or starved process, e.g. an overloaded emulator), the schedule restarts
  // from now and the missed periods are counted as skipped. Shorter delays are caught up, so the
  // average rate stays 1 kHz through scheduling jitter.
  constexpr int64_t kMaxCatchUp = 50;
  uint64_t overruns = 0;
  uint64_t skipped = 0;
  uint64_t k = 0;
  for (; k < ticks && !g_stop; ++k) {
    next.tv_nsec += period_ns;
    while (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const int64_t late_ns =
        (now.tv_sec - next.tv_sec) * 1'000'000'000 + (now.tv_nsec - next.tv_nsec);
    if (late_ns > period_ns) ++overruns;
    if (late_ns > kMaxCatchUp * period_ns) {
      skipped += static_cast<uint64_t>(late_ns / period_ns);
      next = now;
    }
    // The endpoint's clock is the wall clock, so echo replies line up with the host's.
    const uint64_t t_us = realtime_us();
    for (auto& b : boards) b->step(t_us);
    for (auto& b : booted) b->step(t_us);
    if (!o.quiet && isatty(STDERR_FILENO) && k % 1000 == 999) {
      std::fprintf(stderr, "\r%8.1f s  state", static_cast<double>(k + 1) * config.period_s);
      for (auto& b : boards) {
        std::fprintf(stderr, " %u:%u", b->endpoint().config().node,
                     static_cast<unsigned>(b->joint().state()));
      }
      std::fflush(stderr);
    }
  }
  if (!o.quiet) {
    timespec end{};
    clock_gettime(CLOCK_MONOTONIC, &end);
    const double elapsed_s = static_cast<double>(end.tv_sec - start.tv_sec) +
                             static_cast<double>(end.tv_nsec - start.tv_nsec) * 1e-9;
    std::fprintf(stderr, "%sjoint_sil: %llu ticks in %.3f s, %llu overruns, %llu periods skipped\n",
                 isatty(STDERR_FILENO) ? "\n" : "", static_cast<unsigned long long>(k), elapsed_s,
                 static_cast<unsigned long long>(overruns),
                 static_cast<unsigned long long>(skipped));
    for (std::size_t i = 0; i < booted.size(); ++i) {  // one per node when --boot-flash
      std::fprintf(stderr, "  node %u: %s after %u start(s)\n", o.nodes.at(i),
                   booted[i]->in_application() ? "application" : "bootloader", booted[i]->starts());
    }
    for (auto& b : boards) {
      const auto& rx = b->endpoint().rx_counters();
      std::fprintf(stderr, "  node %u: rx accepted %u, rejected %u, tx failures %u\n",
                   b->endpoint().config().node, rx.accepted, rx.rejected(),
                   b->endpoint().tx_failures());
    }
  }
  return 0;
}

}  // namespace tjc::sil
