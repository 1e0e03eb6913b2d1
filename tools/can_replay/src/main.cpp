// can_replay: candump logs decoded through the protocol spec, and replayed onto a CAN bus.
//   can_replay decode LOG [-o OUT.csv|OUT.json|OUT.jsonl] [--wide] [--node N] [--message NAME]
//   [--from T]
//                         [--to T] [--strict] [--progress]
//   can_replay play LOG --can IFACE [--speed X] [--loop | --loops N] [--remap-node A:B]...
//                       [--only-sent] [--node N] [--message NAME]... | --sil -o OUT.log
//   can_replay synth -o LOG [--frames N] [--joints J] [--fd]      (test and benchmark logs)
//   can_replay firmware LOG [--config FILE] [--controller dob|friction|none] [--tolerance NM]
//                           [--node N] [--report OUT.csv] [--plot OUT.png]
// Exit status (the tools' convention, tool_common/exit_codes.hpp): 0 clean, 1 the log had errors
// (or --strict stopped at one; firmware: diverged beyond the tolerance), 2 usage, 6 SocketCAN,
// 8 an input file cannot be read or used, 9 an output file cannot be written, 10 the plotter
// failed.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

#include "can_replay/candump_format.hpp"
#include "can_replay/firmware_replay.hpp"
#include "can_replay/log_io.hpp"
#include "can_replay/log_player.hpp"
#include "can_replay/signal_decode.hpp"
#include "can_replay/synth_log.hpp"
#include "sil_bus.hpp"
#include "sil_config.hpp"
#include "sim_hal/sensor_models.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"
#include "tool_common/shipped_files.hpp"
#include "tool_common/spawn.hpp"
#if defined(TJC_CAN_REPLAY_HAVE_SOCKETCAN)
#include "hal/socketcan_port.hpp"
#endif

namespace {

using namespace tjc::can_log;
namespace tools = tjc::tools;

// A log to read: a regular file, a FIFO or standard input; not a directory or a device.
bool check_log(const char* command, const std::string& log) {
  const std::string e = tools::check_stream_input(log);
  if (e.empty()) return true;
  std::fprintf(stderr, "can_replay %s: %s\n", command, e.c_str());
  return false;
}

// An output that would replace an input is refused before anything is truncated.
bool check_output(const char* command, const std::string& out,
                  const std::vector<std::string>& inputs) {
  const std::string e = tools::check_not_an_input(out, inputs);
  if (e.empty()) return true;
  std::fprintf(stderr, "can_replay %s: %s\n", command, e.c_str());
  return false;
}

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}

// Prints the first `limit` errors as "LOG:LINE[:COL]: kind: message".
class ErrorPrinter {
 public:
  ErrorPrinter(std::string log, uint64_t limit) : log_(std::move(log)), limit_(limit) {}
  void operator()(const LogError& e) {
    ++seen_;
    if (seen_ > limit_) return;
    if (e.column != 0) {
      std::fprintf(stderr, "%s:%llu:%zu: %.*s: %.*s\n", log_.c_str(),
                   static_cast<unsigned long long>(e.line), e.column,
                   static_cast<int>(to_string(e.kind).size()), to_string(e.kind).data(),
                   static_cast<int>(e.message.size()), e.message.data());
    } else {
      std::fprintf(stderr, "%s:%llu: %.*s: %.*s\n", log_.c_str(),
                   static_cast<unsigned long long>(e.line),
                   static_cast<int>(to_string(e.kind).size()), to_string(e.kind).data(),
                   static_cast<int>(e.message.size()), e.message.data());
    }
  }
  void finish() const {
    if (seen_ > limit_) {
      std::fprintf(stderr, "%s: %llu more errors not shown (--show-errors)\n", log_.c_str(),
                   static_cast<unsigned long long>(seen_ - limit_));
    }
  }

 private:
  std::string log_;
  uint64_t limit_;
  uint64_t seen_ = 0;
};

void print_error_counts(const ErrorCounts& c) {
  std::fprintf(stderr, "errors: %llu", static_cast<unsigned long long>(c.total()));
  bool first = true;
  for (std::size_t k = 0; k < kErrorKindCount; ++k) {
    if (c.by_kind[k] == 0) continue;
    const std::string_view name = to_string(static_cast<ErrorKind>(k));
    std::fprintf(stderr, "%s%.*s %llu", first ? " (" : ", ", static_cast<int>(name.size()),
                 name.data(), static_cast<unsigned long long>(c.by_kind[k]));
    first = false;
  }
  std::fprintf(stderr, "%s\n", first ? "" : ")");
}

// ---- decode ----

struct DecodeArgs {
  std::string log;
  std::string out = "-";
  std::string format;  // csv, json, jsonl; default from the extension
  std::optional<int> node;
  std::string message;
  std::optional<double> from_s;
  std::optional<double> to_s;
  bool wide = false;
  bool strict = false;
  bool progress = false;
  bool quiet = false;
  uint64_t show_errors = 20;
  unsigned threads = 1;
};

