// Decoding through the generated codec, and the CSV / JSON writers (hand-rolled formatting into a
// big output buffer: no per-frame allocation).
#include "can_replay/signal_decode.hpp"

#include <charconv>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace tjc::can_log {

namespace {

using protocol::kMessages;
using protocol::kSignals;
using protocol::SignalInfo;
using protocol::SignalType;

// ---- per-signal tables, built once ----

struct ValueFormat {
  enum Kind : uint8_t { integer, decimal, floating } kind = integer;
  uint8_t decimals = 0;  // decimal: value = (raw * mul + add) / 10^decimals
  int64_t mul = 1;
  int64_t add = 0;
  double offset = 0.0;     // raw = (value - offset) * inv_scale, rounded
  double inv_scale = 1.0;
};

constexpr int64_t kPow10[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000,
                              1000000000};

bool as_scaled_integer(double x, int d, int64_t& out) {
  const double k = x * static_cast<double>(kPow10[d]);
  const double r = std::round(k);
  if (std::fabs(k - r) > 1e-9 * (std::fabs(k) > 1.0 ? std::fabs(k) : 1.0)) return false;
  out = static_cast<int64_t>(r);
  return true;
}

struct Tables {
  std::array<ValueFormat, kSignals.size()> formats{};
  std::array<std::array<std::string_view, 32>, kSignals.size()> labels{};
  std::array<const protocol::MessageInfo*, protocol::kFunctionCount> by_function{};
  // "name," and ",unit," per signal, padded so rows are built from fixed-size copies.
  struct RowText {
    std::array<char, 64> name{};
    uint8_t name_length = 0;
    std::array<char, 32> unit{};
    uint8_t unit_length = 0;
    bool is_enum = false;
  };
  std::array<RowText, kSignals.size()> row{};

