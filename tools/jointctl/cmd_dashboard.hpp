// `jointctl dashboard`: the live dashboard in the browser (tools/dashboard, docs/DASHBOARD.md).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "joint_client.hpp"
#include "recording_bus.hpp"

namespace tjc::jointctl {

struct DashboardArgs {
  std::string bind = "127.0.0.1";
  int port = 8080;
  bool remote = false;
  std::string assets;
};

CLI::App* add_dashboard_command(CLI::App& app, DashboardArgs& args);

// Serves until SIGINT or SIGTERM. `bus` is the transport under `recorder` (the simulated one can
// be cut from the page); `label` says where the joints are ("sil", "can0").
int run_dashboard(client::JointClient& c, client::RecordingBus& recorder, client::HostBus& bus,
                  const std::string& label, const DashboardArgs& args);

}  // namespace tjc::jointctl