int run_decode_command(const DecodeArgs& a) {
  DecodeOptions opt;
  opt.strict = a.strict;
  opt.threads = a.threads;
  opt.from_s = a.from_s;
  opt.to_s = a.to_s;
  if (a.node) opt.node = static_cast<uint8_t>(*a.node);
  if (!a.message.empty()) {
    opt.message = find_message_by_name(a.message);
    if (opt.message == nullptr) {
      std::fprintf(stderr,
                   "can_replay decode: no message '%s'; the protocol has:", a.message.c_str());
      for (const auto& m : tjc::protocol::kMessages) {
        std::fprintf(stderr, " %.*s", static_cast<int>(m.name.size()), m.name.data());
      }
      std::fprintf(stderr, "\n");
      return tools::kUsage;
    }
  }
  std::string format = a.format;
  if (format.empty()) {
    auto ends = [&](std::string_view s) {
      return a.out.size() >= s.size() && a.out.compare(a.out.size() - s.size(), s.size(), s) == 0;
    };
    format = ends(".jsonl") ? "jsonl" : ends(".json") ? "json" : "csv";
  }
  if (a.wide && format != "csv") {
    std::fprintf(stderr, "can_replay decode: --wide is a CSV layout, not %s\n", format.c_str());
    return tools::kUsage;
  }

  if (!check_log("decode", a.log)) return tools::kInput;
  if (!check_output("decode", a.out, {a.log})) return tools::kOutput;
  LogReader reader;
  if (!reader.open_file(a.log)) {
    std::fprintf(stderr, "can_replay decode: %s\n", reader.open_error().c_str());
    return tools::kInput;
  }
  OutputBuffer out;
  if (!out.open_file(a.out)) {
    std::fprintf(stderr, "can_replay decode: %s\n", out.error().c_str());
    return tools::kOutput;
  }
  CsvSink csv(out);
  WideCsvSink wide(out, opt.message);
  JsonSink json(out, format == "jsonl");
  SignalSink& sink = format != "csv" ? static_cast<SignalSink&>(json)
                     : a.wide        ? static_cast<SignalSink&>(wide)
                                     : static_cast<SignalSink&>(csv);

  ErrorPrinter printer(a.log, a.show_errors);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const bool progress = (a.progress || tty) && !a.quiet;
  auto last = std::chrono::steady_clock::now();
  const auto start = last;
  bool printed_progress = false;
  auto on_progress = [&](const LogReader& r) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last < std::chrono::seconds(1)) return;
    last = now;
    const double mb = static_cast<double>(r.bytes_consumed()) / 1e6;
    if (r.size_bytes() > 0) {
      std::fprintf(
          stderr, "%sdecode: %.1f / %.1f MB (%.0f %%), %llu lines%s", tty ? "\r" : "", mb,
          static_cast<double>(r.size_bytes()) / 1e6,
          100.0 * static_cast<double>(r.bytes_consumed()) / static_cast<double>(r.size_bytes()),
          static_cast<unsigned long long>(r.line_number()), tty ? "" : "\n");
    } else {
      std::fprintf(stderr, "%sdecode: %.1f MB, %llu lines%s", tty ? "\r" : "", mb,
                   static_cast<unsigned long long>(r.line_number()), tty ? "" : "\n");
    }
    printed_progress = true;
  };
  const DecodeSummary sum = run_decode(
      reader, opt, sink, [&](const LogError& e) { printer(e); },
      progress ? std::function<void(const LogReader&)>(on_progress)
               : std::function<void(const LogReader&)>());
  const bool write_ok = out.close();
  if (printed_progress && tty) std::fprintf(stderr, "\n");
  printer.finish();
  if (!write_ok) {
    std::fprintf(stderr, "can_replay decode: %s\n", out.error().c_str());
    return tools::kOutput;
  }
  if (!a.quiet) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(
        stderr,
        "summary: %llu lines, %llu frames, %llu selected, %llu decoded, %llu signal values, "
        "%llu CAN error frames (%.2f s)\n",
        static_cast<unsigned long long>(sum.lines), static_cast<unsigned long long>(sum.frames),
        static_cast<unsigned long long>(sum.selected), static_cast<unsigned long long>(sum.decoded),
        static_cast<unsigned long long>(sum.signals),
        static_cast<unsigned long long>(sum.error_frames), secs);
    for (const auto& m : tjc::protocol::kMessages) {
      const uint64_t n = sum.per_function[m.function];
      if (n != 0) {
        std::fprintf(stderr, "  %-18.*s %llu\n", static_cast<int>(m.name.size()), m.name.data(),
                     static_cast<unsigned long long>(n));
      }
    }
    print_error_counts(sum.errors);
    if (sum.stopped) std::fprintf(stderr, "stopped at the first error (--strict)\n");
  }
  return sum.errors.total() != 0 ? 1 : 0;
}

