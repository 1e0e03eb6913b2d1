// candump log lines: parser and formatter. Hand-rolled (no sscanf, no iostreams): the hot path
// of `can_replay decode` is this file.
#include "can_replay/candump_format.hpp"

#include <bit>
#include <cstring>

#include "word_ops.hpp"

namespace tjc::can_log {

namespace {

// Hex digit value, or 16 for anything else.
constexpr std::array<uint8_t, 256> make_hex_table() {
  std::array<uint8_t, 256> t{};
  for (auto& v : t) v = 16;
  for (int c = '0'; c <= '9'; ++c) t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - '0');
  for (int c = 'A'; c <= 'F'; ++c)
    t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - 'A' + 10);
  for (int c = 'a'; c <= 'f'; ++c)
    t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - 'a' + 10);
  return t;
}
constexpr std::array<uint8_t, 256> kHex = make_hex_table();
constexpr char kHexUpper[] = "0123456789ABCDEF";

inline uint8_t hexval(char c) {
  return kHex[static_cast<unsigned char>(c)];
}
inline bool is_blank(char c) {
  return c == ' ' || c == '\t';
}
inline bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// ---- eight bytes of the line at a time ----

using word::kHigh;
using word::kOnes;
using word::kPow10;
using word::load8;
using word::zero_bytes;

