// The formatter: signal values, times and names as text (signal_format.hpp).
#include "signal_format.hpp"

#include <cmath>

#include "can_replay/signal_decode.hpp"

namespace tjc::can_log {

namespace text {

namespace {

using protocol::kSignals;
using protocol::SignalInfo;
using protocol::SignalType;

bool as_scaled_integer(double x, int d, int64_t& out) {
  const double k = x * static_cast<double>(kPow10Table[static_cast<std::size_t>(d)]);
  const double r = std::round(k);
  if (std::fabs(k - r) > 1e-9 * (std::fabs(k) > 1.0 ? std::fabs(k) : 1.0)) return false;
  out = static_cast<int64_t>(r);
  return true;
}

// Integers as integers; scaled signals whose scale and offset are short decimals as the exact
// decimal of raw * scale + offset (printed with 3, 6 or 9 decimals, the next at or above the
// scale's: the trailing zeros are dropped again, and put_decimal takes three at a time from a
// table); the rest as floats.
ValueFormat value_format(const SignalInfo& s) {
  ValueFormat f;
  if (s.type == SignalType::float32) {
    f.kind = ValueFormat::floating;
    return f;
  }
  if (s.type != SignalType::scaled && s.scale == 1.0 && s.offset == 0.0) return f;
  f.kind = ValueFormat::floating;  // when the scale is no short decimal
  for (int d = 0; d <= 9; ++d) {
    int64_t mul = 0;
    int64_t add = 0;
    if (as_scaled_integer(s.scale, d, mul) && as_scaled_integer(s.offset, d, add)) {
      const int printed = d <= 3 ? 3 : d <= 6 ? 6 : 9;  // what put_decimal takes
      const auto widen = static_cast<int64_t>(kPow10Table[static_cast<std::size_t>(printed - d)]);
      f.kind = ValueFormat::decimal;
      f.decimals = static_cast<uint8_t>(printed);
      f.mul = mul * widen;
      f.add = add * widen;
      f.offset = s.offset;
      f.inv_scale = 1.0 / s.scale;
      break;
    }
  }
  return f;
}

}  // namespace

Tables::Tables() {
  for (const protocol::MessageInfo& m : protocol::kMessages) {
    by_function[m.function] = &m;
    message_name[m.function].assign(std::string(m.name).append(","));
  }
  for (std::size_t i = 0; i < kSignals.size(); ++i) {
    const SignalInfo& s = kSignals[i];
    formats[i] = value_format(s);
    signal_name[i].assign(std::string(s.name).append(","));
    is_enum[i] = s.type == SignalType::enumeration;
    labels[i].fill(std::string_view{});
    if (s.type == SignalType::enumeration) {
      for (const protocol::EnumValueInfo& v : protocol::kEnumValues) {
        if (v.enum_name == s.enum_name && v.value < 32) labels[i][v.value] = v.name;
      }
    }
    const std::size_t tails = s.type == SignalType::enumeration ? row_tail[i].size() : 1;
    for (std::size_t v = 0; v < tails; ++v) {
      SlotText& tail = row_tail[i][v];
      tail.assign(std::string(",").append(s.unit).append(",").append(labels[i][v]).append("\n"));
      const std::size_t row = signal_name[i].text.size() + tail.text.size();
      if (row > longest_row_text) longest_row_text = row;
      const std::size_t room = signal_name[i].room() + tail.room();
      if (room > longest_row_room) longest_row_room = room;
    }
  }
}

void put_csv_interface(Appender& out, std::string_view name) {
  bool plain = true;  // a loop over the few characters: no library call per frame
  for (const char c : name) plain &= c != ',' && c != '"' && c != '\\';
  if (plain) {
    out.put(name);
    return;
  }
  out.put('"');
  for (const char c : name) {
    if (c == '"') out.put('"');
    out.put(c);
  }
  out.put('"');
}

void put_json_string(Appender& out, std::string_view s) {
  out.put('"');
  for (const char c : s) {
    if (c == '"' || c == '\\') out.put('\\');
    out.put(c);
  }
  out.put('"');
}

}  // namespace text

std::size_t format_value(uint16_t signal_index, double value, char* out) {
  text::Appender a(out, out + text::kMaxValueText);
  text::put_value(a, text::tables(), signal_index, value);
  return static_cast<std::size_t>(a.pos() - out);
}

std::string_view enum_label(uint16_t signal_index, double value) {
  if (signal_index >= protocol::kSignals.size()) return {};
  return text::tables().labels[signal_index][text::Tables::label_slot(value)];
}

namespace {

// The fraction of a second: 6 digits when the time is whole microseconds, else 9 (as candump).
void put_fraction(text::Appender& out, uint32_t ns) {
  if (ns % 1000u == 0) {  // (candump's own times)
    out.put_zero_padded(ns / 1000u, 6);
  } else {
    out.put_zero_padded(ns, 9);
  }
}

}  // namespace

std::size_t format_time(uint64_t timestamp_ns, char* out) {
  text::Appender a(out, out + 40);
  a.put_number(timestamp_ns / 1'000'000'000u);
  a.put('.');
  put_fraction(a, static_cast<uint32_t>(timestamp_ns % 1'000'000'000u));
  return static_cast<std::size_t>(a.pos() - out);
}

std::size_t TimeFormatter::format(uint64_t timestamp_ns, char* out) {
  uint64_t ns = timestamp_ns - second_ns_;  // within the last call's second: no division
  if (timestamp_ns < second_ns_ || ns >= 1'000'000'000u || length_ == 0) {
    const uint64_t secs = timestamp_ns / 1'000'000'000u;
    second_ns_ = secs * 1'000'000'000u;
    ns = timestamp_ns - second_ns_;
    text_.fill(',');  // copied past the text: what a wide CSV row holds there until written
    text::Appender s(text_.data(), text_.data() + text_.size());
    s.put_number(secs);
    s.put('.');
    length_ = static_cast<std::size_t>(s.pos() - text_.data());
  }
  text::Appender a(out, out + 40);
  a.put_head(text_, length_);  // all of text_ (24 of the 40 bytes), then the fraction after "s."
  put_fraction(a, static_cast<uint32_t>(ns));
  return static_cast<std::size_t>(a.pos() - out);
}

}  // namespace tjc::can_log