  Tables() {
    for (const protocol::MessageInfo& m : kMessages) by_function[m.function] = &m;
    for (std::size_t i = 0; i < kSignals.size(); ++i) {
      const SignalInfo& s = kSignals[i];
      ValueFormat f;
      if (s.type == SignalType::float32) {
        f.kind = ValueFormat::floating;
      } else if (s.type == SignalType::scaled || s.scale != 1.0 || s.offset != 0.0) {
        f.kind = ValueFormat::floating;  // fallback when the scale is no short decimal
        for (int d = 0; d <= 9; ++d) {
          int64_t mul = 0;
          int64_t add = 0;
          if (as_scaled_integer(s.scale, d, mul) && as_scaled_integer(s.offset, d, add)) {
            f.kind = ValueFormat::decimal;
            f.decimals = static_cast<uint8_t>(d);
            f.mul = mul;
            f.add = add;
            f.offset = s.offset;
            f.inv_scale = 1.0 / s.scale;
            break;
          }
        }
      }
      formats[i] = f;
      RowText& t = row[i];
      const std::size_t nl = s.name.size() < 62 ? s.name.size() : 62;
      std::memcpy(t.name.data(), s.name.data(), nl);
      t.name[nl] = ',';
      t.name_length = static_cast<uint8_t>(nl + 1);
      const std::size_t ul = s.unit.size() < 29 ? s.unit.size() : 29;
      t.unit[0] = ',';
      std::memcpy(t.unit.data() + 1, s.unit.data(), ul);
      t.unit[ul + 1] = ',';
      t.unit_length = static_cast<uint8_t>(ul + 2);
      t.is_enum = s.type == SignalType::enumeration;
      if (s.type == SignalType::enumeration) {
        for (const protocol::EnumValueInfo& e : protocol::kEnumValues) {
          if (e.enum_name == s.enum_name && e.value < 32) labels[i][e.value] = e.name;
        }
      }
    }
  }
};

const Tables& tables() {
  static const Tables t;
  return t;
}

constexpr std::array<char, 200> make_digit_pairs() {
  std::array<char, 200> t{};
  for (int i = 0; i < 100; ++i) {
    t[static_cast<std::size_t>(2 * i)] = static_cast<char>('0' + i / 10);
    t[static_cast<std::size_t>(2 * i + 1)] = static_cast<char>('0' + i % 10);
  }
  return t;
}
constexpr std::array<char, 200> kDigitPairs = make_digit_pairs();

inline int count_digits(uint64_t v) {
  int n = 1;
  for (;;) {
    if (v < 10) return n;
    if (v < 100) return n + 1;
    if (v < 1000) return n + 2;
    if (v < 10000) return n + 3;
    v /= 10000u;
    n += 4;
  }
}

// Writes the digits in place, two at a time from the end (divisions by a constant only).
inline char* put_uint(char* o, uint64_t v) {
  const int n = count_digits(v);
  char* e = o + n;
  char* w = e;
  while (v >= 100) {
    const auto r = static_cast<std::size_t>(v % 100u);
    v /= 100u;
    w -= 2;
    std::memcpy(w, &kDigitPairs[2 * r], 2);
  }
  if (v >= 10) {
    w -= 2;
    std::memcpy(w, &kDigitPairs[2 * v], 2);
  } else {
    *--w = static_cast<char>('0' + v);
  }
  return e;
}

char* put_int(char* o, int64_t v) {
  if (v < 0) {
    *o++ = '-';
    return put_uint(o, 0u - static_cast<uint64_t>(v));
  }
  return put_uint(o, static_cast<uint64_t>(v));
}

// mag / 10^D with D decimals, trailing zeros (and a bare point) dropped: 6 -> "0.006" for D = 3,
// 1500 -> "1.5". The divisions are by constants (one template per D).
template <int D>
char* put_decimal_d(char* o, uint64_t mag) {
  constexpr uint64_t kDiv = static_cast<uint64_t>(kPow10[D]);
  const uint64_t ip = mag / kDiv;
  uint64_t fp = mag % kDiv;
  if (ip < 10) {
    *o++ = static_cast<char>('0' + ip);
  } else if (ip < 100) {
    std::memcpy(o, &kDigitPairs[2 * ip], 2);
    o += 2;
  } else {
    o = put_uint(o, ip);
  }
  if (fp == 0) return o;
  *o++ = '.';
  int len = D;
  while (fp % 10u == 0) {  // fp != 0: stops at a non-zero digit
    fp /= 10u;
    --len;
  }
  char* const end = o + len;  // len digits, zero-padded, two at a time from the end
  char* w = end;
  int k = len;
  while (k >= 2) {
    w -= 2;
    std::memcpy(w, &kDigitPairs[2 * (fp % 100u)], 2);
    fp /= 100u;
    k -= 2;
  }
  if (k == 1) *--w = static_cast<char>('0' + fp);
  return end;
}

char* put_decimal(char* o, uint64_t mag, int decimals) {
  switch (decimals) {
    case 1:
      return put_decimal_d<1>(o, mag);
    case 2:
      return put_decimal_d<2>(o, mag);
    case 3:
      return put_decimal_d<3>(o, mag);
    case 4:
      return put_decimal_d<4>(o, mag);
    case 5:
      return put_decimal_d<5>(o, mag);
    case 6:
      return put_decimal_d<6>(o, mag);
    case 7:
      return put_decimal_d<7>(o, mag);
    case 8:
      return put_decimal_d<8>(o, mag);
    case 9:
      return put_decimal_d<9>(o, mag);
    default:
      return put_uint(o, mag);
  }
}

char* put_str(char* o, std::string_view s) {
  std::memcpy(o, s.data(), s.size());
  return o + s.size();
}

constexpr char kHexUpper[] = "0123456789ABCDEF";

char* put_hex_id(char* o, const LogFrame& f) {
  *o++ = '0';
  *o++ = 'x';
  const int digits = f.extended ? 8 : 3;
  for (int d = digits - 1; d >= 0; --d) *o++ = kHexUpper[(f.id >> (4 * d)) & 0xFu];
  return o;
}

// Interface names are blank-free printable ASCII (the parser checks), but may hold ',' '"' '\\'.
bool needs_escape(std::string_view s) {
  for (const char c : s) {
    if (c == ',' || c == '"' || c == '\\') return true;
  }
  return false;
}

char* put_csv_field(char* o, std::string_view s) {
  if (!needs_escape(s)) return put_str(o, s);
  *o++ = '"';
  for (const char c : s) {
    if (c == '"') *o++ = '"';
    *o++ = c;
  }
  *o++ = '"';
  return o;
}

char* put_json_string(char* o, std::string_view s) {
  *o++ = '"';
  for (const char c : s) {
    if (c == '"' || c == '\\') *o++ = '\\';
    *o++ = c;
  }
  *o++ = '"';
  return o;
}

struct Collect {
  DecodedFrame* out;

