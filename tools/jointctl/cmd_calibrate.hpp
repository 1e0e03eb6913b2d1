// `jointctl calibrate`: the torque sensor's offset and the link zero with the joint at rest and
// the drive off, then the directions of the motor encoder, the link encoder and the torque sensor
// against a small bounded motor-torque pulse; writes and stores what it measured. The same over
// SocketCAN and --sil (docs/JOINTCTL.md).
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>

#include "joint_client.hpp"

namespace tjc::jointctl {

struct CalibrateOptions {
  double rest_s = 1.0;          // the window at rest
  double pulse_nm = 0.02;       // motor-side torque of the pulse (the drive's units)
  double pulse_s = 0.1;         // its length
  double max_noise_nm = 0.2;    // torque reading's standard deviation at rest
  double max_drift_nm = 0.05;   // change of its mean across the rest window
  bool keep_link_zero = false;  // the link is not at its zero: leave link_zero_offset_rad
  bool link_locked = false;     // the link in its fixture: link direction not checked, zero kept
  bool dry_run = false;         // measure and report; write and store nothing
  bool no_store = false;        // write, but do not store (a joint without storage: the SIL)
};

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& options);

// Returns the exit status (tool_common/exit_codes.hpp): 0 calibrated, 1 a measurement that cannot
// be used or sensors that disagree (nothing written), 4 the drive is enabled, 5 the joint faulted.
// The joint is left disabled, with the parameters the pulse needed changed back.
int run_calibrate(client::JointClient& client, uint8_t node, const CalibrateOptions& options);

}  // namespace tjc::jointctl
