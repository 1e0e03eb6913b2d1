// The live dashboard (docs/DASHBOARD.md): a web page served on 127.0.0.1 that shows the joints'
// telemetry as it happens (server-sent events at the telemetry's full rate) and drives them
// (state, mode, setpoints, parameters).
//
// One thread owns the bus: run() is called by the thread that made the JointClient and never
// returns it to anyone else. The HTTP server's threads only queue commands (a function run on the
// owner thread between two bus polls) and wait for their answer; telemetry goes the other way as
// text queued for each open page. While a page is open the owner re-sends the setpoint of every
// joint the dashboard enabled, with host heartbeats, so the joint's command timeout covers the
// dashboard; when the last page closes it disables those joints.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "joint_client.hpp"

namespace tjc::dashboard {

struct DashboardOptions {
  std::string host = "127.0.0.1";
  int port = 8080;
  // Required to listen on anything but a loopback address; then every request must carry
  // `token` (query parameter or X-Tjc-Token header).
  bool allow_remote = false;
  std::string token;       // empty: none needed (loopback only)
  std::string assets_dir;  // index.html, dashboard.js, dashboard.css, uPlot's .js and .css
  std::string label;       // where the joints are: "sil (2 joints)", "can0"
  std::vector<uint8_t> nodes;
  double status_period_s = 0.1;
  double batch_period_s = 0.033;  // telemetry to the pages about 30 times a second
};

// What the dashboard can ask of its host program beyond the JointClient (jointctl provides them).
struct DashboardHooks {
  // Start recording every frame to a candump log at `path`; "" on success, else why not.
  std::function<std::string(const std::string& path)> start_recording;
  // Stop; "" on success (the log is complete on disk), else the write error.
  std::function<std::string()> stop_recording;
  // Frames recorded so far (0 when not recording).
  std::function<uint64_t()> recorded_frames;
  // The simulated bus only: cut (true) or restore the bus, to show what a lost bus looks like.
  std::function<void(bool lost)> set_bus_lost;
};

class Dashboard {
 public:
  Dashboard(client::JointClient& client, DashboardOptions options, DashboardHooks hooks = {});
  ~Dashboard();
  Dashboard(const Dashboard&) = delete;
  Dashboard& operator=(const Dashboard&) = delete;

  // Binds the port; false with error() if it cannot (address in use, not allowed).
  bool start();
  // Serves on the calling thread (the bus owner) until `stop` is set (a signal handler may set
  // it); disables what it drove before returning.
  void run(const std::atomic<bool>& stop);
  const std::string& error() const { return error_; }
  // The access token requests need ("" on loopback without --remote).
  const std::string& token() const;
  int port() const { return bound_port_; }

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
  std::string error_;
  int bound_port_ = 0;
};

// A random access token (128 bits, hex) for --remote.
std::string make_token();

}  // namespace tjc::dashboard
