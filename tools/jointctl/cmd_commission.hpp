// jointctl identify / tune / commission: the commissioning flow (tools/commission). identify and
// commission run on the in-process SIL joint (--sil, its plant from --sil-config) experiment by
// experiment, or through the protocol (over CAN, or --sil with --over-bus: cmd_identify.hpp);
// identify --from-log fits a recorded log. tune needs no joint: it designs from a model TOML.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace tjc::jointctl {

struct CommissionArgs {
  CLI::App* identify = nullptr;
  CLI::App* tune = nullptr;
  CLI::App* commission = nullptr;
  std::string report_dir;
  std::string model_path;
  std::string tuned_out;
  double bandwidth_hz = 0;
  bool dry_run = false;
  std::string from_log;         // identify --from-log: a recorded candump log, no joint
  bool no_plots = false;        // report.md without its PNGs (no plotter, e.g. in the VM)
  bool over_bus = false;        // with --sil: through the protocol, as over CAN (cmd_identify.hpp)
  bool coarse = false;          // tune on the small grid (a slow host: the VM)
  bool store = false;           // commission over the bus: store the written parameters
  std::string link = "locked";  // identify over the bus: which experiment (free: its own run)
  std::string free_path;        // a free run's free.toml for the locked run (n from the encoders)
};

void add_commission_commands(CLI::App& app, CommissionArgs& args);

// Runs the one of them that was given (std::nullopt: none was). `sil`: --sil N (0 without);
// `sil_config`: its --sil-config (empty: the defaults): the firmware's side.
// `plant`: --plant (empty: the simulated joint is --sil-config's).
std::optional<int> run_commission_commands(const CommissionArgs& args, int sil,
                                           const std::string& sil_config, const std::string& plant,
                                           int node);

}  // namespace tjc::jointctl