// ---- play ----

// A port that prints what it is given as a candump log with the time it was sent (--dry-run).
class PrintingPort {
 public:
  PrintingPort(OutputBuffer& out, const SteadyClock& clock, std::string iface)
      : writer_(out), clock_(clock), iface_(std::move(iface)) {}
  tjc::hal::CanStatus send(const tjc::hal::CanFrame& f) {
    if (tjc::hal::validate_frame(f, true) != tjc::hal::CanStatus::ok)
      return tjc::hal::CanStatus::invalid_frame;
    LogFrame l = from_can_frame(f, iface_);
    l.timestamp_ns = clock_.now_us() * 1000u;
    writer_.write(l);
    ++stats_.tx_frames;
    return tjc::hal::CanStatus::ok;
  }
  tjc::hal::CanStatus receive(tjc::hal::CanFrame&) { return tjc::hal::CanStatus::would_block; }
  bool set_filters(std::span<const tjc::hal::CanFilter>) { return true; }
  tjc::hal::CanBusState state() const { return tjc::hal::CanBusState::error_active; }
  tjc::hal::CanErrorCounters error_counters() const { return {}; }
  bool poll_event(tjc::hal::CanEvent&) { return false; }
  tjc::hal::CanPortStats stats() const { return stats_; }
  bool fd_enabled() const { return true; }

 private:
  LogWriter writer_;
  const SteadyClock& clock_;
  std::string iface_;
  tjc::hal::CanPortStats stats_{};
};
static_assert(tjc::hal::CanPort<PrintingPort>);

struct PlayArgs {
  std::string log;
  std::string iface;
  bool only_sent = false;
  std::optional<int> node;
  std::vector<std::string> messages;
  bool sil = false;
  bool sil_fd = false;
  std::string sil_config;
  std::string out;  // --sil: the session's candump log
  double speed = 1.0;
  bool loop = false;
  uint32_t loops = 1;
  std::vector<std::string> remap;
  bool strict = false;
  bool dry_run = false;
  uint64_t show_errors = 20;
};

bool parse_remap(const std::string& s, NodeRemap& r) {
  const auto colon = s.find(':');
  if (colon == std::string::npos) return false;
  try {
    std::size_t used = 0;
    const int a = std::stoi(s.substr(0, colon), &used);
    if (used != colon) return false;
    const std::string rest = s.substr(colon + 1);
    const int b = std::stoi(rest, &used);
    if (used != rest.size()) return false;
    if (a < 0 || a > 63 || b < 0 || b > 63) return false;
    r.from = static_cast<uint8_t>(a);
    r.to = static_cast<uint8_t>(b);
    return true;
  } catch (...) {
    return false;
  }
}

template <class Port>
int play_on(Port& port, const PlayArgs& a, const PlayOptions& opt, LogReader& reader) {
  SteadyClock clock(&g_stop);
  ErrorPrinter printer(a.log, a.show_errors);
  const PlayStats st = play_log(
      reader, port, clock, opt, [&](const LogError& e) { printer(e); }, &g_stop);
  printer.finish();
  std::fprintf(
      stderr,
      "play: %llu frames sent, %u passes, %llu remapped, %llu filtered out, %llu error frames "
      "skipped, %llu refused by the port, %llu dropped (queue full), max lateness %llu us%s\n",
      static_cast<unsigned long long>(st.sent), st.loops_done,
      static_cast<unsigned long long>(st.remapped), static_cast<unsigned long long>(st.filtered),
      static_cast<unsigned long long>(st.error_frames_skipped),
      static_cast<unsigned long long>(st.rejected), static_cast<unsigned long long>(st.dropped),
      static_cast<unsigned long long>(st.max_lateness_us), st.stopped ? " (interrupted)" : "");
  print_error_counts(st.read_errors);
  return st.read_errors.total() != 0 || st.rejected != 0 || st.dropped != 0 ? 1 : 0;
}

#if defined(TJC_CAN_REPLAY_HAVE_SOCKETCAN)
int play_on_socketcan(const PlayArgs& a, const PlayOptions& opt, LogReader& reader) {
  tjc::hal::SocketCanOptions so;
  so.fd = true;
  so.error_frames = false;
  tjc::hal::SocketCanOpenResult r = tjc::hal::SocketCanPort::open(a.iface, so);
  if (!r) {
    std::fprintf(stderr, "can_replay play: %s\n", r.error.c_str());
    return tools::kTransport;
  }
  return play_on(*r.port, a, opt, reader);
}
#endif

