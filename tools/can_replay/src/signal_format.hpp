// Text of decoded signals (the formatter between the decoder and the CSV / JSON sinks): an
// appender over room reserved in the output buffer, std::to_chars for every number, and the
// per-signal tables (value format, CSV row texts, enum labels) built once from the codec's.
#pragma once

#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>

#include "can_replay/candump_format.hpp"
#include "protocol/protocol.hpp"

namespace tjc::can_log::text {

// "00" "01" ... "99".
inline constexpr std::array<char, 200> kDigitPairs = [] {
  std::array<char, 200> t{};
  for (int i = 0; i < 100; ++i) {
    t[static_cast<std::size_t>(2 * i)] = static_cast<char>('0' + i / 10);
    t[static_cast<std::size_t>(2 * i + 1)] = static_cast<char>('0' + i % 10);
  }
  return t;
}();

// A short text of the spec (a signal's "name," or a row's ",unit,label\n") also held zero-padded
// in a slot of kRoom bytes, for Appender::put_slot.
struct SlotText {
  static constexpr std::size_t kRoom = 32;
  std::array<char, kRoom> padded{};  // the text and zeros, when it fits
  std::string text;

  void assign(std::string s) {
    text = std::move(s);
    padded.fill('\0');
    if (text.size() <= kRoom) std::memcpy(padded.data(), text.data(), text.size());
  }
  // The bytes put_slot may write: the slot, or the text when longer.
  std::size_t room() const { return text.size() > kRoom ? text.size() : kRoom; }
};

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
  // Past n bytes the buffer already holds (OutputBuffer::set_fill).
  void skip(std::size_t n) { pos_ += n; }
  void put(std::string_view s) {
    copy_exact(pos_, s.data(), s.size());
    pos_ += s.size();
  }
  // The text of a slot: the whole slot copied (one fixed-size copy, no branch on the length; the
  // caller reserved s.room() for it), the position advanced by the text's length.
  void put_slot(const SlotText& s) {
    if (s.text.size() <= SlotText::kRoom) {
      put_head(s.padded, s.text.size());
    } else {
      put(s.text);
    }
  }
  // The first n bytes of `a`, by a copy of all of `a` (the caller reserved N bytes).
  template <std::size_t N>
  void put_head(const std::array<char, N>& a, std::size_t n) {
    std::memcpy(pos_, a.data(), N);
    pos_ += n;
  }
  // Exactly `n` bytes of `s`, copied in whole blocks (no library call: the caller reserved
  // n + kBlock bytes and `s` holds as many readable): 16 bytes first, then 64 at a time.
  static constexpr std::size_t kBlock = 64;
  void put_block(const char* s, std::size_t n) {
    std::memcpy(pos_, s, 16);
    for (std::size_t i = 16; i < n; i += kBlock) std::memcpy(pos_ + i, s + i, kBlock);
    pos_ += n;
  }
  template <class T>
  void put_number(T v) {
    pos_ = std::to_chars(pos_, end_, v).ptr;
  }
  // v in decimal: below 100 (most integer parts and counters) from the digit pairs, else
  // through std::to_chars.
  void put_unsigned(uint64_t v) {
    if (v < 10) {
      *pos_++ = static_cast<char>('0' + v);
    } else if (v < 100) {
      std::memcpy(pos_, &kDigitPairs[2 * v], 2);
      pos_ += 2;
    } else {
      put_number(v);
    }
  }
  // v in exactly `width` decimal digits, leading zeros kept (v < 10^width), two at a time
  // (inline: the times' 6 and 9 digits unrolled).
  [[gnu::always_inline]] void put_zero_padded(uint64_t v, int width) {
    int i = width;
    while (i >= 2) {
      i -= 2;
      std::memcpy(pos_ + i, &kDigitPairs[2 * (v % 100)], 2);
      v /= 100;
    }
    if (i == 1) pos_[0] = static_cast<char>('0' + v);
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
  // memcpy of exactly n bytes, short ones inline (the texts of a row are a few to a few dozen
  // bytes: a library call each would cost more than the copy): two fixed-size copies that
  // overlap in the middle cover every length from k to 2k.
  static void copy_exact(char* d, const char* s, std::size_t n) {
    if (n > 32 && n <= 64) {
      std::memcpy(d, s, 32);
      std::memcpy(d + n - 32, s + n - 32, 32);
    } else if (n >= 16 && n <= 32) {
      std::memcpy(d, s, 16);
      std::memcpy(d + n - 16, s + n - 16, 16);
    } else if (n >= 8 && n < 16) {
      std::memcpy(d, s, 8);
      std::memcpy(d + n - 8, s + n - 8, 8);
    } else if (n >= 4 && n < 8) {
      std::memcpy(d, s, 4);
      std::memcpy(d + n - 4, s + n - 4, 4);
    } else if (n > 64) {
      std::memcpy(d, s, n);
    } else {
      for (std::size_t i = 0; i < n; ++i) d[i] = s[i];
    }
  }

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
  std::array<SlotText, protocol::kFunctionCount> message_name{};  // "name,"
  std::array<SlotText, protocol::kSignals.size()> signal_name{};  // "name,"
  std::array<bool, protocol::kSignals.size()> is_enum{};
  // What follows the value in a CSV row, ",unit,label\n": for an enum signal one per value
  // (the last for values without a name and past 31), else one.
  std::array<std::array<SlotText, 33>, protocol::kSignals.size()> row_tail{};
  std::array<std::array<std::string_view, 33>, protocol::kSignals.size()> labels{};
  std::size_t longest_row_text = 0;  // the longest signal_name + row_tail
  std::size_t longest_row_room = 0;  // the most room() of a signal_name and a row_tail

  Tables();
  Tables(const Tables&) = delete;  // labels point into the enum value table
  Tables& operator=(const Tables&) = delete;

  // An enum value's slot in labels and row_tail (32: none).
  static unsigned label_slot(double value) {
    return value >= 0.0 && value < 32.0 ? static_cast<unsigned>(value) : 32;
  }
  const SlotText& tail(uint16_t signal_index, double value) const {
    return row_tail[signal_index][is_enum[signal_index] ? label_slot(value) : 0];
  }
};

// Inline: the sinks and the decoder ask for it once a frame (a guard check, no call).
inline const Tables& tables() {
  static const Tables t;
  return t;
}

// The longest value text: a float's shortest form ("-1.2345678e-38", 15) or an int64 (20).
inline constexpr std::size_t kMaxValueText = 32;

inline constexpr std::array<uint64_t, 10> kPow10Table = {
    1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000, 1000000000};

// The text of each fraction of three decimals, trailing zeros and a bare point dropped: 685 ->
// ".685", 820 -> ".82", 0 -> "". The dropped characters are ',' in `text` (written past the
// length by a 4-byte copy: the wide CSV's next empty column, or overwritten).
struct FractionText {
  std::array<char, 4> text{};
  uint8_t length = 0;
};
inline constexpr std::array<FractionText, 1000> make_fraction_texts() {
  std::array<FractionText, 1000> t{};
  for (int f = 0; f < 1000; ++f) {
    FractionText& e = t[static_cast<std::size_t>(f)];
    e.length = static_cast<uint8_t>(f == 0 ? 0 : f % 10 != 0 ? 4 : f % 100 != 0 ? 3 : 2);
    e.text = {'.', static_cast<char>('0' + f / 100), static_cast<char>('0' + f / 10 % 10),
              static_cast<char>('0' + f % 10)};
    for (std::size_t k = e.length; k < e.text.size(); ++k) e.text[k] = ',';
  }
  return t;
}
inline constexpr std::array<FractionText, 1000> kFractionTexts = make_fraction_texts();
// ".ddd" of each group of three decimals, no digit dropped.
inline constexpr std::array<std::array<char, 4>, 1000> kGroupTexts = [] {
  std::array<std::array<char, 4>, 1000> t{};
  for (int g = 0; g < 1000; ++g) {
    t[static_cast<std::size_t>(g)] = {'.', static_cast<char>('0' + g / 100),
                                      static_cast<char>('0' + g / 10 % 10),
                                      static_cast<char>('0' + g % 10)};
  }
  return t;
}();

// mag / 10^decimals (3, 6 or 9: value_format widens the rest), trailing zeros and a bare point
// dropped: 6 -> "0.006" for 3 decimals, 1500 -> "1.5". The fraction goes three digits at a time
// through kFractionTexts, every division by a constant.
inline void put_decimal(Appender& out, uint64_t mag, unsigned decimals) {
  // Every copy writes 4 bytes, any past the text ',' (see kFractionTexts).
  const auto put_group = [&out](uint32_t g) { out.put_head(kGroupTexts[g], 4); };  // ".ddd"
  const auto put_last = [&out](uint32_t g) {  // the stripped digits of a last group g != 0
    const FractionText& f = kFractionTexts[g];
    const std::array<char, 4> digits = {f.text[1], f.text[2], f.text[3], ','};
    out.put_head(digits, f.length - 1u);
  };
  const auto put_inner = [&out](uint32_t g) {  // the three digits of an inner group
    const std::array<char, 4>& t = kGroupTexts[g];
    const std::array<char, 4> digits = {t[1], t[2], t[3], ','};
    out.put_head(digits, 3);
  };
  uint32_t frac = 0;
  if (decimals == 3) {
    out.put_unsigned(mag / 1000u);
    frac = static_cast<uint32_t>(mag % 1000u);
  } else if (decimals == 6) {
    out.put_unsigned(mag / 1'000'000u);
    frac = static_cast<uint32_t>(mag % 1'000'000u);
    if (frac % 1000u != 0) {
      put_group(frac / 1000u);
      put_last(frac % 1000u);
      return;
    }
    frac /= 1000u;
  } else {  // 9
    out.put_unsigned(mag / 1'000'000'000u);
    frac = static_cast<uint32_t>(mag % 1'000'000'000u);
    if (frac % 1000u != 0) {
      put_group(frac / 1'000'000u);
      put_inner(frac / 1000u % 1000u);
      put_last(frac % 1000u);
      return;
    }
    if (frac % 1'000'000u != 0) {
      put_group(frac / 1'000'000u);
      put_last(frac / 1000u % 1000u);
      return;
    }
    frac /= 1'000'000u;
  }
  const FractionText& f = kFractionTexts[frac];
  out.put_head(f.text, f.length);
}

// The value's text (format_value's): inline, the CSV and JSON loops keep the appender in
// registers.
inline void put_value(Appender& out, const Tables& t, uint16_t signal_index, double value) {
  if (signal_index >= protocol::kSignals.size() || !std::isfinite(value)) {
    out.put("nan");
    return;
  }
  const ValueFormat& f = t.formats[signal_index];
  switch (f.kind) {
    case ValueFormat::integer: {
      const auto v = static_cast<int64_t>(value);
      if (v < 0) out.put('-');
      out.put_unsigned(v < 0 ? 0u - static_cast<uint64_t>(v) : static_cast<uint64_t>(v));
      return;
    }
    case ValueFormat::decimal: {
      const double x = (value - f.offset) * f.inv_scale;  // exact to well under 0.5 (spec rule)
      const auto raw = static_cast<int64_t>(x + std::copysign(0.5, x));
      const int64_t n = raw * f.mul + f.add;
      if (n < 0) out.put('-');
      put_decimal(out, n < 0 ? 0u - static_cast<uint64_t>(n) : static_cast<uint64_t>(n),
                  f.decimals);
      return;
    }
    case ValueFormat::floating:
      out.put_number(static_cast<float>(value));  // the shortest text that reads back the same
      return;
  }
}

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
