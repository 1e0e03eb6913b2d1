// A synthetic but protocol-valid bus log: what a host and a few joints send at their nominal
// rates (grouped torque setpoints and fast telemetry at 1 kHz, slow telemetry at 100 Hz,
// heartbeats), every payload encoded by the generated codec. For tests and the benchmark.
#pragma once

#include <cstdint>
#include <string_view>

#include "can_replay/log_io.hpp"

namespace tjc::can_log {

struct SynthOptions {
  uint64_t frames = 1'000'000;
  uint8_t joints = 4;  // nodes 1..joints (1..8)
  bool fd = false;     // FD layouts with BRS, plus the 20-byte raw_tick stream
  uint64_t start_ns = 1'700'000'000'000'000'000ull;
  std::string_view iface = "can0";
};

// Writes exactly options.frames frames; returns the number written.
uint64_t synthesize_log(const SynthOptions& options, LogWriter& writer);

}  // namespace tjc::can_log