// The r (1..7) bytes before `end` (at least 8 bytes into the line), zero bytes above them.
inline uint64_t load_tail(const char* end, std::size_t r) {
  return load8(end - 8) >> (8 * (8 - r));
}
// 0x80 in each byte of w that is a blank.
inline uint64_t blank_bytes(uint64_t w) {
  return zero_bytes(w ^ (kOnes * ' ')) | zero_bytes(w ^ (kOnes * '\t'));
}
// 0x80 in each byte of w that is not '0'..'9' (exact: no carry crosses a byte).
inline uint64_t non_digit_bytes(uint64_t w) {
  const uint64_t low7 = w & ~kHigh;
  const uint64_t at_least_0 = low7 + kOnes * (0x80 - '0');   // high bit set for bytes >= '0'
  const uint64_t above_9 = low7 + kOnes * (0x80 - '9' - 1);  // high bit set for bytes > '9'
  return (~at_least_0 | above_9 | w) & kHigh;
}
// The number the first k (1..8) bytes of w spell, all of them digits.
inline uint64_t digits_value(uint64_t w, unsigned k) {
  w <<= 8 * (8 - k);  // the k digits in the top bytes, leading zeros below
  w = (w & 0x0F0F'0F0F'0F0F'0F0Fu) * (10 * 256 + 1) >> 8;
  w = (w & 0x00FF'00FF'00FF'00FFu) * (100 * 65536 + 1) >> 16;
  return (w & 0x0000'FFFF'0000'FFFFu) * (10000 * (uint64_t{1} << 32) + 1) >> 32;
}

// The 4 bytes eight hex digits spell (first digit pair in the low byte), or false when one of
// them is not a hex digit.
[[gnu::always_inline]] inline bool hex_bytes4(uint64_t w, uint32_t& out) {
  const uint64_t digit = ~non_digit_bytes(w) & kHigh;
  const uint64_t lower = (w | (kOnes * 0x20)) & ~kHigh;  // 'A'..'F' -> 'a'..'f'
  const uint64_t letter =
      (lower + kOnes * (0x80 - 'a')) & ~(lower + kOnes * (0x80 - 'f' - 1)) & ~w & kHigh;
  if ((digit | letter) != kHigh) return false;
  const uint64_t nibbles = (w & (kOnes * 0x0F)) + (letter >> 7) * 9;
  uint64_t b = ((nibbles << 4) | (nibbles >> 8)) & 0x00FF'00FF'00FF'00FFu;  // a byte per pair
  b = (b | (b >> 8)) & 0x0000'FFFF'0000'FFFFu;
  out = static_cast<uint32_t>(b | (b >> 16));
  return true;
}

// The end of the run of decimal digits at s[i..n); `value` gets their number (exact up to 19
// digits, which is all the timestamp needs).
inline std::size_t scan_digits(const char* s, std::size_t i, std::size_t n, uint64_t& value) {
  uint64_t v = 0;
  for (; n - i >= 8; i += 8) {
    const uint64_t w = load8(s + i);
    const uint64_t nd = non_digit_bytes(w);
    if (nd != 0) {
      const auto k = static_cast<unsigned>(std::countr_zero(nd)) / 8;
      value = k == 0 ? v : v * kPow10[k] + digits_value(w, k);
      return i + k;
    }
    v = v * kPow10[8] + digits_value(w, 8);
  }
  for (; i < n && is_digit(s[i]); ++i) v = v * 10u + static_cast<uint64_t>(s[i] - '0');
  value = v;
  return i;
}

// The end of the run of non-blank bytes at s[i..n).
inline std::size_t skip_non_blank(const char* s, std::size_t i, std::size_t n) {
  for (; n - i >= 8; i += 8) {
    const uint64_t b = blank_bytes(load8(s + i));
    if (b != 0) return i + static_cast<std::size_t>(std::countr_zero(b)) / 8;
  }
  if (i == n) return n;
  if (n >= 8) {
    const uint64_t b = blank_bytes(load_tail(s + n, n - i));
    return b != 0 ? i + static_cast<std::size_t>(std::countr_zero(b)) / 8 : n;
  }
  while (i < n && !is_blank(s[i])) ++i;
  return i;
}

ParseResult fail(ErrorKind kind, const char* message, std::size_t column) {
  return ParseResult{false, kind, message, column};
}

}  // namespace

bool LogFrame::set_interface(std::string_view name) {
  if (name.empty() || name.size() > kMaxIfaceLength) return false;
  for (const char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7F) return false;
  }
  std::memcpy(iface.data(), name.data(), name.size());
  iface[name.size()] = '\0';
  iface_length = static_cast<uint8_t>(name.size());
  return true;
}

uint8_t LogFrame::dlc() const {
  if (!fd && len8_dlc > 8) return len8_dlc;
  return hal::length_to_dlc(length);
}

bool operator==(const LogFrame& a, const LogFrame& b) {
  return a.timestamp_ns == b.timestamp_ns && a.interface_name() == b.interface_name() &&
         a.id == b.id && a.extended == b.extended && a.fd == b.fd && a.remote == b.remote &&
         a.error == b.error && a.fd_flags == b.fd_flags && a.length == b.length &&
         a.len8_dlc == b.len8_dlc && a.direction == b.direction &&
         (a.remote || std::memcmp(a.data.data(), b.data.data(), a.length) == 0);
}

hal::CanFrame to_can_frame(const LogFrame& f) {
  hal::CanFrame c;
  c.id = f.id;
  c.extended = f.extended;
  c.fd = f.fd;
  c.brs = f.brs();
  c.esi = f.esi();
  c.remote = f.remote;
  c.length = f.length;
  if (!f.remote) std::memcpy(c.data.data(), f.data.data(), f.length);
  c.timestamp_us = f.timestamp_ns / 1000u;
  return c;
}

LogFrame from_can_frame(const hal::CanFrame& c, std::string_view iface) {
  LogFrame f;
  f.timestamp_ns = c.timestamp_us * 1000u;
  f.set_interface(iface);
  f.id = c.id;
  f.extended = c.extended;
  f.fd = c.fd;
  f.fd_flags =
      static_cast<uint8_t>((c.fd && c.brs ? kFdFlagBrs : 0) | (c.fd && c.esi ? kFdFlagEsi : 0));
  f.remote = c.remote && !c.fd;
  f.length = c.length > hal::kCanFdMaxLength ? hal::kCanFdMaxLength : c.length;
  if (!f.remote) std::memcpy(f.data.data(), c.data.data(), f.length);
  return f;
}

std::string_view to_string(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::malformed:
      return "malformed";
    case ErrorKind::bad_timestamp:
      return "bad_timestamp";
    case ErrorKind::bad_interface:
      return "bad_interface";
    case ErrorKind::bad_id:
      return "bad_id";
    case ErrorKind::bad_hex:
      return "bad_hex";
    case ErrorKind::bad_length:
      return "bad_length";
    case ErrorKind::bad_dlc:
      return "bad_dlc";
    case ErrorKind::binary:
      return "binary";
    case ErrorKind::line_too_long:
      return "line_too_long";
    case ErrorKind::truncated:
      return "truncated";
    case ErrorKind::non_monotonic:
      return "non_monotonic";
    case ErrorKind::unknown_id:
      return "unknown_id";
    case ErrorKind::wrong_length:
      return "wrong_length";
    case ErrorKind::out_of_range:
      return "out_of_range";
    case ErrorKind::bad_enum:
      return "bad_enum";
    case ErrorKind::io_error:
      return "io_error";
  }
  return "?";
}