// --sil: in-process SIL joints (joint_sil's, on the virtual bus) that the log's host commands
// are played into, on the SIL's virtual clock. The port is the host's port on that bus; every
// frame played and every frame a joint sends goes to the session log (T and R).
class SilPlayPort {
 public:
  SilPlayPort(tjc::sil::SilBus& world, LogWriter& log) : world_(world), log_(log) {}
  tjc::hal::CanStatus send(const tjc::hal::CanFrame& f) {
    const tjc::hal::CanStatus st = world_.host_port().send(f);
    if (st == tjc::hal::CanStatus::ok) record(f, Direction::tx);
    return st;
  }
  tjc::hal::CanStatus receive(tjc::hal::CanFrame& f) { return world_.host_port().receive(f); }
  bool set_filters(std::span<const tjc::hal::CanFilter>) { return true; }
  tjc::hal::CanBusState state() const { return tjc::hal::CanBusState::error_active; }
  tjc::hal::CanErrorCounters error_counters() const { return {}; }
  bool poll_event(tjc::hal::CanEvent&) { return false; }
  tjc::hal::CanPortStats stats() const { return world_.host_port().stats(); }
  bool fd_enabled() const { return world_.host_port_fd(); }

  // Runs the joints to `t_us`, taking what they send as it comes (the host's receive queue is
  // finite) into the session log.
  void run_until(uint64_t t_us) {
    while (world_.now_us() < t_us) {
      world_.advance_to(std::min(t_us, world_.now_us() + 50));
      tjc::hal::CanFrame f;
      while (world_.host_port().receive(f) == tjc::hal::CanStatus::ok) {
        record(f, Direction::rx);
        ++received_;
      }
    }
  }
  uint64_t received() const { return received_; }

 private:
  void record(const tjc::hal::CanFrame& f, Direction d) {
    LogFrame l = from_can_frame(f, "sil");
    l.timestamp_ns = world_.now_us() * 1000u;
    l.direction = d;
    log_.write(l);
  }
  tjc::sil::SilBus& world_;
  LogWriter& log_;
  uint64_t received_ = 0;
};
static_assert(tjc::hal::CanPort<SilPlayPort>);

// The SIL's virtual clock: a wait runs the joints.
class SilPlayClock {
 public:
  SilPlayClock(tjc::sil::SilBus& world, SilPlayPort& port) : world_(world), port_(port) {}
  uint64_t now_us() const { return world_.now_us(); }
  void sleep_until_us(uint64_t t) { port_.run_until(t); }

 private:
  tjc::sil::SilBus& world_;
  SilPlayPort& port_;
};

