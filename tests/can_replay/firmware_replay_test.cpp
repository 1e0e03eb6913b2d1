// can_replay firmware: a session recorded on the host side (JointClient over the SIL bus, every
// frame written with the candump writer) replays bit-exactly through the firmware's application;
// a changed gain moves the output and is reported; broken logs are counted, never a crash.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "can_replay/firmware_replay.hpp"
#include "can_replay/log_io.hpp"
#include "joint_client.hpp"
#include "sil_config.hpp"
#include "sil_transport.hpp"
#include "sim_hal/sensor_models.hpp"

namespace tjc::can_log {
namespace {

constexpr uint64_t kEpochUs = 1'700'000'000'000'000ull;

// The host's side of the bus, recording what it sends (what it receives comes via on_frame).
class RecordingBus : public client::HostBus {
 public:
  RecordingBus(client::HostBus& inner, LogWriter& writer) : inner_(inner), writer_(writer) {}
  bool send(const hal::CanFrame& frame) override {
    if (!inner_.send(frame)) return false;
    record(frame);
    return true;
  }
  bool receive(hal::CanFrame& frame) override { return inner_.receive(frame); }
  uint64_t now_us() override { return inner_.now_us(); }
  void wait_until(uint64_t deadline_us) override { inner_.wait_until(deadline_us); }
  bool fd() const override { return inner_.fd(); }
  std::string last_error() const override { return inner_.last_error(); }

  // Stamped with the host's clock when it records (the log stays monotonic).
  void record(const hal::CanFrame& frame) {
    LogFrame f = from_can_frame(frame, "can0");
    f.timestamp_ns = (kEpochUs + inner_.now_us()) * 1000u;
    writer_.write(f);
  }

