// can_replay: candump logs decoded through the protocol spec, and replayed onto a CAN bus.
//   can_replay decode LOG [-o OUT.csv|OUT.json|OUT.jsonl] [--node N] [--message NAME] [--from T]
//                         [--to T] [--strict] [--progress]
//   can_replay play LOG --can IFACE [--speed X] [--loop | --loops N] [--remap-node A:B]...
//   can_replay synth -o LOG [--frames N] [--joints J] [--fd]      (test and benchmark logs)
// Exit status: 0 clean, 1 the input had errors (or --strict stopped at one), 2 usage or I/O.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "can_replay/candump_format.hpp"
#include "can_replay/log_io.hpp"
#include "can_replay/log_player.hpp"
#include "can_replay/signal_decode.hpp"
#include "can_replay/synth_log.hpp"
#if defined(TJC_CAN_REPLAY_HAVE_SOCKETCAN)
#include "hal/socketcan_port.hpp"
#endif

namespace {

using namespace tjc::can_log;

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
      std::fprintf(stderr, "%s:%llu: %.*s: %.*s\n", log_.c_str(), static_cast<unsigned long long>(e.line),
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
    std::fprintf(stderr, "%s%.*s %llu", first ? " (" : ", ", static_cast<int>(name.size()), name.data(),
                 static_cast<unsigned long long>(c.by_kind[k]));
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
  bool strict = false;
  bool progress = false;
  bool quiet = false;
  uint64_t show_errors = 20;
};

int run_decode_command(const DecodeArgs& a) {
  DecodeOptions opt;
  opt.strict = a.strict;
  opt.from_s = a.from_s;
  opt.to_s = a.to_s;
  if (a.node) opt.node = static_cast<uint8_t>(*a.node);
  if (!a.message.empty()) {
    opt.message = find_message_by_name(a.message);
    if (opt.message == nullptr) {
      std::fprintf(stderr, "can_replay decode: no message '%s'; the protocol has:", a.message.c_str());
      for (const auto& m : tjc::protocol::kMessages) {
        std::fprintf(stderr, " %.*s", static_cast<int>(m.name.size()), m.name.data());
      }
      std::fprintf(stderr, "\n");
      return 2;
    }
  }
  std::string format = a.format;
  if (format.empty()) {
    auto ends = [&](std::string_view s) {
      return a.out.size() >= s.size() && a.out.compare(a.out.size() - s.size(), s.size(), s) == 0;
    };
    format = ends(".jsonl") ? "jsonl" : ends(".json") ? "json" : "csv";
  }

  LogReader reader;
  if (!reader.open_file(a.log)) {
    std::fprintf(stderr, "can_replay decode: %s\n", reader.open_error().c_str());
    return 2;
  }
  OutputBuffer out;
  if (!out.open_file(a.out)) {
    std::fprintf(stderr, "can_replay decode: %s\n", out.error().c_str());
    return 2;
  }
  CsvSink csv(out);
  JsonSink json(out, format == "jsonl");
  SignalSink& sink = format == "csv" ? static_cast<SignalSink&>(csv) : static_cast<SignalSink&>(json);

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
      std::fprintf(stderr, "%sdecode: %.1f / %.1f MB (%.0f %%), %llu lines%s", tty ? "\r" : "", mb,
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
      progress ? std::function<void(const LogReader&)>(on_progress) : std::function<void(const LogReader&)>());
  const bool write_ok = out.flush();
  if (printed_progress && tty) std::fprintf(stderr, "\n");
  printer.finish();
  if (!write_ok) {
    std::fprintf(stderr, "can_replay decode: %s\n", out.error().c_str());
    return 2;
  }
  if (!a.quiet) {
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr,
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
    if (tjc::hal::validate_frame(f, true) != tjc::hal::CanStatus::ok) return tjc::hal::CanStatus::invalid_frame;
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
  SteadyClock clock;
  ErrorPrinter printer(a.log, a.show_errors);
  const PlayStats st = play_log(reader, port, clock, opt, [&](const LogError& e) { printer(e); }, &g_stop);
  printer.finish();
  std::fprintf(stderr,
               "play: %llu frames sent, %u passes, %llu remapped, %llu error frames skipped, "
               "%llu refused by the port, %llu dropped (queue full), max lateness %llu us%s\n",
               static_cast<unsigned long long>(st.sent), st.loops_done,
               static_cast<unsigned long long>(st.remapped),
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
    return 2;
  }
  return play_on(*r.port, a, opt, reader);
}
#endif

int run_play_command(const PlayArgs& a) {
  PlayOptions opt;
  opt.speed = a.speed;
  opt.loops = a.loop ? 0u : a.loops;
  opt.strict = a.strict;
  for (const std::string& s : a.remap) {
    NodeRemap r;
    if (!parse_remap(s, r)) {
      std::fprintf(stderr, "can_replay play: --remap-node wants FROM:TO with nodes 0..63, not '%s'\n", s.c_str());
      return 2;
    }
    opt.remap.push_back(r);
  }
  LogReader reader;
  if (!reader.open_file(a.log)) {
    std::fprintf(stderr, "can_replay play: %s\n", reader.open_error().c_str());
    return 2;
  }
  if (opt.loops != 1 && reader.size_bytes() == 0 && a.log == "-") {
    std::fprintf(stderr, "can_replay play: --loop needs a file, not standard input\n");
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (a.dry_run) {
    OutputBuffer out(1 << 12);
    if (!out.open_file("-")) return 2;
    SteadyClock clock;
    PrintingPort port(out, clock, a.iface.empty() ? "can0" : a.iface);
    const int rc = play_on(port, a, opt, reader);
    out.flush();
    return rc;
  }
#if defined(TJC_CAN_REPLAY_HAVE_SOCKETCAN)
  return play_on_socketcan(a, opt, reader);
#else
  std::fprintf(stderr,
               "can_replay play: SocketCAN support is not built (hal/socketcan, target tjc::socketcan, was "
               "not part of this build); --dry-run prints the timed frames instead\n");
  return 2;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"can_replay: candump logs decoded through the joint protocol, replayed onto a CAN bus"};
  app.require_subcommand(1);

  DecodeArgs d;
  CLI::App* dec = app.add_subcommand("decode", "Decode every frame into named signals with units");
  dec->add_option("log", d.log, "candump -L log file ('-': standard input)")->required();
  dec->add_option("-o,--output", d.out, "output file: .csv (default), .json (array) or .jsonl; '-' stdout");
  dec->add_option("--format", d.format, "csv, json or jsonl (default: from the output's extension)")
      ->check(CLI::IsMember({"csv", "json", "jsonl"}));
  dec->add_option("--node", d.node, "only frames of this node (0..63)")->check(CLI::Range(0, 63));
  dec->add_option("--message", d.message, "only this message (e.g. telemetry_fast)");
  dec->add_option("--from", d.from_s, "only frames at least T seconds after the log's first frame");
  dec->add_option("--to", d.to_s, "only frames at most T seconds after the log's first frame");
  dec->add_flag("--strict", d.strict, "stop at the first error");
  dec->add_flag("--progress", d.progress, "progress on stderr even when it is not a terminal");
  dec->add_flag("-q,--quiet", d.quiet, "no progress and no summary");
  dec->add_option("--show-errors", d.show_errors, "print at most N errors (all are counted)");

  PlayArgs p;
  CLI::App* play = app.add_subcommand("play", "Replay a log onto a CAN interface with its timing");
  play->add_option("log", p.log, "candump -L log file")->required();
  play->add_option("--can", p.iface, "SocketCAN interface (e.g. can0, vcan0)");
  play->add_option("--speed", p.speed, "time scale: 2 plays twice as fast")->check(CLI::PositiveNumber);
  play->add_flag("--loop", p.loop, "repeat until interrupted");
  play->add_option("--loops", p.loops, "play the log N times")->check(CLI::Range(1u, 1000000000u));
  play->add_option("--remap-node", p.remap, "replace node A by B in standard identifiers (A:B, repeatable)");
  play->add_flag("--strict", p.strict, "stop at the first error in the log");
  play->add_flag("--dry-run", p.dry_run, "print the frames as a candump log when they would be sent");
  play->add_option("--show-errors", p.show_errors, "print at most N errors (all are counted)");

  SynthOptions s;
  std::string synth_out;
  uint64_t synth_frames = 1000;
  int synth_joints = 4;
  CLI::App* syn = app.add_subcommand("synth", "Write a protocol-valid synthetic log (tests, benchmarks)");
  syn->add_option("-o,--output", synth_out, "log file ('-': stdout)")->required();
  syn->add_option("--frames", synth_frames, "number of frames");
  syn->add_option("--joints", synth_joints, "joints 1..8")->check(CLI::Range(1, 8));
  syn->add_flag("--fd", s.fd, "CAN FD layouts (BRS) and the raw_tick stream");

  CLI11_PARSE(app, argc, argv);

  if (dec->parsed()) return run_decode_command(d);
  if (play->parsed()) {
    if (p.iface.empty() && !p.dry_run) {
      std::fprintf(stderr, "can_replay play: --can IFACE is required (or --dry-run)\n");
      return 2;
    }
    return run_play_command(p);
  }
  if (syn->parsed()) {
    OutputBuffer out;
    if (!out.open_file(synth_out)) {
      std::fprintf(stderr, "can_replay synth: %s\n", out.error().c_str());
      return 2;
    }
    s.frames = synth_frames;
    s.joints = static_cast<uint8_t>(synth_joints);
    LogWriter w(out);
    const uint64_t n = synthesize_log(s, w);
    if (!out.flush()) {
      std::fprintf(stderr, "can_replay synth: %s\n", out.error().c_str());
      return 2;
    }
    std::fprintf(stderr, "synth: %llu frames\n", static_cast<unsigned long long>(n));
  }
  return 0;
}
