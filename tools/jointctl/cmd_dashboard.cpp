#include "cmd_dashboard.hpp"

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>

#include "dashboard_server.hpp"
#include "sil_transport.hpp"
#include "tool_common/exit_codes.hpp"

namespace tjc::jointctl {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

// The page's files: --assets, else the install tree next to the program (bin/../share), else the
// build tree's copy.
std::string find_assets(const std::string& given) {
  namespace fs = std::filesystem;
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share/tjc/dashboard";
    if (fs::exists(installed / "index.html")) return installed.string();
  }
  return TJC_DASHBOARD_BUILD_ASSETS;
}

}  // namespace

CLI::App* add_dashboard_command(CLI::App& app, DashboardArgs& args) {
  auto* cmd = app.add_subcommand(
      "dashboard", "serve a live web page that shows and drives the joints (until Ctrl-C)");
  cmd->add_option("--port", args.port, "TCP port (0: any free one, printed)")
      ->check(CLI::Range(0, 65535));
  cmd->add_option("--bind", args.bind, "address to listen on (not loopback: needs --remote)");
  cmd->add_flag("--remote", args.remote,
                "allow a non-loopback --bind; every request then needs the printed access token");
  cmd->add_option("--assets", args.assets, "directory of the page's files (default: installed)");
  return cmd;
}

int run_dashboard(client::JointClient& c, client::RecordingBus& recorder, client::HostBus& bus,
                  const std::string& label, const DashboardArgs& args) {
  dashboard::DashboardOptions o;
  o.host = args.bind;
  o.port = args.port;
  o.allow_remote = args.remote;
  o.assets_dir = find_assets(args.assets);
  for (const char* name : {"index.html", "uPlot.iife.min.js"}) {
    if (!std::filesystem::exists(o.assets_dir + "/" + name)) {
      std::fprintf(stderr, "jointctl dashboard: no %s in %s (--assets)\n", name,
                   o.assets_dir.c_str());
      return tools::kInput;
    }
  }
  const auto found = c.discover(std::max<uint64_t>(c.options().timeout_us, 50'000));
  if (!found) {
    std::fprintf(stderr, "jointctl: %s\n", found.error().message.c_str());
    return tools::kNoAnswer;
  }
  for (const client::NodeInfo& n : *found) o.nodes.push_back(n.node);
  if (o.nodes.empty()) {
    std::fprintf(stderr, "jointctl dashboard: no joint answered the discovery request\n");
    return tools::kNoAnswer;
  }
  o.label = label + " (" + std::to_string(o.nodes.size()) + " joint" +
            (o.nodes.size() == 1 ? "" : "s") + ")";

  client::FrameLog log;
  dashboard::DashboardHooks hooks;
  hooks.start_recording = [&](const std::string& path) -> std::string {
    if (!log.open(path, label)) return log.error();
    recorder.attach(&log);
    return {};
  };
  hooks.stop_recording = [&]() -> std::string {
    recorder.detach(&log);
    return log.close() ? std::string() : log.error();
  };
  hooks.recorded_frames = [&] { return log.frames(); };
  if (auto* sil = dynamic_cast<client::SilTransport*>(&bus)) {
    hooks.set_bus_lost = [sil](bool lost) {
      sil->world().bus().set_loss_probability(lost ? 1 : 0);
    };
  }

  dashboard::Dashboard d(c, o, hooks);
  if (!d.start()) {
    std::fprintf(stderr, "jointctl dashboard: %s\n", d.error().c_str());
    return tools::kTransport;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::string host = o.host.find(':') != std::string::npos ? "[" + o.host + "]" : o.host;
  std::printf("jointctl dashboard: %s at http://%s:%d/%s (Ctrl-C stops)\n", o.label.c_str(),
              host.c_str(), d.port(), d.token().empty() ? "" : ("?token=" + d.token()).c_str());
  std::fflush(stdout);
  d.run(g_stop);
  recorder.detach(&log);
  if (!log.close()) {
    std::fprintf(stderr, "jointctl dashboard: recording: %s\n", log.error().c_str());
    return tools::kOutput;
  }
  return tools::kOk;
}

}  // namespace tjc::jointctl