 private:
  client::HostBus& inner_;
  LogWriter& writer_;
};

// Per process: ctest runs the tests of this file as parallel processes (and other builds may run
// them at the same time), each recording its own logs.
std::string temp_path(const std::string& name) {
  return ::testing::TempDir() + "/firmware_replay_" + std::to_string(::getpid()) + "_" + name;
}

// A session: raw stream on, torque mode, enable, a torque step, a parameter read, heartbeats,
// position mode with a move, disable, idle. Returns the log's path.
std::string record_session(const std::string& name, bool fd) {
  const std::string path = temp_path(name);
  OutputBuffer out;
  EXPECT_TRUE(out.open_file(path)) << out.error();
  LogWriter writer(out);
  const sil::SilConfig config = sil::default_config();
  const std::array<uint8_t, 1> nodes{1};
  sil::SilBusOptions options;
  options.fd = fd;
  client::SilTransport sil(config, nodes, options);
  RecordingBus bus(sil, writer);
  client::JointClient c(bus);
  c.on_frame = [&](const hal::CanFrame& f) { bus.record(f); };

  EXPECT_TRUE(c.set_param(1, static_cast<uint16_t>(protocol::ParamId::raw_stream), 1).ok());
  EXPECT_TRUE(c.select_mode(1, protocol::Mode::torque).ok());
  EXPECT_TRUE(c.enable(1).ok());
  for (int i = 0; i < 400; ++i) {
    EXPECT_TRUE(c.torque(1, i < 50 ? 0.0f : 2.0f).ok());
    if (i % 50 == 0) {
      EXPECT_TRUE(c.host_heartbeat(1).ok());
    }
    c.listen(1000);
  }
  EXPECT_TRUE(c.get_param(1, static_cast<uint16_t>(protocol::ParamId::pi_kp)).ok());
  EXPECT_TRUE(c.select_mode(1, protocol::Mode::position).ok());
  for (int i = 0; i < 500; ++i) {
    const float angle = 0.2f * static_cast<float>(std::min(i, 250)) / 250.0f;
    EXPECT_TRUE(c.position(1, angle).ok());
    c.listen(1000);
  }
  EXPECT_TRUE(c.disable(1).ok());
  c.listen(30'000);
  EXPECT_TRUE(out.flush()) << out.error();
  return path;
}

FirmwareReplayOptions default_options(const sil::SilConfig& config = sil::default_config()) {
  FirmwareReplayOptions o;
  o.joint = sil::joint_config_for(config, control::Compensation::dob);
  o.link_counts_per_rev = sim::LinkEncoderModel(config.link_encoder).code_count();
  o.torque_full_scale_code = sim::TorqueSensorModel(config.torque_sensor, 0).max_code();
  return o;
}

struct Replay {
  FirmwareReplaySummary sum;
  std::vector<ReplayTick> ticks;
  std::vector<std::string> notes;
  uint64_t errors_reported = 0;
};

Replay replay(const std::string& path, const FirmwareReplayOptions& o) {
  Replay r;
  FirmwareReplayCallbacks cb;
  cb.on_tick = [&](const ReplayTick& t) { r.ticks.push_back(t); };
  cb.on_note = [&](uint64_t, std::string_view text) { r.notes.emplace_back(text); };
  cb.on_error = [&](const LogError&) { ++r.errors_reported; };
  r.sum = run_firmware_replay(path, o, cb);
  return r;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The logs are recorded once per test program (each is a ~1 s session).
const std::string& classic_log() {
  static const std::string p = record_session("classic.log", false);
  return p;
}
const std::string& fd_log() {
  static const std::string p = record_session("fd.log", true);
  return p;
}

void expect_bit_exact(const Replay& r, bool fd) {
  const FirmwareReplaySummary& s = r.sum;
  EXPECT_TRUE(s.problem.empty()) << s.problem;
  EXPECT_EQ(s.node, 1);
  EXPECT_EQ(s.fd, fd);
  EXPECT_TRUE(s.from_reset);
  EXPECT_GT(s.ticks_compared, 900u);
  EXPECT_EQ(s.ticks_compared, s.raw_ticks);
  EXPECT_EQ(s.ticks_diverged, 0u);
  EXPECT_EQ(s.state_mismatches, 0u);
  EXPECT_EQ(s.command_mismatches, 0u);
  EXPECT_EQ(s.gaps, 0u);
  EXPECT_EQ(s.errors.total(), 0u);
  EXPECT_EQ(s.max_abs_diff_nm, 0.0);
  EXPECT_FALSE(s.first_divergence.has_value());
  // The session is not trivial: the output moved, the joint was enabled, commands were fed.
  float max_nm = 0.0f;
  bool enabled = false;
  for (const ReplayTick& t : r.ticks) {
    max_nm = std::max(max_nm, std::fabs(t.recorded_nm));
    enabled = enabled || t.recorded_state == static_cast<int>(app::DriveState::enabled);
  }
  EXPECT_GT(max_nm, 0.005f);
  EXPECT_TRUE(enabled);
  EXPECT_GT(s.host_frames, 900u);
}

TEST(FirmwareReplay, ClassicLogReplaysBitExactly) {
  expect_bit_exact(replay(classic_log(), default_options()), false);
}

TEST(FirmwareReplay, FdLogReplaysBitExactly) {
  expect_bit_exact(replay(fd_log(), default_options()), true);
}

TEST(FirmwareReplay, ChangedGainReportsTheFirstDivergence) {
  for (const std::string* log : {&classic_log(), &fd_log()}) {
    FirmwareReplayOptions o = default_options();
    o.joint.control.pi.kp *= 1.5;
    const Replay r = replay(*log, o);
    EXPECT_TRUE(r.sum.problem.empty()) << r.sum.problem;
    ASSERT_TRUE(r.sum.first_divergence.has_value());
    const ReplayTick& d = *r.sum.first_divergence;
    EXPECT_GT(d.diff_nm, 0.0);
    EXPECT_EQ(d.diff_nm,
              std::fabs(static_cast<double>(d.recorded_nm) - static_cast<double>(d.replayed_nm)));
    EXPECT_EQ(d.recorded_state, static_cast<int>(app::DriveState::enabled));
    EXPECT_GT(r.sum.ticks_diverged, 100u);
    EXPECT_GE(r.sum.max_abs_diff_nm, d.diff_nm);
    EXPECT_GT(r.sum.rms_diff_nm, 0.0);
    // Every tick before the first divergence matched bit for bit.
    for (const ReplayTick& t : r.ticks) {
      if (t.index >= d.index) break;
      EXPECT_EQ(t.recorded_nm, t.replayed_nm) << "tick " << t.index;
    }
    // A tolerance above the largest difference accepts it (the states still agree).
    o.tolerance_nm = r.sum.max_abs_diff_nm * 2.0;
    const Replay loose = replay(*log, o);
    EXPECT_EQ(loose.sum.ticks_diverged, loose.sum.state_mismatches);
  }
}

TEST(FirmwareReplay, BrokenLogIsCountedAndResynchronised) {
  const std::string text = read_file(classic_log());
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_GT(lines.size(), 4000u);
  // Drop one raw_tick_output (function 12 -> id 0x301 for node 1) in the enabled phase, add
  // garbage, and cut the last line in half.
  std::size_t dropped = 0;
  std::string broken;
  std::size_t outputs = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find(" 301#") != std::string::npos && ++outputs == 300) {
      dropped = i;
      continue;
    }
    if (i == 1000) broken += "(1700000000.5) can0 181#ZZ\n";
    if (i == 2000) broken += std::string("\x01\x02\xff binary garbage\n");
    if (i == 3000) broken += "not a candump line at all\n";
    if (i + 1 == lines.size()) {
      broken += lines[i].substr(0, lines[i].size() / 2);  // no newline: truncated
    } else {
      broken += lines[i] + "\n";
    }
  }
  ASSERT_NE(dropped, 0u);
  const std::string path = temp_path("broken.log");
  write_file(path, broken);
  const Replay r = replay(path, default_options());
  EXPECT_TRUE(r.sum.problem.empty()) << r.sum.problem;
  EXPECT_GE(r.sum.errors.total(), 4u);
  EXPECT_EQ(r.errors_reported, r.sum.errors.total());
  EXPECT_GE(r.sum.gaps, 1u);
  EXPECT_EQ(r.sum.starts, 2u);  // from reset, and again once disabled after the gap
  EXPECT_GT(r.sum.ticks_warmup, 0u);
  EXPECT_EQ(r.sum.ticks_diverged, 0u);  // what is compared still matches
  EXPECT_GT(r.sum.ticks_compared, 300u);

  // Strict stops at the first error.
  FirmwareReplayOptions strict = default_options();
  strict.strict = true;
  EXPECT_TRUE(replay(path, strict).sum.stopped);

  // Garbage only, an empty file, a missing file: a problem, no crash.
  write_file(path, std::string("\x00\x01\x02 garbage\n(12) x\n", 18));
  EXPECT_FALSE(replay(path, default_options()).sum.problem.empty());
  write_file(path, "");
  EXPECT_FALSE(replay(path, default_options()).sum.problem.empty());
  EXPECT_FALSE(replay(temp_path("does_not_exist.log"), default_options()).sum.problem.empty());
}

int run(const std::string& args) {
  const std::string cmd =
      std::string(TJC_CAN_REPLAY_EXE) + " " + args + " > " + temp_path("cli.out") + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(FirmwareReplay, CommandLineExitStatus) {
  EXPECT_EQ(run("firmware " + classic_log()), 0) << read_file(temp_path("cli.out"));
  EXPECT_NE(read_file(temp_path("cli.out")).find("result: bit-exact"), std::string::npos);
  EXPECT_EQ(run("firmware " + fd_log() + " --report " + temp_path("report.csv")), 0);
  const std::string report = read_file(temp_path("report.csv"));
  EXPECT_EQ(report.rfind("tick,seq,line,time_s,recorded_nm,replayed_nm,diff_nm", 0), 0u);
  EXPECT_GT(std::count(report.begin(), report.end(), '\n'), 900);

  const std::string config = temp_path("stiff.toml");
  write_file(config, "[gains.dob]\ntorque_kp = 0.02\n");
  EXPECT_EQ(run("firmware " + classic_log() + " --config " + config), 1);
  const std::string out = read_file(temp_path("cli.out"));
  EXPECT_NE(out.find("first divergence: raw tick"), std::string::npos) << out;
  EXPECT_EQ(run("firmware " + classic_log() + " --config " + config + " --tolerance 1000"), 0);
  EXPECT_EQ(run("firmware " + classic_log() + " --controller friction"), 1);

  // The tools' exit codes (docs/JOINTCTL.md): 8 an input that cannot be used, 2 usage.
  EXPECT_EQ(run("firmware " + temp_path("does_not_exist.log")), 8);
  EXPECT_EQ(run("firmware " + classic_log() + " --controller pid"), 2);
  write_file(config, "[gains.dob]\ntorque_kp = \"high\"\n");
  EXPECT_EQ(run("firmware " + classic_log() + " --config " + config), 8);
  EXPECT_EQ(run("firmware " + classic_log() + " --node 7"), 8);  // no raw ticks for node 7
}

}  // namespace
}  // namespace tjc::can_log
