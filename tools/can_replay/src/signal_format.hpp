// Text of decoded signals (the formatter between the decoder and the CSV / JSON sinks): an
// appender over room reserved in the output buffer, std::to_chars for every number, and the
// per-signal tables (value format, CSV row texts, enum labels) built once from the codec's.
#pragma once

#include <array>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "can_replay/candump_format.hpp"
#include "protocol/protocol.hpp"

namespace tjc::can_log::text {

// Appends text at a position in room the caller reserved (OutputBuffer::reserve): the caller
// reserves for the longest text it appends, so the appends check nothing; numbers go through
// std::to_chars, bounded by the end of that room.
class Appender {
 public:
  Appender(char* begin, char* end) : pos_(begin), end_(end) {}

  char* pos() const { return pos_; }
  // Counts `n` bytes a formatter wrote at pos() itself (TimeFormatter, with its own bound).
  void put_number_text(std::size_t n) { pos_ += n; }
  void put(char c) { *pos_++ = c; }
  void put(std::string_view s) {
    if (!s.empty()) std::memcpy(pos_, s.data(), s.size());
    pos_ += s.size();
  }
  template <class T>
  void put_number(T v) {
    pos_ = std::to_chars(pos_, end_, v).ptr;
  }
  // v in exactly `width` decimal digits, leading zeros kept (v < 10^width).
  void put_zero_padded(uint64_t v, int width) {
    for (int i = width - 1; i >= 0; --i) {
      pos_[i] = static_cast<char>('0' + v % 10);
      v /= 10;
    }
    pos_ += width;
  }
  // The last `digits` hex digits of v, upper case.
  void put_hex(uint32_t v, int digits) {
    constexpr char kHex[] = "0123456789ABCDEF";
    for (int i = digits - 1; i >= 0; --i) {
      pos_[i] = kHex[v & 0xFu];
      v >>= 4;
    }
    pos_ += digits;
  }

 private:
  char* pos_;
  char* end_;
};

// How a signal's value is written.
struct ValueFormat {
  enum Kind : uint8_t { integer, decimal, floating } kind = integer;
  uint8_t decimals = 0;  // decimal: value = (raw * mul + add) / 10^decimals
  int64_t mul = 1;
  int64_t add = 0;
  double offset = 0.0;  // raw = (value - offset) * inv_scale, rounded
  double inv_scale = 1.0;
};

// The per-signal texts of the spec, built once (tables()).
struct Tables {
  std::array<ValueFormat, protocol::kSignals.size()> formats{};
  std::array<const protocol::MessageInfo*, protocol::kFunctionCount> by_function{};
  std::array<std::string, protocol::kFunctionCount> message_name{};  // "name,"
  std::array<std::string, protocol::kSignals.size()> signal_name{};  // "name,"
  // What follows the value in a CSV row, ",unit,label\n": for an enum signal one per value
  // (the last for values without a name and past 31), else one.
  std::array<std::array<std::string, 33>, protocol::kSignals.size()> row_tail{};
  std::array<std::array<std::string_view, 33>, protocol::kSignals.size()> labels{};
  std::size_t longest_row_text = 0;  // the longest signal_name + row_tail

  Tables();
  Tables(const Tables&) = delete;  // labels point into the enum value table
  Tables& operator=(const Tables&) = delete;

  // An enum value's slot in labels and row_tail (32: none).
  static unsigned label_slot(double value) {
    return value >= 0.0 && value < 32.0 ? static_cast<unsigned>(value) : 32;
  }
  std::string_view tail(uint16_t signal_index, double value) const {
    const bool is_enum =
        protocol::kSignals[signal_index].type == protocol::SignalType::enumeration;
    return row_tail[signal_index][is_enum ? label_slot(value) : 0];
  }
};

const Tables& tables();

// The longest value text: a float's shortest form ("-1.2345678e-38", 15) or an int64 (20).
inline constexpr std::size_t kMaxValueText = 32;

// The value's text (format_value's).
void put_value(Appender& out, const Tables& t, uint16_t signal_index, double value);

// The interface as a CSV field (quoted when it holds ',' '"' or '\\'); at most 2 + 2 * 31 bytes.
void put_csv_interface(Appender& out, std::string_view name);
// A JSON string of printable ASCII (interface names, the spec's names).
void put_json_string(Appender& out, std::string_view s);
// "0x" and 3 (standard) or 8 (extended) hex digits.
inline void put_hex_id(Appender& out, const LogFrame& f) {
  out.put("0x");
  out.put_hex(f.id, f.extended ? 8 : 3);
}

}  // namespace tjc::can_log::text
