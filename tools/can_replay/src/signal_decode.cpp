// Decoding through the generated codec, and the CSV / JSON writers (hand-rolled formatting into a
// big output buffer: no per-frame allocation).
#include "can_replay/signal_decode.hpp"

#include <bit>
#include <charconv>
#include <condition_variable>
#include <initializer_list>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "word_ops.hpp"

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

using word::kOnes;
using word::kPow10;
using word::store8;

bool as_scaled_integer(double x, int d, int64_t& out) {
  const double k = x * static_cast<double>(kPow10[d]);
  const double r = std::round(k);
  if (std::fabs(k - r) > 1e-9 * (std::fabs(k) > 1.0 ? std::fabs(k) : 1.0)) return false;
  out = static_cast<int64_t>(r);
  return true;
}

// Text padded to a fixed size, so that a row is built from fixed-size copies (a few vector
// moves) instead of library calls for a few bytes each.
template <std::size_t N>
struct Padded {
  std::array<char, N> text{};
  uint8_t length = 0;

  Padded() = default;
  // The parts must fit (spec_texts_fit checks every use).
  Padded(std::initializer_list<std::string_view> parts) {
    for (const std::string_view part : parts) {
      if (part.empty()) continue;  // may have no data pointer at all
      std::memcpy(text.data() + length, part.data(), part.size());
      length = static_cast<uint8_t>(length + part.size());
    }
  }
  std::string_view view() const { return {text.data(), length}; }
};

// The padded texts below hold every name of the spec (checked here when the spec changes).
constexpr bool spec_texts_fit() {
  for (const protocol::MessageInfo& m : kMessages) {
    if (m.name.size() + 1 > 32) return false;
  }
  for (const protocol::EnumValueInfo& e : protocol::kEnumValues) {
    if (e.name.size() > 32) return false;
  }
  for (const SignalInfo& s : kSignals) {
    if (s.name.size() + 1 > 64 || s.unit.size() + 3 > 64) return false;
    for (const protocol::EnumValueInfo& e : protocol::kEnumValues) {
      if (e.enum_name == s.enum_name && s.unit.size() + e.name.size() + 3 > 64) return false;
    }
  }
  return true;
}
static_assert(spec_texts_fit(), "a name in the protocol spec is longer than the CSV tables' padding");

constexpr std::size_t count_enum_signals() {
  std::size_t n = 0;
  for (const SignalInfo& s : kSignals) n += s.type == SignalType::enumeration ? 1 : 0;
  return n;
}

struct Tables {
  std::array<ValueFormat, kSignals.size()> formats{};
  std::array<const protocol::MessageInfo*, protocol::kFunctionCount> by_function{};
  std::array<Padded<32>, protocol::kFunctionCount> message_name{};  // "name,"
  // Enum value names by signal and value (no_label where the signal has none).
  std::array<Padded<32>, protocol::kEnumValues.size()> label_text{};
  Padded<32> no_label;
  std::array<std::array<const Padded<32>*, 32>, kSignals.size()> labels{};
  // What follows the value in a CSV row, ",unit,label\n": one per signal, and for an enum signal
  // one per value (the last for values without a name and past 31).
  std::array<Padded<64>, kSignals.size()> plain_tail{};
  std::array<std::array<Padded<64>, 33>, count_enum_signals()> enum_tails{};
  struct RowText {
    Padded<64> name;  // "name,"
    const Padded<64>* tails = nullptr;
    bool is_enum = false;
  };
  std::array<RowText, kSignals.size()> row{};

