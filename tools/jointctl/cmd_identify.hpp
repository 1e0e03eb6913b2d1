// jointctl identify / commission through the protocol (over SocketCAN, or --sil with --over-bus):
// the joint's raw-tick stream recorded while it sits at rest and then follows a torque multisine
// with its link in the fixture, under a soft identification controller with the model-based fault
// checks off (parameter writes, restored after); `identify --from-log FILE` fits such a record
// read back from a candump log. The report's plots (--report DIR) come from
// tools/plot/plot_identify.py.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>

#include "cmd_commission.hpp"
#include "commission/commission.hpp"
#include "joint_client.hpp"

namespace tjc::jointctl {

// The identify or commission subcommand run on a joint through `c`; std::nullopt when `sub` is
// neither (or they run on the in-process SIL). `sil_config`: --sil-config, the board's sensor
// resolutions and the firmware's defaults for what the joint's parameters do not carry.
std::optional<int> run_commission_on_bus(const CommissionArgs& args, const CLI::App* sub,
                                         client::JointClient& c, uint8_t node,
                                         const std::string& sil_config);

// identify --from-log: the record of an earlier identify run (jointctl --record or candump -L).
int run_identify_from_log(const CommissionArgs& args, uint8_t node, const std::string& sil_config);

// DIR/report.md with its plots (unless args.no_plots), and DIR/model.toml when the identification
// succeeded. The exit status.
int write_identification(const CommissionArgs& args, const commission::CommissionResult& c);

// With the run's result ok and plots wanted: the PNGs, and report.md again with links to them.
int add_plots(const CommissionArgs& args, const commission::CommissionResult& c);

// The report's PNGs in DIR (bode.png, time_fit.png, residuals.png) from the locked fit: empty, or
// what went wrong.
std::string write_plots(const std::string& dir, const commission::CommissionResult& c);

}  // namespace tjc::jointctl
