// `can_replay firmware`: the firmware's application (app::Joint + app::CanEndpoint, the code that
// runs on the MCU) re-run on a log's raw tick stream and host commands on a virtual clock, its
// output diffed against the recorded one. The rule for where a replay starts and what is
// bit-exact is in docs/CAN_REPLAY.md ("firmware").
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include "app/joint_config.hpp"
#include "can_replay/log_io.hpp"

namespace tjc::can_log {

struct FirmwareReplayOptions {
  app::JointConfig joint{};                 // the replayed joint's configuration
  uint32_t link_counts_per_rev = 1u << 19;  // link encoder codes per turn (the HAL's)
  int32_t torque_full_scale_code = 32767;   // torque converter's largest magnitude (the HAL's)
  std::optional<uint8_t> node;              // default: the node of the first raw_tick frame
  double tolerance_nm = 0.0;                // 0: bit-exact (float bits compared)
  bool strict = false;                      // stop at the first input error
};

// One replayed tick as compared.
struct ReplayTick {
  uint64_t index = 0;  // the node's raw ticks in the log, 0-based
  uint8_t seq = 0;     // the recorded tick counter mod 256
  uint64_t line = 0;   // the log line of the tick's raw_tick frame
  double time_s = 0;   // the raw_tick's time after the log's first frame
  float recorded_nm = 0;
  float replayed_nm = 0;
  double diff_nm = 0;       // |recorded - replayed| (infinity when only one is NaN)
  int recorded_state = -1;  // app::DriveState from the tick's telemetry_fast, -1 without one
  int replayed_state = 0;
  bool diverged = false;  // beyond the tolerance (or the state differs)
};

struct FirmwareReplaySummary {
  uint64_t lines = 0;
  uint64_t frames = 0;
  uint8_t node = 0;
  bool fd = false;              // the raw stream came in the FD layout
  bool from_reset = false;      // the first raw tick was the joint's first (seq 0, aligned)
  uint64_t raw_ticks = 0;       // complete raw ticks of the node
  uint64_t ticks_replayed = 0;  // ticks the replayed joint ran (warm-up included)
  uint64_t ticks_compared = 0;
  uint64_t ticks_diverged = 0;
  uint64_t ticks_warmup = 0;        // replayed before a start point, not compared
  uint64_t state_mismatches = 0;    // compared ticks whose drive state differs
  uint64_t starts = 0;              // start points (1, plus one after each gap)
  uint64_t gaps = 0;                // ticks missing (seq jumped) or incomplete
  uint64_t command_mismatches = 0;  // ticks whose command count the log's frames cannot match
  uint64_t host_frames = 0;         // host->joint frames fed to the replayed endpoint
  double max_abs_diff_nm = 0;
  double rms_diff_nm = 0;
  std::optional<ReplayTick> first_divergence;
  ErrorCounts errors;    // read and decode errors by kind
  bool stopped = false;  // --strict stopped at an error
  std::string problem;   // why nothing could be compared (empty otherwise)
};

struct FirmwareReplayCallbacks {
  std::function<void(const LogError&)> on_error;                         // read/decode errors
  std::function<void(uint64_t line, std::string_view message)> on_note;  // gaps, starts, mismatches
  std::function<void(const ReplayTick&)> on_tick;                        // every compared tick
  std::function<void(const LogReader&)> on_progress;                     // every 64k lines
};

// Replays the log at `path`. Returns the summary; an unreadable file is `problem`.
FirmwareReplaySummary run_firmware_replay(const std::string& path,
                                          const FirmwareReplayOptions& options,
                                          const FirmwareReplayCallbacks& callbacks = {});

}  // namespace tjc::can_log
