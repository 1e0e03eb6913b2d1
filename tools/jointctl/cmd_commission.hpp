// jointctl identify / tune / commission: the commissioning flow (tools/commission). identify and
// commission run on the in-process SIL joint (--sil, its plant from --sil-config); over CAN they
// refuse for now (the flow needs the parameter writes of issue 18 item 1). tune needs no joint:
// it designs from a model TOML.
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
};

void add_commission_commands(CLI::App& app, CommissionArgs& args);

// Runs the one of them that was given (std::nullopt: none was). `sil`: --sil N (0 without);
// `sil_config`: its --sil-config (empty: the defaults): the firmware's side.
// `plant`: --plant (empty: the simulated joint is --sil-config's).
std::optional<int> run_commission_commands(const CommissionArgs& args, int sil,
                                           const std::string& sil_config, const std::string& plant,
                                           int node);

}  // namespace tjc::jointctl
