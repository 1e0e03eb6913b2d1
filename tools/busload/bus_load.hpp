// Bus-load calculator for a configuration of joints, message rates and (classic or FD) bit rates,
// worst-case bit stuffing. Frame lengths come from the protocol's kMessages table and frame times
// from hal/can_frame_time.hpp only (docs/PROTOCOL.md, "Bus load: the calculation").
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace tjc::busload {

// How a stream's frames scale with the joints on the bus.
enum class Scope {
  per_joint,  // one frame per joint per period (telemetry_fast)
  per_group,  // one frame per group_size joints, rounded up (the grouped torque frame)
  per_bus,    // one frame per period for the whole bus (host_heartbeat)
};

struct Stream {
  std::string message;  // a name from protocol::kMessages
  double rate_hz = 0.0;
  Scope scope = Scope::per_joint;
  int group_size = 1;  // per_group only: joints per frame
};

struct BusConfig {
  int joints = 1;
  bool fd = false;
  double arbitration_bitrate = 1e6;  // bit/s; the classic bit rate when !fd
  double data_bitrate = 5e6;         // bit/s; FD data phase, ignored when !fd
  std::vector<Stream> streams;
};

// The protocol's periodic traffic in torque mode at its nominal rates (kMessages rate_hz):
// torque_group (per group of 4 joints classic, 8 FD), host_heartbeat (per bus), telemetry_fast,
// telemetry_slow and heartbeat (per joint). only_fast: just the 1 kHz command + telemetry pair.
std::vector<Stream> default_streams(bool fd, bool only_fast = false);

// default_streams(fd) with the protocol's target bit rates (1 Mbit/s; FD 1/5 Mbit/s).
BusConfig default_config(int joints, bool fd);

// Sets the rate of config's stream for message, or adds one (per joint; per bus for a
// broadcast-only message). Returns the error, if any: an unknown message or a non-positive rate.
std::optional<std::string> set_rate(BusConfig& config, const std::string& message, double rate_hz);

struct StreamLoad {
  std::string message;
  Scope scope = Scope::per_joint;
  int joints_per_frame = 1;  // per_group: group_size; per_bus: all joints
  double rate_hz = 0.0;
  double frames_per_s = 0.0;
  unsigned payload_bytes = 0;     // the classic or FD length of the message
  unsigned arbitration_bits = 0;  // classic: the whole frame; FD: the nominal-rate part
  unsigned data_bits = 0;         // FD: the data-rate part; classic: 0
  unsigned bits_per_frame = 0;    // arbitration_bits + data_bits, worst-case stuffing
  double us_per_frame = 0.0;
  double us_per_s = 0.0;
  double percent = 0.0;  // of the bus's time
};

// One of the protocol's two targets (kBusLoadTargets), evaluated when the configuration is the
// target's: classic at 1 Mbit/s (per joint, command share + telemetry at 1 kHz), or CAN FD 1/5
// Mbit/s with 6 joints (command + telemetry at 1 kHz, whole bus).
struct TargetCheck {
  std::string description;
  double percent = 0.0;
  double limit_percent = 0.0;
  bool met = false;
};

struct Report {
  std::vector<StreamLoad> streams;
  double total_frames_per_s = 0.0;
  double total_us_per_s = 0.0;
  double total_percent = 0.0;
  std::vector<TargetCheck> targets;  // only those that apply
};

// Errors as values: report set, or error says what is wrong.
struct ComputeResult {
  std::optional<Report> report;
  std::string error;
  explicit operator bool() const { return report.has_value(); }
};

ComputeResult compute(const BusConfig& config);

const char* scope_name(Scope scope);

}  // namespace tjc::busload