  Tables() {
    for (const protocol::MessageInfo& m : kMessages) {
      by_function[m.function] = &m;
      message_name[m.function] = Padded<32>({m.name, ","});
    }
    for (std::size_t e = 0; e < protocol::kEnumValues.size(); ++e) {
      label_text[e] = Padded<32>({protocol::kEnumValues[e].name});
    }
    std::size_t enum_signals = 0;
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
            // Fewer than three decimals are printed as three (the zeros are dropped again):
            // put_decimal's fraction table then serves them.
            const auto widen = static_cast<int64_t>(d < 3 ? kPow10[3 - d] : 1);
            f.kind = ValueFormat::decimal;
            f.decimals = static_cast<uint8_t>(d < 3 ? 3 : d);
            f.mul = mul * widen;
            f.add = add * widen;
            f.offset = s.offset;
            f.inv_scale = 1.0 / s.scale;
            break;
          }
        }
      }
      formats[i] = f;
      row[i].name = Padded<64>({s.name, ","});
      row[i].is_enum = s.type == SignalType::enumeration;
      labels[i].fill(&no_label);
      plain_tail[i] = Padded<64>({",", s.unit, ",\n"});
      row[i].tails = &plain_tail[i];
      if (s.type == SignalType::enumeration) {
        for (std::size_t e = 0; e < protocol::kEnumValues.size(); ++e) {
          const protocol::EnumValueInfo& v = protocol::kEnumValues[e];
          if (v.enum_name == s.enum_name && v.value < 32) labels[i][v.value] = &label_text[e];
        }
        std::array<Padded<64>, 33>& tails = enum_tails[enum_signals++];
        for (std::size_t v = 0; v < tails.size(); ++v) {
          const std::string_view label = v < 32 ? labels[i][v]->view() : std::string_view{};
          tails[v] = Padded<64>({",", s.unit, ",", label, "\n"});
        }
        row[i].tails = tails.data();
      }
    }
  }
  Tables(const Tables&) = delete;  // labels and tails point into the object
  Tables& operator=(const Tables&) = delete;

  // An enum value's slot in labels and in an enum signal's tails (32: none).
  static unsigned label_slot(double value) {
    return value >= 0.0 && value < 32.0 ? static_cast<unsigned>(value) : 32;
  }
  // The label of an enum signal's value (no_label when none).
  const Padded<32>& label(uint16_t signal_index, double value) const {
    const unsigned slot = label_slot(value);
    return signal_index >= kSignals.size() || slot == 32 ? no_label : *labels[signal_index][slot];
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

// The 8 decimal digits of v < 10^8, leading zeros included, as byte values 0..9 with the first
// digit in the low byte: split into halves, pairs and digits in parallel lanes of one word
// (multiplications by reciprocals, exact for these ranges), without a loop or a branch.
inline uint64_t digits8(uint32_t v) {
  const uint64_t halves = (v / 10000u) | (uint64_t{v % 10000u} << 32);
  const uint64_t hundreds = ((halves * 10486u) >> 20) & 0x0000'007F'0000'007Fu;
  const uint64_t pairs = hundreds | ((halves - hundreds * 100u) << 16);
  const uint64_t tens = ((pairs * 103u) >> 10) & 0x000F'000F'000F'000Fu;
  return tens | ((pairs - tens * 10u) << 8);
}

constexpr uint64_t k1e8 = kPow10[8];

// The helpers below write whole words: up to 8 bytes past the end they return, which the
// caller's next writes replace or its buffer's room absorbs.

// v < 10^8 in all 8 digits.
inline char* put_digits8(char* o, uint64_t v) {
  store8(o, digits8(static_cast<uint32_t>(v)) + kOnes * '0');
  return o + 8;
}

// v < 10^8 without leading zeros: the eight digits of one word, the zeros shifted out (one digit
// kept), so no loop and no branch on the number of digits.
inline char* put_short_uint(char* o, uint64_t v) {
  const uint64_t z = digits8(static_cast<uint32_t>(v));
  const auto lead = static_cast<unsigned>(std::countr_zero(z | (uint64_t{1} << 56))) / 8;
  store8(o, (z + kOnes * '0') >> (8 * lead));
  return o + 8 - lead;
}

char* put_wide_uint(char* o, uint64_t v) {  // v >= 10^8, at most 20 digits
  const uint64_t high = v / k1e8;
  o = high >= k1e8 ? put_digits8(put_short_uint(o, high / k1e8), high % k1e8) : put_short_uint(o, high);
  return put_digits8(o, v % k1e8);
}

// v in decimal; below 100 (most values) from the digit-pair table in one two-byte copy.
inline char* put_uint(char* o, uint64_t v) {
  if (v < 100) {
    std::memcpy(o, &kDigitPairs[2 * v + (v < 10)], 2);
    return o + 1 + (v >= 10);
  }
  return v < k1e8 ? put_short_uint(o, v) : put_wide_uint(o, v);
}

inline char* put_int(char* o, int64_t v) {
  if (v < 0) {
    *o++ = '-';
    return put_uint(o, 0u - static_cast<uint64_t>(v));
  }
  return put_uint(o, static_cast<uint64_t>(v));
}

// The text of each fraction of three decimals, trailing zeros and a bare point dropped: 685 ->
// ".685", 820 -> ".82", 0 -> "".
struct FractionText {
  std::array<char, 4> text{};
  uint8_t length = 0;
};
constexpr std::array<FractionText, 1000> make_fraction_texts() {
  std::array<FractionText, 1000> t{};
  for (int f = 0; f < 1000; ++f) {
    FractionText& e = t[static_cast<std::size_t>(f)];
    e.text = {'.', static_cast<char>('0' + f / 100), static_cast<char>('0' + f / 10 % 10),
              static_cast<char>('0' + f % 10)};
    e.length = f == 0 ? 0 : f % 10 != 0 ? 4 : f % 100 != 0 ? 3 : 2;
  }
  return t;
}
constexpr std::array<FractionText, 1000> kFractionTexts = make_fraction_texts();

// put_decimal for decimals other than three: below 10^8 with up to 7 decimals all eight digits
// come from one word, stored twice (the integer digits with the leading zeros shifted out, then
// the point and the fraction over that copy's tail); wider values divide. The end is then placed
// after the last non-zero digit: no loop and no branch on the digits.
char* put_decimal_digits(char* o, uint64_t mag, unsigned decimals) {
  if (decimals == 0) return put_uint(o, mag);
  uint64_t fraction = 0;  // the last min(decimals, 8) digits, the first in the low byte
  unsigned fraction_digits = 0;
  if (mag < k1e8 && decimals <= 7) {
    const uint64_t z = digits8(static_cast<uint32_t>(mag));
    const auto lead = static_cast<unsigned>(std::countr_zero(z | (uint64_t{1} << (8 * (7 - decimals))))) / 8;
    store8(o, (z + kOnes * '0') >> (8 * lead));
    o += 8 - decimals - lead;
    fraction = z >> (8 * (8 - decimals));
    fraction_digits = decimals;
  } else {
    const uint64_t div = kPow10[decimals];
    const uint64_t fp = mag % div;
    o = put_uint(o, mag / div);
    fraction_digits = decimals < 8 ? decimals : 8;
    fraction = digits8(static_cast<uint32_t>(fp % k1e8)) >> (8 * (8 - fraction_digits));
    if (decimals == 9) o[1] = static_cast<char>('0' + fp / k1e8);  // the ninth digit, in front
  }
  o[0] = '.';
  store8(o + 1 + (decimals - fraction_digits), fraction + kOnes * '0');
  // Trailing zeros: the fraction word's top zero bytes beyond its digits (all when it is 0).
  unsigned zeros = static_cast<unsigned>(std::countl_zero(fraction)) / 8 - (8 - fraction_digits);
  if (decimals == 9 && fraction == 0 && o[1] == '0') ++zeros;
  const unsigned len = decimals - zeros;
  return o + (len == 0 ? 0 : len + 1);
}

// mag / 10^decimals (0..9), trailing zeros and a bare point dropped: 6 -> "0.006" for 3
// decimals, 1500 -> "1.5". Three decimals (the tables print fewer as three) take the fraction's
// text from a table, inline; others are put_decimal_digits' job.
inline char* put_decimal(char* o, uint64_t mag, unsigned decimals) {
  if (decimals != 3) return put_decimal_digits(o, mag, decimals);
  o = put_uint(o, mag / 1000u);
  const FractionText& f = kFractionTexts[mag % 1000u];
  std::memcpy(o, f.text.data(), f.text.size());
  return o + f.length;
}

char* put_str(char* o, std::string_view s) {
  std::memcpy(o, s.data(), s.size());
  return o + s.size();
}

constexpr char kHexUpper[] = "0123456789ABCDEF";

// The last N hex digits of v (N a constant: an unrolled loop).
template <int N>
char* put_hex(char* o, uint32_t v) {
  for (int d = N - 1; d >= 0; --d) *o++ = kHexUpper[(v >> (4 * d)) & 0xFu];
  return o;
}

char* put_hex_id(char* o, const LogFrame& f) {
  *o++ = '0';
  *o++ = 'x';
  return f.extended ? put_hex<8>(o, f.id) : put_hex<3>(o, f.id);
}

// Interface names are blank-free printable ASCII (the parser checks), but may hold ',' '"' '\\'.
bool needs_escape(std::string_view s) {
  for (const char c : s) {
    if (c == ',' || c == '"' || c == '\\') return true;
  }
  return false;
}

// The interface as a CSV field: one fixed-size copy of the name unless it needs quoting.
char* put_csv_interface(char* o, const LogFrame& f) {
  const std::string_view s = f.interface_name();
  if (!needs_escape(s)) {
    std::memcpy(o, f.iface.data(), f.iface.size());
    return o + s.size();
  }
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

inline std::size_t format_value_inline(const Tables& t, uint16_t signal_index, double value, char* out) {
  char* o = out;
  if (signal_index >= kSignals.size() || !std::isfinite(value)) {
    return static_cast<std::size_t>(put_str(o, "nan") - out);
  }
  const ValueFormat& f = t.formats[signal_index];
  switch (f.kind) {
    case ValueFormat::integer:
      o = put_int(o, static_cast<int64_t>(value));
      break;
    case ValueFormat::decimal: {
      const double x = (value - f.offset) * f.inv_scale;  // exact to well under 0.5 (spec rule)
      const auto raw = static_cast<int64_t>(x + std::copysign(0.5, x));
      const int64_t n = raw * f.mul + f.add;
      const uint64_t mag = n < 0 ? 0u - static_cast<uint64_t>(n) : static_cast<uint64_t>(n);
      *o = '-';  // kept only for a negative value: no branch on the sign
      o += n < 0 ? 1 : 0;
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
  return format_value_inline(tables(), signal_index, value, out);
}

std::string_view enum_label(uint16_t signal_index, double value) {
  return tables().label(signal_index, value).view();
}

namespace {

// The fraction of a second: 6 digits when the time is whole microseconds, else 9 (as candump).
inline char* put_fraction(char* o, uint32_t ns) {
  if (ns % 1000u == 0) {
    store8(o, (digits8(ns / 1000u) >> 16) + kOnes * '0');
    return o + 6;
  }
  o[0] = static_cast<char>('0' + ns / 100'000'000u);
  store8(o + 1, digits8(ns % 100'000'000u) + kOnes * '0');
  return o + 9;
}

}  // namespace

std::size_t format_time(uint64_t timestamp_ns, char* out) {
  char* o = put_uint(out, timestamp_ns / 1'000'000'000u);
  *o++ = '.';
  const auto ns = static_cast<uint32_t>(timestamp_ns % 1'000'000'000u);
  return static_cast<std::size_t>(put_fraction(o, ns) - out);
}

std::size_t TimeFormatter::format(uint64_t timestamp_ns, char* out) {
  uint64_t ns = timestamp_ns - second_ns_;  // within the last call's second: no division
  if (timestamp_ns < second_ns_ || ns >= 1'000'000'000u || length_ == 0) {
    const uint64_t secs = timestamp_ns / 1'000'000'000u;
    second_ns_ = secs * 1'000'000'000u;
    ns = timestamp_ns - second_ns_;
    char* e = put_uint(text_, secs);
    *e++ = '.';
    length_ = static_cast<std::size_t>(e - text_);
  }
  std::memcpy(out, text_, sizeof text_);  // fixed size: no library call
  return static_cast<std::size_t>(put_fraction(out + length_, static_cast<uint32_t>(ns)) - out);
}

// ---- CSV ----

void CsvSink::begin() {
  out_.write("time,iface,id,node,message,signal,value,unit,label\n");
}

void CsvSink::frame(const LogFrame& f, const DecodedFrame& d) {
  const Tables& t = tables();
  // The columns every row of this frame shares, once (at most ~135 bytes: a 31-character
  // interface quoted, an extended id, the message name's padded copy).
  char prefix[192];
  char* p = prefix;
  p += time_.format(f.timestamp_ns, p);
  *p++ = ',';
  p = put_csv_interface(p, f);
  *p++ = ',';
  p = put_hex_id(p, f);
  *p++ = ',';
  p = put_uint(p, d.node);
  *p++ = ',';
  const Padded<32>& message = t.message_name[d.message->function];
  std::memcpy(p, message.text.data(), message.text.size());
  p += message.length;
  const auto prefix_len = static_cast<std::size_t>(p - prefix);
  // One reservation for the frame's rows; the fixed-size copies below (a few vector moves, no
  // call) may write past a row's end into the reserved room, which the next row overwrites.
  constexpr std::size_t kRowRoom = 64 + 40 + 64;  // name copy, the value's words, tail copy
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
    if (rt.name.length <= 32) {
      std::memcpy(o, rt.name.text.data(), 32);
    } else {
      std::memcpy(o, rt.name.text.data(), 64);
    }
    o += rt.name.length;
    o += format_value_inline(t, s.index, s.value, o);
    const Padded<64>& tail = rt.tails[rt.is_enum ? Tables::label_slot(s.value) : 0];
    if (tail.length <= 32) {
      std::memcpy(o, tail.text.data(), 32);
    } else {
      std::memcpy(o, tail.text.data(), 64);
    }
    o += tail.length;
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