  template <class Msg>
  void on(const Msg& m, uint8_t node) {
    static_assert(Msg::kSignalCount <= kMaxSignalsPerMessage);
    bool fd = false;
    if constexpr (requires { m.fd; }) fd = m.fd;
    out->message = tables().by_function[Msg::kFunction];
    out->node = node;
    out->fd_layout = fd;
    uint8_t n = 0;
    for (std::size_t i = 0; i < Msg::kSignalCount; ++i) {
      const std::size_t idx = Msg::kFirstSignal + i;
      if (kSignals[idx].fd_only && !fd) continue;
      out->signals[n].index = static_cast<uint16_t>(idx);
      out->signals[n].value = protocol::get_signal(m, i);
      ++n;
    }
    out->count = n;
  }
};

}  // namespace

protocol::DecodeStatus decode_signals(const LogFrame& frame, DecodedFrame& out) {
  out.count = 0;
  out.message = nullptr;
  if (frame.extended || frame.remote || frame.error) return protocol::DecodeStatus::unknown_id;
  Collect c{&out};
  return protocol::decode_frame(frame.id, std::span<const uint8_t>(frame.data.data(), frame.length), c);
}

const protocol::MessageInfo* find_message_by_name(std::string_view name) {
  for (const protocol::MessageInfo& m : kMessages) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

namespace {

inline std::size_t format_value_inline(uint16_t signal_index, double value, char* out) {
  char* o = out;
  if (signal_index >= kSignals.size() || !std::isfinite(value)) {
    return static_cast<std::size_t>(put_str(o, "nan") - out);
  }
  const ValueFormat& f = tables().formats[signal_index];
  switch (f.kind) {
    case ValueFormat::integer:
      o = put_int(o, static_cast<int64_t>(value));
      break;
    case ValueFormat::decimal: {
      const double x = (value - f.offset) * f.inv_scale;  // exact to well under 0.5 (spec rule)
      const auto raw = static_cast<int64_t>(x < 0.0 ? x - 0.5 : x + 0.5);
      const int64_t n = raw * f.mul + f.add;
      const uint64_t mag = n < 0 ? 0u - static_cast<uint64_t>(n) : static_cast<uint64_t>(n);
      if (n < 0) *o++ = '-';
      o = put_decimal(o, mag, f.decimals);
      break;
    }
    case ValueFormat::floating: {
      const auto r = std::to_chars(o, o + 32, static_cast<float>(value));
      o = r.ptr;
      break;
    }
  }
  return static_cast<std::size_t>(o - out);
}

}  // namespace

std::size_t format_value(uint16_t signal_index, double value, char* out) {
  return format_value_inline(signal_index, value, out);
}

std::string_view enum_label(uint16_t signal_index, double value) {
  if (signal_index >= kSignals.size() || !(value >= 0.0) || value >= 32.0) return {};
  return tables().labels[signal_index][static_cast<std::size_t>(value)];
}

std::size_t format_time(uint64_t timestamp_ns, char* out) {
  char* o = put_uint(out, timestamp_ns / 1'000'000'000u);
  *o++ = '.';
  auto ns = static_cast<uint32_t>(timestamp_ns % 1'000'000'000u);
  int digits = 9;
  if (ns % 1000u == 0) {
    ns /= 1000u;
    digits = 6;
  }
  for (int d = digits - 1; d >= 0; --d) {
    o[d] = static_cast<char>('0' + ns % 10u);
    ns /= 10u;
  }
  return static_cast<std::size_t>(o + digits - out);
}

std::size_t TimeFormatter::format(uint64_t timestamp_ns, char* out) {
  const uint64_t secs = timestamp_ns / 1'000'000'000u;
  if (secs != secs_) {
    secs_ = secs;
    char* e = put_uint(text_, secs);
    *e++ = '.';
    length_ = static_cast<std::size_t>(e - text_);
  }
  std::memcpy(out, text_, length_);
  char* o = out + length_;
  auto ns = static_cast<uint32_t>(timestamp_ns % 1'000'000'000u);
  if (ns % 1000u == 0) {  // microseconds: 6 digits, two at a time
    uint32_t us = ns / 1000u;
    std::memcpy(o + 4, &kDigitPairs[2 * (us % 100u)], 2);
    us /= 100u;
    std::memcpy(o + 2, &kDigitPairs[2 * (us % 100u)], 2);
    us /= 100u;
    std::memcpy(o, &kDigitPairs[2 * us], 2);
    return length_ + 6;
  }
  for (int d = 8; d >= 0; --d) {
    o[d] = static_cast<char>('0' + ns % 10u);
    ns /= 10u;
  }
  return length_ + 9;
}

// ---- CSV ----

void CsvSink::begin() {
  out_.write("time,iface,id,node,message,signal,value,unit,label\n");
}

void CsvSink::frame(const LogFrame& f, const DecodedFrame& d) {
  // The columns every row of this frame shares, once (at most ~90 bytes: a 31-character
  // interface quoted, an extended id, the longest message name).
  char prefix[192];
  char* p = prefix;
  p += time_.format(f.timestamp_ns, p);
  *p++ = ',';
  p = put_csv_field(p, f.interface_name());
  *p++ = ',';
  p = put_hex_id(p, f);
  *p++ = ',';
  p = put_uint(p, d.node);
  *p++ = ',';
  p = put_str(p, d.message->name);
  *p++ = ',';
  const auto prefix_len = static_cast<std::size_t>(p - prefix);
  const Tables& t = tables();
  // One reservation for the frame's rows; the fixed-size copies below (a few vector moves, no
  // call) may write past a row's end into the reserved room, which the next row overwrites.
  constexpr std::size_t kRowRoom = 64 + 32 + 32 + 32 + 1;
  char* o = out_.reserve(d.count * (prefix_len + kRowRoom) + sizeof prefix + 64);
  char* const start = o;
  const bool short_prefix = prefix_len <= 64;
  for (const DecodedSignal& s : d.view()) {
    const Tables::RowText& rt = t.row[s.index];
    if (short_prefix) {
      std::memcpy(o, prefix, 64);
    } else {
      std::memcpy(o, prefix, sizeof prefix);
    }
    o += prefix_len;
    if (rt.name_length <= 32) {
      std::memcpy(o, rt.name.data(), 32);
    } else {
      std::memcpy(o, rt.name.data(), 64);
    }
    o += rt.name_length;
    o += format_value_inline(s.index, s.value, o);
    if (rt.unit_length <= 16) {
      std::memcpy(o, rt.unit.data(), 16);
    } else {
      std::memcpy(o, rt.unit.data(), 32);
    }
    o += rt.unit_length;
    if (rt.is_enum) o = put_str(o, enum_label(s.index, s.value));
    *o++ = '\n';
  }
  out_.commit(static_cast<std::size_t>(o - start));
}

// ---- JSON ----

void JsonSink::begin() {
  if (!lines_) out_.write("[\n");
}

void JsonSink::frame(const LogFrame& f, const DecodedFrame& d) {
  char* o = out_.reserve(256 + kMaxSignalsPerMessage * 160);
  char* const start = o;
  if (!lines_ && !first_) o = put_str(o, ",\n");
  first_ = false;
  o = put_str(o, "{\"t\":");
  o += time_.format(f.timestamp_ns, o);
  o = put_str(o, ",\"iface\":");
  o = put_json_string(o, f.interface_name());
  o = put_str(o, ",\"id\":");
  o = put_uint(o, f.id);
  o = put_str(o, ",\"node\":");
  o = put_uint(o, d.node);
  o = put_str(o, ",\"message\":\"");
  o = put_str(o, d.message->name);
  o = put_str(o, d.fd_layout ? "\",\"fd\":true,\"signals\":[" : "\",\"fd\":false,\"signals\":[");
  bool first = true;
  for (const DecodedSignal& s : d.view()) {
    const SignalInfo& info = kSignals[s.index];
    if (!first) *o++ = ',';
    first = false;
    o = put_str(o, "{\"name\":\"");
    o = put_str(o, info.name);
    o = put_str(o, "\",\"value\":");
    o += format_value(s.index, s.value, o);
    o = put_str(o, ",\"unit\":\"");
    o = put_str(o, info.unit);
    *o++ = '"';
    if (info.type == SignalType::enumeration) {
      o = put_str(o, ",\"label\":\"");
      o = put_str(o, enum_label(s.index, s.value));
      *o++ = '"';
    }
    *o++ = '}';
  }
  o = put_str(o, "]}");
  if (lines_) *o++ = '\n';
  out_.commit(static_cast<std::size_t>(o - start));
}

void JsonSink::end() {
  if (!lines_) out_.write(first_ ? "]\n" : "\n]\n");
}

// ---- the decode loop ----

namespace {

// The reading side of run_decode: lines in, selected and decoded frames out, errors counted.
class FrameDecoder {
 public:
  FrameDecoder(LogReader& reader, const DecodeOptions& options, DecodeSummary& sum,
               const std::function<void(const LogError&)>& on_error,
               const std::function<void(const LogReader&)>& on_progress)
      : reader_(reader), options_(options), sum_(sum), on_error_(on_error), on_progress_(on_progress),
        from_ns_(options.from_s ? static_cast<int64_t>(std::llround(*options.from_s * 1e9)) : INT64_MIN),
        to_ns_(options.to_s ? static_cast<int64_t>(std::llround(*options.to_s * 1e9)) : INT64_MAX) {}

  // The next decoded frame; false at the end of the log or when strict mode stops.
  bool next(LogFrame& frame, DecodedFrame& decoded) {
    for (;;) {
      const ReadStatus st = reader_.next(frame);
      if (st == ReadStatus::end) return false;
      if (on_progress_ && reader_.line_number() >= next_progress_) {
        next_progress_ = reader_.line_number() + (1u << 16);
        on_progress_(reader_);
      }
      if (st == ReadStatus::error) {
        if (on_error_) on_error_(reader_.error());
        if (options_.strict) {
          sum_.stopped = true;
          return false;
        }
        if (!reader_.error().frame_valid) continue;
      }
      if (!have_t0_) {
        have_t0_ = true;
        t0_ = frame.timestamp_ns;
      }
      if (frame.error) {
        ++sum_.error_frames;
        continue;
      }
      const int64_t rel = static_cast<int64_t>(frame.timestamp_ns - t0_);
      if (rel < from_ns_ || rel > to_ns_) continue;
      if (options_.node && (frame.extended || protocol::node_of(frame.id) != *options_.node)) continue;
      if (options_.message != nullptr &&
          (frame.extended || protocol::function_of(frame.id) != options_.message->function)) {
        continue;
      }
      ++sum_.selected;
      const protocol::DecodeStatus ds = decode_signals(frame, decoded);
      if (ds == protocol::DecodeStatus::ok) {
        ++sum_.decoded;
        ++sum_.per_function[decoded.message->function];
        sum_.signals += decoded.count;
        return true;
      }
      report(frame, ds);
      if (options_.strict) {
        sum_.stopped = true;
        return false;
      }
    }
  }

  void finish() {
    if (on_progress_) on_progress_(reader_);
    sum_.lines = reader_.line_number();
    sum_.frames = reader_.frames();
    for (std::size_t k = 0; k < kErrorKindCount; ++k) sum_.errors.by_kind[k] += reader_.error_counts().by_kind[k];
  }

 private:
  void report(const LogFrame& frame, protocol::DecodeStatus ds) {
    const DecodeRejection r =
        decode_rejection(ds, frame.extended ? "extended identifier (the protocol uses 11-bit identifiers)"
                             : frame.remote ? "remote request (the protocol defines none)"
                                            : "no protocol message with this function code and node");
    const ErrorKind kind = r.kind;
    const char* why = r.why;
    const protocol::MessageInfo* m =
        frame.extended ? nullptr : tables().by_function[protocol::function_of(frame.id)];
    const std::string_view name = m != nullptr ? m->name : std::string_view{};
    std::snprintf(message_, sizeof message_, "id 0x%X%s%.*s, %u bytes: %s",
                  static_cast<unsigned>(frame.id), m != nullptr ? " " : "",
                  static_cast<int>(name.size()), name.data(), static_cast<unsigned>(frame.length), why);
    sum_.errors.add(kind);
    if (on_error_) on_error_(LogError{reader_.line_number(), kind, message_, 0, true});
  }

  LogReader& reader_;
  const DecodeOptions& options_;
  DecodeSummary& sum_;
  const std::function<void(const LogError&)>& on_error_;
  const std::function<void(const LogReader&)>& on_progress_;
  int64_t from_ns_;
  int64_t to_ns_;
  bool have_t0_ = false;
  uint64_t t0_ = 0;
  uint64_t next_progress_ = 1u << 16;
  char message_[160] = {};
};

// Two threads: this one reads, parses and decodes into a ring of batches, the other formats
// them into the sink in order. Errors and progress stay on this thread, in line order.
void run_pipelined(FrameDecoder& decoder, SignalSink& sink) {
  constexpr std::size_t kBatch = 256;
  constexpr std::size_t kSlots = 4;
  struct Batch {
    std::array<LogFrame, kBatch> frames;
    std::array<DecodedFrame, kBatch> decoded;
    std::size_t count = 0;
    bool last = false;
  };
  const std::unique_ptr<Batch[]> ring(new Batch[kSlots]);
  std::mutex mutex;
  std::condition_variable changed;
  std::size_t produced = 0;
  std::size_t consumed = 0;
  std::thread writer([&] {
    sink.begin();
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return produced > consumed; });
      Batch& b = ring[consumed % kSlots];
      lock.unlock();
      for (std::size_t i = 0; i < b.count; ++i) sink.frame(b.frames[i], b.decoded[i]);
      const bool last = b.last;
      lock.lock();
      ++consumed;
      changed.notify_all();
      if (last) break;
    }
    sink.end();
  });
  for (;;) {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return produced - consumed < kSlots; });
    Batch& b = ring[produced % kSlots];
    lock.unlock();
    b.count = 0;
    while (b.count < kBatch && decoder.next(b.frames[b.count], b.decoded[b.count])) ++b.count;
    b.last = b.count < kBatch;
    const bool last = b.last;
    lock.lock();
    ++produced;
    changed.notify_all();
    if (last) break;
  }
  writer.join();
}

}  // namespace

