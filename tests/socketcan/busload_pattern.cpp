// busload_pattern: puts the protocol's periodic 1 kHz traffic (torque_group commands +
// telemetry_fast per joint, classic CAN, `busload --only-fast`) on a SocketCAN interface through
// the project's driver, paced by absolute 1 ms deadlines, and prints what the project's bus-load
// calculator (tools/busload) predicts for it, as shell assignments for the VM script:
//   busload_pattern IFACE JOINTS SECONDS BITRATE
// prints expected_bits_per_s=..., expected_frames_per_s=..., expected_percent=...,
// bits_per_frame=... first, then runs, then sent_frames=... late_ticks=... (exit 1 on a send
// error).
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bus_load.hpp"
#include "hal/socketcan_port.hpp"
#include "protocol/joint_protocol.hpp"

namespace {

struct Source {
  uint32_t id;
  uint8_t length;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: busload_pattern IFACE JOINTS SECONDS BITRATE\n");
    return 2;
  }
  const int joints = std::atoi(argv[2]);
  const int seconds = std::atoi(argv[3]);
  tjc::busload::BusConfig config = tjc::busload::default_config(joints, false);
  config.streams = tjc::busload::default_streams(false, /*only_fast=*/true);
  config.arbitration_bitrate = std::atof(argv[4]);
  const tjc::busload::ComputeResult result = tjc::busload::compute(config);
  if (!result) {
    std::fprintf(stderr, "busload_pattern: %s\n", result.error.c_str());
    return 2;
  }
  // One frame source per frame the calculator counts in a 1 ms period (all streams are 1 kHz).
  std::vector<Source> sources;
  double bits_per_s = 0.0;
  for (const tjc::busload::StreamLoad& s : result.report->streams) {
    if (s.rate_hz != 1000.0) {
      std::fprintf(stderr, "busload_pattern: %s is not 1 kHz\n", s.message.c_str());
      return 2;
    }
    uint8_t function = 0;
    for (const auto& m : tjc::protocol::kMessages) {
      if (m.name == s.message) function = m.function;
    }
    const int per_period = static_cast<int>(s.frames_per_s / 1000.0 + 0.5);
    for (int k = 0; k < per_period; ++k) {
      const auto node = static_cast<uint8_t>(s.scope == tjc::busload::Scope::per_joint ? k + 1 : 0);
      sources.push_back(
          {tjc::protocol::make_can_id(function, node), static_cast<uint8_t>(s.payload_bytes)});
    }
    bits_per_s += s.frames_per_s * s.bits_per_frame;
  }
  std::printf(
      "expected_bits_per_s=%.0f\nexpected_frames_per_s=%.0f\nexpected_percent=%.3f\n"
      "bits_per_frame=%.4f\n",
      bits_per_s, result.report->total_frames_per_s, result.report->total_percent,
      bits_per_s / result.report->total_frames_per_s);
  std::fflush(stdout);

  tjc::hal::SocketCanOpenResult port = tjc::hal::SocketCanPort::open(argv[1]);
  if (!port) {
    std::fprintf(stderr, "busload_pattern: %s\n", port.error.c_str());
    return 2;
  }
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  long sent = 0, late = 0, blocked = 0;
  for (long tick = 0; tick < 1000L * seconds; ++tick) {
    next.tv_nsec += 1'000'000;
    if (next.tv_nsec >= 1'000'000'000) {
      next.tv_nsec -= 1'000'000'000;
      ++next.tv_sec;
    }
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    if (now.tv_sec > next.tv_sec || (now.tv_sec == next.tv_sec && now.tv_nsec > next.tv_nsec)) {
      ++late;  // behind: catch up without sleeping, the average rate stays 1 kHz
    } else {
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    }
    for (const Source& src : sources) {
      tjc::hal::CanFrame f;
      f.id = src.id;
      f.length = src.length;
      f.data[0] = static_cast<uint8_t>(tick);
      const tjc::hal::CanStatus s = port.port->send(f);
      if (s == tjc::hal::CanStatus::ok) {
        ++sent;
      } else if (s == tjc::hal::CanStatus::would_block) {
        ++blocked;
      } else {
        std::fprintf(stderr, "busload_pattern: %s\n", port.port->last_error().c_str());
        return 1;
      }
    }
  }
  std::printf("sent_frames=%ld\nlate_ticks=%ld\nwould_block=%ld\n", sent, late, blocked);
  return 0;
}
