// libFuzzer target: arbitrary bytes as candump log lines. Each line goes through parse_line;
// one that parses must format back to a line that parses to the same frame and formats to the
// same text again (write(parse(x)) is a fixed point), fit kMaxFormattedLine, and keep every
// field inside its range. The whole input also goes through the streaming LogReader (small
// buffer, so refills and over-long lines happen), which must never crash or loop and whose
// counts must add up. A line that decodes through the protocol must give one wide CSV row
// (decode --wide) with exactly the header's number of fields. A violation traps, which libFuzzer
// reports as a crash.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>
#include <string_view>

#include "can_replay/candump_format.hpp"
#include "can_replay/log_io.hpp"
#include "can_replay/signal_decode.hpp"

namespace {

using namespace tjc::can_log;

[[noreturn]] void violated() {
  __builtin_trap();
}

// The fields of a CSV row (commas outside quotes, plus one) and whether it ends the line.
std::size_t csv_fields(std::string_view row) {
  std::size_t fields = 1;
  bool quoted = false;
  for (const char c : row) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) ++fields;
  }
  return fields;
}

void check_wide_row(const LogFrame& f) {
  DecodedFrame d;
  if (decode_signals(f, d) != tjc::protocol::DecodeStatus::ok) return;
  // One sink for many frames (its caches of interface and id texts carry over, as in a log),
  // renewed every 4096 rows so the collected text stays small; the row is what this frame added.
  struct Wide {
    OutputBuffer out;
    WideCsvSink sink{out, nullptr};
    uint32_t rows = 0;
    Wide() { out.open_string(); }
  };
  static std::unique_ptr<Wide> w;
  if (!w || ++w->rows == 4096) w = std::make_unique<Wide>();
  const std::size_t before = w->out.str().size();
  w->sink.frame(f, d);
  w->out.flush();
  const std::string row = w->out.str().substr(before);
  const WideCsvSink& sink = w->sink;
  if (row.empty() || row.back() != '\n' || row.find('\n') != row.size() - 1) violated();
  if (csv_fields(std::string_view(row).substr(0, row.size() - 1)) != 6 + sink.columns().size())
    violated();
}

void check_line(std::string_view line) {
  LogFrame f;
  if (!parse_line(line, f).ok) return;
  if (f.length > 64 || (!f.fd && f.length > 8)) violated();
  if (f.fd && !tjc::hal::valid_fd_length(f.length)) violated();
  if (f.id > (f.extended || f.error ? 0x1FFFFFFFu : 0x7FFu)) violated();
  if (f.len8_dlc != 0 && (f.fd || f.length != 8 || f.len8_dlc < 9 || f.len8_dlc > 15)) violated();
  if (f.remote && (f.fd || f.error)) violated();
  if (f.iface_length == 0 || f.iface_length > kMaxIfaceLength) violated();

  char out[kMaxFormattedLine];
  const std::size_t n = format_line(f, out);
  if (n == 0 || n > kMaxFormattedLine || out[n - 1] != '\n') violated();
  LogFrame g;
  if (!parse_line(std::string_view(out, n - 1), g).ok) violated();
  if (!(g == f)) violated();
  char again[kMaxFormattedLine];
  const std::size_t m = format_line(g, again);
  if (m != n || std::memcmp(out, again, n) != 0) violated();
  check_wide_row(f);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t start = 0;
  uint64_t lines = 0;
  while (start <= text.size()) {
    const std::size_t nl = text.find('\n', start);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl;
    if (end > start || nl != std::string_view::npos) ++lines;
    check_line(text.substr(start, end - start));
    if (nl == std::string_view::npos) break;
    start = nl + 1;
  }

  ReaderOptions o;
  o.buffer_bytes = 256;
  o.max_line_bytes = 100;
  LogReader r(o);
  r.open_memory(text);
  LogFrame f;
  uint64_t frames = 0;
  uint64_t errors = 0;
  for (uint64_t steps = 0;; ++steps) {
    if (steps > lines + 1) violated();  // at most one event per line
    const ReadStatus s = r.next(f);
    if (s == ReadStatus::end) break;
    if (s == ReadStatus::error) {
      ++errors;
      if (r.error().line == 0 || r.error().line > lines) violated();
      if (r.error().frame_valid) ++frames;
    } else {
      ++frames;
    }
  }
  if (r.frames() != frames || r.error_counts().total() != errors) violated();
  return 0;
}