int play_into_sil(const PlayArgs& a, PlayOptions opt, LogReader& reader) {
  tjc::sil::SilConfig config = tjc::sil::default_config();
  if (!a.sil_config.empty()) {
    const auto issues = tjc::sil::load_config_file(a.sil_config, &config);
    for (const auto& i : issues)
      std::fprintf(stderr, "can_replay play: %s\n", i.to_string().c_str());
    if (!issues.empty()) return tools::kInput;
  }
  // Only the host's commands: the messages the spec sends host -> joint (of those --message
  // names, if any).
  std::vector<uint8_t> host_functions;
  for (const auto& m : tjc::protocol::kMessages) {
    if (m.direction != tjc::protocol::Direction::host_to_joint) continue;
    if (opt.functions.empty() ||
        std::find(opt.functions.begin(), opt.functions.end(), m.function) != opt.functions.end()) {
      host_functions.push_back(m.function);
    }
  }
  if (host_functions.empty()) {
    std::fprintf(stderr,
                 "can_replay play: --sil plays host->joint messages; --message names none\n");
    return tools::kUsage;
  }
  opt.functions = host_functions;
  const std::array<uint8_t, 1> nodes{static_cast<uint8_t>(a.node.value_or(1))};
  tjc::sil::SilBusOptions so;
  so.fd = a.sil_fd;
  tjc::sil::SilBus world(config, nodes, so);
  OutputBuffer out;
  if (!out.open_file(a.out)) {
    std::fprintf(stderr, "can_replay play: %s\n", out.error().c_str());
    return tools::kOutput;
  }
  LogWriter writer(out);
  SilPlayPort port(world, writer);
  SilPlayClock clock(world, port);
  ErrorPrinter printer(a.log, a.show_errors);
  const PlayStats st = play_log(
      reader, port, clock, opt, [&](const LogError& e) { printer(e); }, &g_stop);
  port.run_until(world.now_us() + 100'000);  // the joint's answers to the last commands
  printer.finish();
  const bool ok = out.close();
  std::fprintf(stderr,
               "play --sil: %llu host frames played into SIL joint node %u, %llu filtered out, "
               "%llu frames from the joint, %.3f s simulated%s\n",
               static_cast<unsigned long long>(st.sent), static_cast<unsigned>(nodes[0]),
               static_cast<unsigned long long>(st.filtered),
               static_cast<unsigned long long>(port.received()),
               static_cast<double>(world.now_us()) * 1e-6, st.stopped ? " (interrupted)" : "");
  print_error_counts(st.read_errors);
  if (!ok) {
    std::fprintf(stderr, "can_replay play: %s\n", out.error().c_str());
    return tools::kOutput;
  }
  return st.read_errors.total() != 0 || st.rejected != 0 || st.dropped != 0 ? 1 : 0;
}

int run_play_command(const PlayArgs& a) {
  PlayOptions opt;
  opt.speed = a.speed;
  opt.loops = a.loop ? 0u : a.loops;
  opt.strict = a.strict;
  opt.only_sent = a.only_sent;
  if (a.node) opt.node = static_cast<uint8_t>(*a.node);
  for (const std::string& name : a.messages) {
    const tjc::protocol::MessageInfo* m = find_message_by_name(name);
    if (m == nullptr) {
      std::fprintf(stderr, "can_replay play: no message '%s'; the protocol has:", name.c_str());
      for (const auto& msg : tjc::protocol::kMessages) {
        std::fprintf(stderr, " %.*s", static_cast<int>(msg.name.size()), msg.name.data());
      }
      std::fprintf(stderr, "\n");
      return tools::kUsage;
    }
    opt.functions.push_back(m->function);
  }
  for (const std::string& s : a.remap) {
    NodeRemap r;
    if (!parse_remap(s, r)) {
      std::fprintf(stderr,
                   "can_replay play: --remap-node wants FROM:TO with nodes 0..63, not '%s'\n",
                   s.c_str());
      return tools::kUsage;
    }
    opt.remap.push_back(r);
  }
  if (!check_log("play", a.log)) return tools::kInput;
  LogReader reader;
  if (!reader.open_file(a.log)) {
    std::fprintf(stderr, "can_replay play: %s\n", reader.open_error().c_str());
    return tools::kInput;
  }
  if (opt.loops != 1 && reader.size_bytes() == 0 && a.log == "-") {
    std::fprintf(stderr, "can_replay play: --loop needs a file, not standard input\n");
    return tools::kUsage;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (a.sil) {
    if (!check_output("play", a.out, {a.log, a.sil_config})) return tools::kOutput;
    return play_into_sil(a, opt, reader);
  }
  if (a.dry_run) {
    OutputBuffer out(1 << 12);
    if (!out.open_file("-")) return tools::kOutput;
    SteadyClock clock;
    PrintingPort port(out, clock, a.iface.empty() ? "can0" : a.iface);
    const int rc = play_on(port, a, opt, reader);
    if (!out.close()) {
      std::fprintf(stderr, "can_replay play: %s\n", out.error().c_str());
      return tools::kOutput;
    }
    return rc;
  }
#if defined(TJC_CAN_REPLAY_HAVE_SOCKETCAN)
  return play_on_socketcan(a, opt, reader);
#else
  std::fprintf(
      stderr,
      "can_replay play: SocketCAN support is not built (hal/socketcan, target tjc::socketcan, was "
      "not part of this build); --dry-run prints the timed frames instead\n");
  return tools::kTransport;
#endif
}

// ---- firmware ----

struct FirmwareArgs {
  std::string log;
  std::string config;
  std::string controller = "dob";
  double tolerance_nm = 0.0;
  std::optional<int> node;
  std::string report;
  std::string plot;
  bool strict = false;
  bool progress = false;
  bool quiet = false;
  uint64_t show_errors = 20;
};

const char* state_name(int s) {
  switch (s) {
    case 0:
      return "disabled";
    case 1:
      return "ready";
    case 2:
      return "enabled";
    case 3:
      return "quick_stop";
    case 4:
      return "fault";
    default:
      return "-";
  }
}

int run_firmware_command(const FirmwareArgs& a) {
  tjc::sil::SilConfig config = tjc::sil::default_config();
  if (!a.config.empty()) {
    const std::vector<tjc::sil::ConfigIssue> issues = tjc::sil::load_config_file(a.config, &config);
    for (const auto& i : issues)
      std::fprintf(stderr, "can_replay firmware: %s\n", i.to_string().c_str());
    if (!issues.empty()) return tools::kInput;
  }
  if (!check_log("firmware", a.log)) return tools::kInput;
  for (const std::string* out : {&a.report, &a.plot}) {
    if (!check_output("firmware", *out, {a.log, a.config})) return tools::kOutput;
  }
  const tjc::control::Compensation compensation =
      a.controller == "friction" ? tjc::control::Compensation::friction
      : a.controller == "none"   ? tjc::control::Compensation::none
                                 : tjc::control::Compensation::dob;
  FirmwareReplayOptions opt;
  opt.joint = tjc::sil::joint_config_for(config, compensation);
  opt.link_counts_per_rev = tjc::sim::LinkEncoderModel(config.link_encoder).code_count();
  opt.torque_full_scale_code = tjc::sim::TorqueSensorModel(config.torque_sensor, 0).max_code();
  opt.tolerance_nm = a.tolerance_nm;
  opt.strict = a.strict;
  if (a.node) opt.node = static_cast<uint8_t>(*a.node);

  // The per-tick report (also what --plot draws).
  std::string report_path = a.report;
  const bool temp_report = report_path.empty() && !a.plot.empty();
  if (temp_report) report_path = a.plot + ".report.csv";
  OutputBuffer report;
  if (!report_path.empty()) {
    if (!report.open_file(report_path)) {
      std::fprintf(stderr, "can_replay firmware: %s\n", report.error().c_str());
      return tools::kOutput;
    }
    report.write(
        "tick,seq,line,time_s,recorded_nm,replayed_nm,diff_nm,recorded_state,replayed_state,"
        "diverged\n");
  }

  ErrorPrinter printer(a.log, a.show_errors);
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const bool progress = (a.progress || tty) && !a.quiet;
  auto last = std::chrono::steady_clock::now();
  const auto start = last;
  bool printed_progress = false;
  uint64_t notes = 0;
  FirmwareReplayCallbacks cb;
  cb.on_error = [&](const LogError& e) { printer(e); };
  cb.on_note = [&](uint64_t line, std::string_view text) {
    if (a.quiet || ++notes > a.show_errors) return;
    std::fprintf(stderr, "%s:%llu: %.*s\n", a.log.c_str(), static_cast<unsigned long long>(line),
                 static_cast<int>(text.size()), text.data());
  };
  if (!report_path.empty()) {
    cb.on_tick = [&](const ReplayTick& t) {
      char* o = report.reserve(256);
      const int n = std::snprintf(
          o, 256, "%llu,%u,%llu,%.6f,%.9g,%.9g,%.9g,%s,%s,%d\n",
          static_cast<unsigned long long>(t.index), static_cast<unsigned>(t.seq),
          static_cast<unsigned long long>(t.line), t.time_s, static_cast<double>(t.recorded_nm),
          static_cast<double>(t.replayed_nm), t.diff_nm, state_name(t.recorded_state),
          state_name(t.replayed_state), t.diverged ? 1 : 0);
      report.commit(n > 0 && n < 256 ? static_cast<std::size_t>(n) : 0u);
    };
  }
  if (progress) {
    cb.on_progress = [&](const LogReader& r) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last < std::chrono::seconds(1)) return;
      last = now;
      const double pct = r.size_bytes() > 0 ? 100.0 * static_cast<double>(r.bytes_consumed()) /
                                                  static_cast<double>(r.size_bytes())
                                            : 0.0;
      std::fprintf(stderr, "%sfirmware: %.1f MB (%.0f %%), %llu lines%s", tty ? "\r" : "",
                   static_cast<double>(r.bytes_consumed()) / 1e6, pct,
                   static_cast<unsigned long long>(r.line_number()), tty ? "" : "\n");
      printed_progress = true;
    };
  }

  const FirmwareReplaySummary sum = run_firmware_replay(a.log, opt, cb);
  if (printed_progress && tty) std::fprintf(stderr, "\n");
  printer.finish();
  if (!report_path.empty() && !report.close()) {
    std::fprintf(stderr, "can_replay firmware: %s\n", report.error().c_str());
    if (temp_report) std::remove(report_path.c_str());
    return tools::kOutput;
  }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!a.quiet) {
    std::fprintf(
        stderr, "summary: %llu lines, %llu frames; node %u, %s raw stream, %s controller%s\n",
        static_cast<unsigned long long>(sum.lines), static_cast<unsigned long long>(sum.frames),
        static_cast<unsigned>(sum.node), sum.fd ? "CAN FD" : "classic CAN", a.controller.c_str(),
        sum.from_reset ? ", from the joint's reset" : "");
    std::fprintf(stderr,
                 "  raw ticks %llu, replayed %llu, compared %llu, warm-up %llu, diverged %llu "
                 "(state %llu)\n",
                 static_cast<unsigned long long>(sum.raw_ticks),
                 static_cast<unsigned long long>(sum.ticks_replayed),
                 static_cast<unsigned long long>(sum.ticks_compared),
                 static_cast<unsigned long long>(sum.ticks_warmup),
                 static_cast<unsigned long long>(sum.ticks_diverged),
                 static_cast<unsigned long long>(sum.state_mismatches));
    std::fprintf(
        stderr,
        "  motor torque |recorded - replayed|: max %.9g Nm, RMS %.9g Nm (tolerance %g Nm%s)\n",
        sum.max_abs_diff_nm, sum.rms_diff_nm, a.tolerance_nm,
        a.tolerance_nm <= 0.0 ? ": bit-exact" : "");
    std::fprintf(
        stderr,
        "  start points %llu, gaps %llu, command mismatches %llu, host frames fed %llu (%.2f s)\n",
        static_cast<unsigned long long>(sum.starts), static_cast<unsigned long long>(sum.gaps),
        static_cast<unsigned long long>(sum.command_mismatches),
        static_cast<unsigned long long>(sum.host_frames), secs);
    if (sum.first_divergence) {
      const ReplayTick& d = *sum.first_divergence;
      std::fprintf(stderr,
                   "first divergence: raw tick %llu (seq %u, %s:%llu, t = %.6f s): motor torque "
                   "recorded %.9g Nm, "
                   "replayed %.9g Nm (diff %.9g Nm), state recorded %s, replayed %s\n",
                   static_cast<unsigned long long>(d.index), static_cast<unsigned>(d.seq),
                   a.log.c_str(), static_cast<unsigned long long>(d.line), d.time_s,
                   static_cast<double>(d.recorded_nm), static_cast<double>(d.replayed_nm),
                   d.diff_nm, state_name(d.recorded_state), state_name(d.replayed_state));
    }
    print_error_counts(sum.errors);
  }
  if (!sum.problem.empty()) {
    std::fprintf(stderr, "can_replay firmware: %s\n", sum.problem.c_str());
    if (temp_report) std::remove(report_path.c_str());
    return tools::kInput;
  }
  if (sum.stopped) {
    std::fprintf(stderr, "can_replay firmware: stopped at the first error (--strict)\n");
    if (temp_report) std::remove(report_path.c_str());
    return tools::kNegative;
  }
  if (!a.plot.empty()) {
    // An argv, no shell: the paths reach the plotter as they are written.
    const std::string error =
        tools::run_helper({"/usr/bin/python3", "-B",
                           tools::shipped_plot_script("plot_replay.py", TJC_PLOT_REPLAY_SCRIPT),
                           "--report", report_path, "--out", a.plot});
    if (temp_report) std::remove(report_path.c_str());
    if (!error.empty()) {
      std::fprintf(stderr, "can_replay firmware: plotting %s failed: %s\n", a.plot.c_str(),
                   error.c_str());
      return tools::kHelper;
    }
  }
  const bool diverged = sum.ticks_diverged != 0;
  if (!a.quiet) {
    std::fprintf(stderr, "result: %s\n",
                 diverged ? "DIVERGED beyond the tolerance"
                          : (a.tolerance_nm <= 0.0 ? "bit-exact" : "within the tolerance"));
  }
  return diverged ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "can_replay: candump logs decoded through the joint protocol, replayed onto a CAN bus"};
  app.require_subcommand(1);

  DecodeArgs d;
  CLI::App* dec = app.add_subcommand("decode", "Decode every frame into named signals with units");
  dec->add_option("log", d.log, "candump -L log file ('-': standard input)")->required();
  dec->add_option("-o,--output", d.out,
                  "output file: .csv (default), .json (array) or .jsonl; '-' stdout");
  dec->add_option("--format", d.format, "csv, json or jsonl (default: from the output's extension)")
      ->check(CLI::IsMember({"csv", "json", "jsonl"}));
  dec->add_flag("--wide", d.wide,
                "CSV with one row per frame and a column per signal (names beside enums and "
                "fault/status bits)");
  dec->add_option("--node", d.node, "only frames of this node (0..63)")->check(CLI::Range(0, 63));
  dec->add_option("--message", d.message, "only this message (e.g. telemetry_fast)");
  dec->add_option("--from", d.from_s, "only frames at least T seconds after the log's first frame")
      ->check(tools::finite_range(0, 1e9));
  dec->add_option("--to", d.to_s, "only frames at most T seconds after the log's first frame")
      ->check(tools::finite_range(0, 1e9));
  dec->add_flag("--strict", d.strict, "stop at the first error");
  dec->add_flag("--progress", d.progress, "progress on stderr even when it is not a terminal");
  dec->add_flag("-q,--quiet", d.quiet, "no progress and no summary");
  const CLI::Validator error_limit = tools::finite_range(0, 1e12);
  dec->add_option("--show-errors", d.show_errors, "print at most N errors (all are counted)")
      ->check(error_limit);
  dec->add_option("--threads", d.threads,
                  "1 (default): all on one thread; 2: parse and format on two")
      ->check(CLI::Range(1u, 2u));

  PlayArgs p;
  CLI::App* play = app.add_subcommand("play", "Replay a log onto a CAN interface with its timing");
  play->add_option("log", p.log, "candump -L log file")->required();
  play->add_option("--can", p.iface, "SocketCAN interface (e.g. can0, vcan0)");
  play->add_option("--speed", p.speed, "time scale: 2 plays twice as fast")
      ->check(tools::finite_range(1e-3, 1e6));
  play->add_flag("--loop", p.loop, "repeat until interrupted");
  play->add_option("--loops", p.loops, "play the log N times")->check(CLI::Range(1u, 1000000000u));
  play->add_option("--remap-node", p.remap,
                   "replace node A by B in standard identifiers (A:B, repeatable)");
  play->add_flag("--strict", p.strict, "stop at the first error in the log");
  play->add_flag("--dry-run", p.dry_run,
                 "print the frames as a candump log when they would be sent");
  play->add_option("--show-errors", p.show_errors, "print at most N errors (all are counted)")
      ->check(error_limit);
  play->add_flag("--only-sent", p.only_sent,
                 "only the frames the recording host sent (marked T in the log)");
  play->add_option("--node", p.node, "only frames of this node (0..63; with --sil: its joint)")
      ->check(CLI::Range(0, 63));
  play->add_option("--message", p.messages, "only this message (repeatable)");
  play->add_flag("--sil", p.sil,
                 "play the log's host->joint commands into an in-process SIL joint (virtual "
                 "clock) and write the session to -o");
  play->add_option("--sil-config", p.sil_config, "joint_sil TOML of the SIL joint (--sil)");
  play->add_flag("--sil-fd", p.sil_fd, "--sil: the bus and the joint in CAN FD (an FD log)");
  play->add_option("-o,--output", p.out, "--sil: candump log of the session ('-': stdout)");

  SynthOptions s;
  std::string synth_out;
  uint64_t synth_frames = 1000;
  int synth_joints = 4;
  CLI::App* syn =
      app.add_subcommand("synth", "Write a protocol-valid synthetic log (tests, benchmarks)");
  syn->add_option("-o,--output", synth_out, "log file ('-': stdout)")->required();
  syn->add_option("--frames", synth_frames, "number of frames (1..1e9)")
      ->check(tools::finite_range(1, 1e9));
  syn->add_option("--joints", synth_joints, "joints 1..8")->check(CLI::Range(1, 8));
  syn->add_flag("--fd", s.fd, "CAN FD layouts (BRS) and the raw_tick stream");

  FirmwareArgs fw;
  CLI::App* fwc = app.add_subcommand(
      "firmware", "Re-run the firmware's application on a log's raw ticks and diff its outputs");
  fwc->add_option("log", fw.log, "candump -L log recorded with the joint's raw_stream = 1")
      ->required();
  fwc->add_option("--config", fw.config,
                  "joint_sil TOML configuration of the replayed joint (default: built-in)");
  fwc->add_option("--controller", fw.controller, "compensation: dob (default), friction or none")
      ->check(CLI::IsMember({"dob", "friction", "none"}));
  fwc->add_option("--tolerance", fw.tolerance_nm,
                  "allowed |motor torque difference| in Nm (0: bit-exact)")
      ->check(tools::finite_range(0, 1e6));
  fwc->add_option("--node", fw.node, "the joint to replay (default: the first with raw ticks)")
      ->check(CLI::Range(1, 63));
  fwc->add_option("--report", fw.report, "CSV: every compared tick, recorded vs replayed");
  fwc->add_option("--plot", fw.plot, "PNG: recorded vs replayed motor torque and the difference");
  fwc->add_flag("--strict", fw.strict, "stop at the first error in the log");
  fwc->add_flag("--progress", fw.progress, "progress on stderr even when it is not a terminal");
  fwc->add_flag("-q,--quiet", fw.quiet, "no progress and no summary");
  fwc->add_option("--show-errors", fw.show_errors,
                  "print at most N errors and notes (all are counted)")
      ->check(error_limit);

  tools::check_stdout_at_exit("can_replay");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? tools::kOk : tools::kUsage;  // --help is 0; every usage error is 2
  }

  if (fwc->parsed()) return run_firmware_command(fw);

  if (dec->parsed()) return run_decode_command(d);
  if (play->parsed()) {
    if (p.iface.empty() && !p.dry_run && !p.sil) {
      std::fprintf(stderr, "can_replay play: --can IFACE is required (or --dry-run, --sil)\n");
      return tools::kUsage;
    }
    if (p.sil && (p.out.empty() || !p.iface.empty() || p.dry_run)) {
      std::fprintf(stderr, "can_replay play: --sil needs -o OUT.log, and no --can or --dry-run\n");
      return tools::kUsage;
    }
    if (p.sil && p.node && *p.node == 0) {
      std::fprintf(stderr, "can_replay play: --sil --node wants the joint's node, 1..63\n");
      return tools::kUsage;
    }
    return run_play_command(p);
  }
  if (syn->parsed()) {
    OutputBuffer out;
    if (!out.open_file(synth_out)) {
      std::fprintf(stderr, "can_replay synth: %s\n", out.error().c_str());
      return tools::kOutput;
    }
    s.frames = synth_frames;
    s.joints = static_cast<uint8_t>(synth_joints);
    LogWriter w(out);
    const uint64_t n = synthesize_log(s, w);
    if (!out.close()) {
      std::fprintf(stderr, "can_replay synth: %s\n", out.error().c_str());
      return tools::kOutput;
    }
    std::fprintf(stderr, "synth: %llu frames\n", static_cast<unsigned long long>(n));
  }
  return 0;
}
