// Decoding through the generated codec, and the CSV / JSON writers (hand-rolled formatting into a
// big output buffer: no per-frame allocation).
#include "can_replay/signal_decode.hpp"

#include <charconv>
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

std::size_t format_value(uint16_t signal_index, double value, char* out) {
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
      // All digits, then the decimal point put in place (no division by a variable power of 10).
      char digits[24];
      char* const dend = put_uint(digits + f.decimals, mag);  // leave room for leading zeros
      auto len = static_cast<int>(dend - (digits + f.decimals));
      char* dstart = digits + f.decimals;
      const int d = f.decimals;
      while (len <= d) {  // 5 with 3 decimals -> 0005 -> 0.005
        *--dstart = '0';
        ++len;
      }
      const int int_len = len - d;
      std::memcpy(o, dstart, static_cast<std::size_t>(int_len));
      o += int_len;
      int frac_len = d;
      while (frac_len > 0 && dstart[int_len + frac_len - 1] == '0') --frac_len;
      if (frac_len > 0) {
        *o++ = '.';
        std::memcpy(o, dstart + int_len, static_cast<std::size_t>(frac_len));
        o += frac_len;
      }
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
  int digits = 9;
  if (ns % 1000u == 0) {
    ns /= 1000u;
    digits = 6;
  }
  for (int d = digits - 1; d >= 0; --d) {
    o[d] = static_cast<char>('0' + ns % 10u);
    ns /= 10u;
  }
  return length_ + static_cast<std::size_t>(digits);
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
  for (const DecodedSignal& s : d.view()) {
    const Tables::RowText& rt = t.row[s.index];
    char* o = out_.reserve(sizeof prefix + 64 + 40 + 32 + 40);
    char* const start = o;
    std::memcpy(o, prefix, sizeof prefix);  // fixed sizes: a few vector moves, no call
    o += prefix_len;
    std::memcpy(o, rt.name.data(), 64);
    o += rt.name_length;
    o += format_value(s.index, s.value, o);
    std::memcpy(o, rt.unit.data(), 32);
    o += rt.unit_length;
    if (kSignals[s.index].type == SignalType::enumeration) o = put_str(o, enum_label(s.index, s.value));
    *o++ = '\n';
    out_.commit(static_cast<std::size_t>(o - start));
  }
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

DecodeSummary run_decode(LogReader& reader, const DecodeOptions& options, SignalSink& sink,
                         const std::function<void(const LogError&)>& on_error,
                         const std::function<void(const LogReader&)>& on_progress) {
  DecodeSummary sum;
  LogFrame frame;
  DecodedFrame decoded;
  bool have_t0 = false;
  uint64_t t0 = 0;
  const auto from_ns = options.from_s ? static_cast<int64_t>(std::llround(*options.from_s * 1e9)) : INT64_MIN;
  const auto to_ns = options.to_s ? static_cast<int64_t>(std::llround(*options.to_s * 1e9)) : INT64_MAX;
  char message[160];
  uint64_t next_progress = 1u << 16;

  sink.begin();
  for (;;) {
    const ReadStatus st = reader.next(frame);
    if (st == ReadStatus::end) break;
    if (on_progress && reader.line_number() >= next_progress) {
      next_progress = reader.line_number() + (1u << 16);
      on_progress(reader);
    }
    if (st == ReadStatus::error) {
      if (on_error) on_error(reader.error());
      if (options.strict) {
        sum.stopped = true;
        break;
      }
      if (!reader.error().frame_valid) continue;
    }
    if (!have_t0) {
      have_t0 = true;
      t0 = frame.timestamp_ns;
    }
    if (frame.error) {
      ++sum.error_frames;
      continue;
    }
    const int64_t rel = static_cast<int64_t>(frame.timestamp_ns - t0);
    if (rel < from_ns || rel > to_ns) continue;
    if (options.node && (frame.extended || protocol::node_of(frame.id) != *options.node)) continue;
    if (options.message != nullptr &&
        (frame.extended || protocol::function_of(frame.id) != options.message->function)) {
      continue;
    }
    ++sum.selected;
    const protocol::DecodeStatus ds = decode_signals(frame, decoded);
    if (ds == protocol::DecodeStatus::ok) {
      ++sum.decoded;
      ++sum.per_function[decoded.message->function];
      sum.signals += decoded.count;
      sink.frame(frame, decoded);
      continue;
    }
    ErrorKind kind = ErrorKind::unknown_id;
    const char* why = "no protocol message with this function code and node";
    switch (ds) {
      case protocol::DecodeStatus::wrong_length:
        kind = ErrorKind::wrong_length;
        why = "length is neither the message's classic nor its FD length";
        break;
      case protocol::DecodeStatus::out_of_range:
        kind = ErrorKind::out_of_range;
        why = "a signal's raw value is outside its limits";
        break;
      case protocol::DecodeStatus::bad_enum:
        kind = ErrorKind::bad_enum;
        why = "an enum signal holds an undefined value";
        break;
      default:
        if (frame.extended) why = "extended identifier (the protocol uses 11-bit identifiers)";
        if (frame.remote) why = "remote request (the protocol defines none)";
        break;
    }
    const protocol::MessageInfo* m =
        frame.extended ? nullptr : tables().by_function[protocol::function_of(frame.id)];
    const std::string_view name = m != nullptr ? m->name : std::string_view{};
    std::snprintf(message, sizeof message, "id 0x%X%s%.*s, %u bytes: %s",
                  static_cast<unsigned>(frame.id), m != nullptr ? " " : "",
                  static_cast<int>(name.size()), name.data(), static_cast<unsigned>(frame.length), why);
    sum.errors.add(kind);
    if (on_error) on_error(LogError{reader.line_number(), kind, message, 0, true});
    if (options.strict) {
      sum.stopped = true;
      break;
    }
  }
  sink.end();
  if (on_progress) on_progress(reader);
  sum.lines = reader.line_number();
  sum.frames = reader.frames();
  for (std::size_t k = 0; k < kErrorKindCount; ++k) sum.errors.by_kind[k] += reader.error_counts().by_kind[k];
  return sum;
}

}  // namespace tjc::can_log