uint64_t ErrorCounts::total() const {
  uint64_t n = 0;
  for (const uint64_t v : by_kind) n += v;
  return n;
}

// The frame token s[tok..tok_end): identifier, '#' and body, into f (see the grammar).
ParseResult parse_frame_token(const char* s, std::size_t tok, std::size_t tok_end, LogFrame& f) {
  // ---- identifier ----
  std::size_t p = tok;
  std::size_t id_digits = 0;
  uint32_t raw_id = 0;
  if (tok_end - tok >= 4 && s[tok + 3] == '#') {  // the usual three digits, without the loop
    const uint8_t a = hexval(s[tok]);
    const uint8_t b = hexval(s[tok + 1]);
    const uint8_t c = hexval(s[tok + 2]);
    if ((a | b | c) <= 15) {
      raw_id = static_cast<uint32_t>(a << 8 | b << 4 | c);
      id_digits = 3;
      p = tok + 3;
    }
  }
  while (p < tok_end && s[p] != '#') {
    const uint8_t v = hexval(s[p]);
    if (v > 15) return fail(ErrorKind::bad_id, "identifier is not hexadecimal", p + 1);
    if (id_digits < 8) raw_id = (raw_id << 4) | v;
    ++id_digits;
    ++p;
  }
  if (p >= tok_end)
    return fail(ErrorKind::malformed, "no '#' between identifier and data", tok + 1);
  // Parse straight into the frame (no temporary, no clearing of the 64 data bytes): only the
  // fields below are set, and the frame is complete only when the whole line parses.
  f.extended = false;
  f.fd = false;
  f.remote = false;
  f.error = false;
  f.fd_flags = 0;
  f.length = 0;
  f.len8_dlc = 0;
  if (id_digits == 3) {
    if (raw_id > hal::kCanStdIdMax)
      return fail(ErrorKind::bad_id, "standard identifier above 7FF", tok + 1);
  } else if (id_digits == 8) {
    if ((raw_id & 0xC000'0000u) != 0) {
      return fail(ErrorKind::bad_id, "identifier has flag bits 31..30 set (above 1FFFFFFF)",
                  tok + 1);
    }
    if ((raw_id & kCanErrFlag) != 0) {
      f.error = true;
      raw_id &= hal::kCanExtIdMax;
    } else {
      f.extended = true;
    }
  } else {
    return fail(ErrorKind::bad_id, "identifier must be 3 (standard) or 8 (extended) hex digits",
                tok + 1);
  }
  f.id = raw_id;
  ++p;  // '#'

  // ---- body ----
  std::size_t max_len = hal::kCanClassicMaxLength;
  if (p < tok_end && (s[p] == 'R' || s[p] == 'r')) {
    if (f.error)
      return fail(ErrorKind::malformed, "an error frame cannot be a remote request", p + 1);
    f.remote = true;
    ++p;
    if (p < tok_end) {
      const uint8_t len = hexval(s[p]);
      if (len > 15)
        return fail(ErrorKind::bad_hex, "remote request length is not a hex digit", p + 1);
      if (len > 8) return fail(ErrorKind::bad_length, "remote request length above 8", p + 1);
      f.length = len;
      ++p;
      if (p < tok_end) {
        if (s[p] != '_' || len != 8) {
          return fail(ErrorKind::malformed, "unexpected text after the remote request length",
                      p + 1);
        }
        ++p;
        const uint8_t dlc = p < tok_end ? hexval(s[p]) : uint8_t{16};
        if (dlc < 9 || dlc > 15 || p + 1 != tok_end) {
          return fail(ErrorKind::bad_dlc, "len8_dlc after '_' must be one digit 9..F", p + 1);
        }
        f.len8_dlc = dlc;
        ++p;
      }
    }
  } else {
    if (p < tok_end && s[p] == '#') {
      if (f.error)
        return fail(ErrorKind::malformed, "an error frame cannot be a CAN FD frame", p + 1);
      f.fd = true;
      ++p;
      if (p >= tok_end)
        return fail(ErrorKind::malformed, "CAN FD frame without its flags digit", p + 1);
      const uint8_t flags = hexval(s[p]);
      if (flags > 15) return fail(ErrorKind::bad_hex, "CAN FD flags are not a hex digit", p + 1);
      f.fd_flags = flags;
      ++p;
      max_len = hal::kCanFdMaxLength;
    }
    std::size_t len = 0;
    // Plain hex digits first (all of candump's own output), eight at a time and then an even
    // tail of fewer, padded with '0's; the loop below takes over at the first '.', '_', bad digit
    // or odd end and reports exactly what is wrong.
    for (uint32_t four = 0;
         tok_end - p >= 8 && max_len - len >= 4 && hex_bytes4(load8(s + p), four); p += 8) {
      if constexpr (std::endian::native == std::endian::big) four = __builtin_bswap32(four);
      std::memcpy(f.data.data() + len, &four, 4);
      len += 4;
    }
    const std::size_t r = tok_end - p;
    if (r != 0 && r < 8 && r % 2 == 0 && max_len - len >= r / 2 && tok_end >= 8) {
      uint32_t four = 0;
      if (hex_bytes4(load_tail(s + tok_end, r) | ((kOnes * '0') << (8 * r)), four)) {
        for (std::size_t k = 0; k < r / 2; ++k)
          f.data[len++] = static_cast<uint8_t>(four >> (8 * k));
        p = tok_end;
      }
    }
    while (p < tok_end && s[p] != '_') {
      if (s[p] == '.') {  // optional separator before a byte (candump -L never writes it)
        ++p;
        if (p >= tok_end || s[p] == '_' || s[p] == '.') {
          return fail(ErrorKind::malformed, "'.' must separate two data bytes", p);
        }
      }
      const uint8_t hi = hexval(s[p]);
      if (hi > 15) return fail(ErrorKind::bad_hex, "data is not hexadecimal", p + 1);
      if (p + 1 >= tok_end || s[p + 1] == '_' || s[p + 1] == '.') {
        return fail(ErrorKind::bad_length, "odd number of data digits", p + 1);
      }
      const uint8_t lo = hexval(s[p + 1]);
      if (lo > 15) return fail(ErrorKind::bad_hex, "data is not hexadecimal", p + 2);
      if (len >= max_len) {
        return fail(ErrorKind::bad_length,
                    f.fd ? "more than 64 data bytes" : "more than 8 data bytes in a classic frame",
                    p + 1);
      }
      f.data[len++] = static_cast<uint8_t>((hi << 4) | lo);
      p += 2;
    }
    f.length = static_cast<uint8_t>(len);
    if (f.fd && !hal::valid_fd_length(f.length)) {
      return fail(ErrorKind::bad_length,
                  "CAN FD length is not a DLC step (0..8, 12, 16, 20, 24, 32, 48, 64)", tok + 1);
    }
    if (p < tok_end) {  // '_'
      if (f.fd || f.error || len != 8) {
        return fail(ErrorKind::bad_dlc, "len8_dlc ('_') only follows 8 bytes of a classic frame",
                    p + 1);
      }
      ++p;
      const uint8_t dlc = p < tok_end ? hexval(s[p]) : uint8_t{16};
      if (dlc < 9 || dlc > 15 || p + 1 != tok_end) {
        return fail(ErrorKind::bad_dlc, "len8_dlc after '_' must be one digit 9..F", p + 1);
      }
      f.len8_dlc = dlc;
    }
  }

  return ParseResult{};
}

bool is_blank_line(std::string_view line) {
  for (const char c : line) {
    if (!is_blank(c) && c != '\r') return false;
  }
  return true;
}

namespace {

// The lines candump -L writes, "(SSSSSSSSSS.UUUUUU) IFACE III#DATA": ten and six time digits,
// one blank before an interface of at most 7 characters and one before the frame, a standard
// data frame of 0..8 bytes in plain hex digits that ends the line. Word loads and no scan, no
// call. True when the line is one and parsed: exactly the frame the general procedure below
// gives for it (signal_decode_test and candump_format_test compare the two spellings); false
// sends the line the general way, which also finds what is wrong with it.
bool parse_canonical(const char* s, std::size_t n, LogFrame& out) {
  if (n < 28 || s[0] != '(' || s[11] != '.' || s[18] != ')' || s[19] != ' ') return false;
  const uint64_t head = load8(s + 1);        // seconds digits 1..8
  const uint64_t tail = load8(s + 3);        // seconds digits 3..10
  const uint64_t frac = load8(s + 11) >> 8;  // six fraction digits, ')'
  if ((non_digit_bytes(head) | non_digit_bytes(tail) |
       (non_digit_bytes(frac) & 0x8080'8080'8080u)) != 0) {
    return false;
  }
  const uint64_t iface_word = load8(s + 20);
  const uint64_t blanks = blank_bytes(iface_word);
  if (blanks == 0) return false;  // an interface of 8 or more characters
  const auto iface_len = static_cast<std::size_t>(std::countr_zero(blanks)) / 8;
  const std::size_t tok = 20 + iface_len + 1;
  if (iface_len == 0 || n < tok + 4 || s[tok + 3] != '#') return false;
  const uint8_t a = hexval(s[tok]);
  const uint8_t b = hexval(s[tok + 1]);
  const uint8_t c = hexval(s[tok + 2]);
  const auto id = static_cast<uint32_t>(a << 8 | b << 4 | c);
  if ((a | b | c) > 15 || id > hal::kCanStdIdMax) return false;
  // The data: 0..16 hex digits to the end of the line, as two words of 8 ('0'-padded).
  const std::size_t p = tok + 4;
  const std::size_t digits = n - p;
  if (digits > 16 || digits % 2 != 0) return false;
  uint32_t lo = 0;
  uint32_t hi = 0;
  if (digits > 8) {
    const std::size_t r = digits - 8;
    if (!hex_bytes4(load8(s + p), lo) ||
        !hex_bytes4(r == 8 ? load8(s + p + 8) : load_tail(s + n, r) | ((kOnes * '0') << (8 * r)),
                    hi)) {
      return false;
    }
  } else if (digits > 0) {
    if (!hex_bytes4(
            digits == 8 ? load8(s + p) : load_tail(s + n, digits) | ((kOnes * '0') << (8 * digits)),
            lo)) {
      return false;
    }
  }
  if constexpr (std::endian::native == std::endian::big) {
    lo = __builtin_bswap32(lo);
    hi = __builtin_bswap32(hi);
  }
  std::memcpy(out.data.data(), &lo, 4);
  std::memcpy(out.data.data() + 4, &hi, 4);
  out.timestamp_ns = (digits_value(head, 8) * 100 + digits_value(tail >> 48, 2)) * 1'000'000'000u +
                     digits_value(frac, 6) * 1000u;
  std::memcpy(out.iface.data(), &iface_word, 8);  // the name and what follows: cut below
  out.iface[iface_len] = '\0';
  out.iface_length = static_cast<uint8_t>(iface_len);
  out.id = id;
  out.extended = false;
  out.fd = false;
  out.remote = false;
  out.error = false;
  out.fd_flags = 0;
  out.length = static_cast<uint8_t>(digits / 2);
  out.len8_dlc = 0;
  out.direction = Direction::unknown;
  return true;
}

}  // namespace

std::size_t parse_canonical_line(const char* s, LogFrame& out) {
  // The newline from the interface on: the 20 bytes before it are the time's, which
  // parse_canonical checks hold no newline.
  for (std::size_t i = 20; i + 8 <= kCanonicalPeek; i += 8) {
    const uint64_t z = zero_bytes(load8(s + i) ^ (kOnes * '\n'));
    if (z != 0) {
      const std::size_t n = i + static_cast<std::size_t>(std::countr_zero(z)) / 8;
      return parse_canonical(s, n, out) ? n : 0;
    }
  }
  return 0;
}

ParseResult parse_line(std::string_view line, LogFrame& out) {
  const char* const s = line.data();
  std::size_t n = line.size();
  if (parse_canonical(s, n, out)) return ParseResult{};
  if (n > 0 && s[n - 1] == '\r') --n;
  std::size_t i = 0;
  while (i < n && is_blank(s[i])) ++i;

  // ---- (secs.frac) ----
  if (i >= n || s[i] != '(')
    return fail(ErrorKind::malformed, "expected '(' and a timestamp", i + 1);
  ++i;
  uint64_t secs = 0;
  std::size_t start = i;
  i = scan_digits(s, i, n, secs);
  if (i == start || i - start > 10) {
    return fail(ErrorKind::bad_timestamp, "timestamp seconds must be 1..10 digits", i + 1);
  }
  if (i >= n || s[i] != '.')
    return fail(ErrorKind::bad_timestamp, "expected '.' in the timestamp", i + 1);
  ++i;
  uint64_t frac = 0;
  start = i;
  i = scan_digits(s, i, n, frac);
  if (i == start || i - start > 9) {
    return fail(ErrorKind::bad_timestamp, "timestamp fraction must be 1..9 digits", i + 1);
  }
  frac *= kPow10[9 - (i - start)];
  if (i >= n || s[i] != ')')
    return fail(ErrorKind::bad_timestamp, "expected ')' after the timestamp", i + 1);
  ++i;
  const uint64_t timestamp_ns = secs * 1'000'000'000u + frac;

  // ---- interface ----
  if (i >= n || !is_blank(s[i]))
    return fail(ErrorKind::malformed, "expected a blank after ')'", i + 1);
  while (i < n && is_blank(s[i])) ++i;
  const std::size_t iface_start = i;
  i = skip_non_blank(s, i, n);
  const std::size_t iface_len = i - iface_start;
  if (iface_len == 0) return fail(ErrorKind::malformed, "missing interface and frame", i + 1);
  if (iface_len > kMaxIfaceLength) {
    return fail(ErrorKind::bad_interface, "interface name longer than 31 characters",
                iface_start + 1);
  }
  if (i >= n) return fail(ErrorKind::malformed, "missing frame after the interface", i + 1);
  while (i < n && is_blank(s[i])) ++i;

  // ---- the frame token ends at the next blank; an optional direction follows ----
  // Most lines end with the token: parse it as running to the end of the line first. Success
  // means it holds no blank (the body accepts none), so that is what the full procedure below
  // gives; anything else goes through it, which finds where the token really ends.
  const std::size_t tok = i;
  Direction direction = Direction::unknown;
  const bool token_last = n - tok >= 2 && !is_blank(s[n - 1]) && !is_blank(s[n - 2]);
  if (!token_last || !parse_frame_token(s, tok, n, out).ok) {
    i = skip_non_blank(s, i, n);
    const std::size_t tok_end = i;
    if (tok_end == tok)
      return fail(ErrorKind::malformed, "missing frame after the interface", tok + 1);
    while (i < n && is_blank(s[i])) ++i;
    if (i < n) {
      if ((s[i] == 'R' || s[i] == 'T') && (i + 1 == n || is_blank(s[i + 1]))) {
        direction = s[i] == 'R' ? Direction::rx : Direction::tx;
        ++i;
        while (i < n && is_blank(s[i])) ++i;
      }
      if (i < n) return fail(ErrorKind::malformed, "unexpected text after the frame", i + 1);
    }
    const ParseResult r = parse_frame_token(s, tok, tok_end, out);
    if (!r.ok) return r;
  }

  LogFrame& f = out;
  f.timestamp_ns = timestamp_ns;
  if (iface_len <= 16 && line.size() - iface_start >= 16) {
    std::memcpy(f.iface.data(), s + iface_start, 16);  // fixed size: no library call
  } else {
    std::memcpy(f.iface.data(), s + iface_start, iface_len);
  }
  f.iface[iface_len] = '\0';
  f.iface_length = static_cast<uint8_t>(iface_len);
  f.direction = direction;
  return ParseResult{};
}

std::size_t format_line(const LogFrame& f, char* out) {
  char* o = out;
  *o++ = '(';
  // Seconds zero-padded to 10 digits as candump's "%010lu".
  uint64_t secs = f.timestamp_ns / 1'000'000'000u;
  const auto ns = static_cast<uint32_t>(f.timestamp_ns % 1'000'000'000u);
  char tmp[20];
  int t = 0;
  do {
    tmp[t++] = static_cast<char>('0' + secs % 10u);
    secs /= 10u;
  } while (secs != 0);
  for (int pad = t; pad < 10; ++pad) *o++ = '0';
  while (t > 0) *o++ = tmp[--t];
  *o++ = '.';
  uint32_t frac = ns;
  int frac_digits = 9;
  if (ns % 1000u == 0) {
    frac = ns / 1000u;
    frac_digits = 6;
  }
  for (int d = frac_digits - 1; d >= 0; --d) {
    o[d] = static_cast<char>('0' + frac % 10u);
    frac /= 10u;
  }
  o += frac_digits;
  *o++ = ')';
  *o++ = ' ';
  const uint8_t il = f.iface_length > kMaxIfaceLength ? uint8_t{0} : f.iface_length;
  if (il == 0) {
    std::memcpy(o, "can0", 4);  // a frame without interface still gives a readable line
    o += 4;
  } else {
    std::memcpy(o, f.iface.data(), il);
    o += il;
  }
  *o++ = ' ';
  if (f.error || f.extended) {
    const uint32_t id =
        f.error ? (kCanErrFlag | (f.id & hal::kCanExtIdMax)) : (f.id & hal::kCanExtIdMax);
    for (int d = 7; d >= 0; --d) o[7 - d] = kHexUpper[(id >> (4 * d)) & 0xFu];
    o += 8;
  } else {
    const uint32_t id = f.id & hal::kCanStdIdMax;
    o[0] = kHexUpper[(id >> 8) & 0xFu];
    o[1] = kHexUpper[(id >> 4) & 0xFu];
    o[2] = kHexUpper[id & 0xFu];
    o += 3;
  }
  *o++ = '#';
  if (f.remote && !f.fd && !f.error) {
    *o++ = 'R';
    const uint8_t len = f.length > 8 ? uint8_t{8} : f.length;
    if (len != 0) {
      *o++ = kHexUpper[len];
      if (len == 8 && f.len8_dlc > 8 && f.len8_dlc <= 15) {
        *o++ = '_';
        *o++ = kHexUpper[f.len8_dlc];
      }
    }
  } else {
    std::size_t len = f.length;
    if (f.fd) {
      *o++ = '#';
      *o++ = kHexUpper[f.fd_flags & 0xFu];
      if (len > hal::kCanFdMaxLength) len = hal::kCanFdMaxLength;
    } else if (len > hal::kCanClassicMaxLength) {
      len = hal::kCanClassicMaxLength;
    }
    for (std::size_t k = 0; k < len; ++k) {
      o[0] = kHexUpper[f.data[k] >> 4];
      o[1] = kHexUpper[f.data[k] & 0xFu];
      o += 2;
    }
    if (!f.fd && !f.error && len == 8 && f.len8_dlc > 8 && f.len8_dlc <= 15) {
      *o++ = '_';
      *o++ = kHexUpper[f.len8_dlc];
    }
  }
  if (f.direction != Direction::unknown) {
    *o++ = ' ';
    *o++ = f.direction == Direction::rx ? 'R' : 'T';
  }
  *o++ = '\n';
  return static_cast<std::size_t>(o - out);
}

}  // namespace tjc::can_log
