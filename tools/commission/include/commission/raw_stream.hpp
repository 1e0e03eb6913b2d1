// The raw-tick stream as it arrives on the bus (live, or read back from a candump log), turned into
// the RawTick records the identification fits take: one node's raw_tick frames (on classic CAN
// with raw_tick_torque and raw_tick_output, paired by seq), each with the drive state of the
// tick's own telemetry_fast. Lost ticks (a seq jump) are filled by linear interpolation and
// counted: the frequency-domain fit needs the uniform tick grid, and a caller refuses a record
// with more than a few.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "commission/experiment.hpp"
#include "commission/identify.hpp"

namespace tjc::commission {

class RawTickAssembler {
 public:
  RawTickAssembler(uint8_t node, double period_s) : node_(node), period_s_(period_s) {}

  // Any received frame (11-bit data frames of other nodes and messages are skipped). A frame of
  // the raw stream that does not decode is counted in rejected().
  void on_frame(uint32_t id, std::span<const uint8_t> data);
  // Completes the last tick (its parts have all arrived once the next tick starts).
  void flush();

  // Complete ticks so far, t_s from 0 at the first, gaps filled.
  const std::vector<RawTick>& ticks() const { return ticks_; }
  // Ticks since the last clear() (flushed or not): what the host paces its setpoints by.
  uint64_t seen() const { return ticks_.size() + (have_pending_ ? 1 : 0); }
  // The drive state of the latest tick (-1: none yet).
  int last_state() const { return last_state_; }
  size_t filled() const { return filled_; }      // lost or incomplete ticks, interpolated
  size_t rejected() const { return rejected_; }  // raw-stream frames that did not decode
  void clear();                                  // a new record (the counters too)

 private:
  void complete_pending();

  uint8_t node_;
  double period_s_;
  std::vector<RawTick> ticks_;
  RawTick pending_{};
  uint8_t pending_seq_ = 0;
  bool have_pending_ = false, pending_fd_ = false, have_torque_ = false, have_output_ = false;
  bool pending_state_known_ = false;
  uint8_t last_seq_ = 0;
  int last_state_ = -1;
  size_t filled_ = 0, rejected_ = 0;
};

// A record of the identification flow (rest, drive off; then one or more locked multisines, the
// drive on) cut into its parts: the longest run of disabled ticks before the first enabled one,
// and the last run of enabled ticks (the amplitude the flow settled on).
struct RecordParts {
  std::vector<RawTick> rest, locked;
  std::string problem;  // empty when both were found
};
RecordParts split_record(const std::vector<RawTick>& ticks, size_t min_rest_ticks,
                         size_t min_locked_ticks);

// The excitations `jointctl identify` uses on a locked link (the fit needs its lines only) and on
// a free one.
Multisine locked_excitation(double peak_nm);
Multisine free_excitation(double peak_nm);

// Rest and locked records to an identification; `free`: an earlier free-link run's fit (null:
// the gear ratio from the motor equation with the sensor gain taken as 1).
Identification identify_locked(const std::vector<RawTick>& rest, const std::vector<RawTick>& locked,
                               const SensorScales& scales, const FreeFit* free = nullptr);

}  // namespace tjc::commission