DecodeSummary run_decode(LogReader& reader, const DecodeOptions& options, SignalSink& sink,
                         const std::function<void(const LogError&)>& on_error,
                         const std::function<void(const LogReader&)>& on_progress) {
  DecodeSummary sum;
  FrameDecoder decoder(reader, options, sum, on_error, on_progress);
  bool done = false;
  if (options.threads > 1) {
    try {
      run_pipelined(decoder, sink);
      done = true;
    } catch (const std::system_error&) {
      // no second thread to be had: decode on this one (nothing was read yet)
    }
  }
  if (!done) {
    LogFrame frame;
    DecodedFrame decoded;
    sink.begin();
    while (decoder.next(frame, decoded)) sink.frame(frame, decoded);
    sink.end();
  }
  decoder.finish();
  return sum;
}


DecodeRejection decode_rejection(protocol::DecodeStatus status, const char* unknown) {
  switch (status) {
    case protocol::DecodeStatus::wrong_length:
      return {ErrorKind::wrong_length, "length is neither the message's classic nor its FD length"};
    case protocol::DecodeStatus::out_of_range:
      return {ErrorKind::out_of_range, "a signal's raw value is outside its limits"};
    case protocol::DecodeStatus::bad_enum:
      return {ErrorKind::bad_enum, "an enum signal holds an undefined value"};
    default:
      break;
  }
  return {ErrorKind::unknown_id, unknown};
}

}  // namespace tjc::can_log
