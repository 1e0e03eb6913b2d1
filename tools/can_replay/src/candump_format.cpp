// candump log lines: parser and formatter. Hand-rolled (no sscanf, no iostreams): the hot path
// of `can_replay decode` is this file.
#include "can_replay/candump_format.hpp"

#include <cstring>

namespace tjc::can_log {

namespace {

// Hex digit value, or 16 for anything else.
constexpr std::array<uint8_t, 256> make_hex_table() {
  std::array<uint8_t, 256> t{};
  for (auto& v : t) v = 16;
  for (int c = '0'; c <= '9'; ++c) t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - '0');
  for (int c = 'A'; c <= 'F'; ++c) t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - 'A' + 10);
  for (int c = 'a'; c <= 'f'; ++c) t[static_cast<std::size_t>(c)] = static_cast<uint8_t>(c - 'a' + 10);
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
  f.fd_flags = static_cast<uint8_t>((c.fd && c.brs ? kFdFlagBrs : 0) | (c.fd && c.esi ? kFdFlagEsi : 0));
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

bool is_blank_line(std::string_view line) {
  for (const char c : line) {
    if (!is_blank(c) && c != '\r') return false;
  }
  return true;
}

ParseResult parse_line(std::string_view line, LogFrame& out) {
  const char* const s = line.data();
  std::size_t n = line.size();
  if (n > 0 && s[n - 1] == '\r') --n;
  std::size_t i = 0;
  while (i < n && is_blank(s[i])) ++i;

  // ---- (secs.frac) ----
  if (i >= n || s[i] != '(') return fail(ErrorKind::malformed, "expected '(' and a timestamp", i + 1);
  ++i;
  uint64_t secs = 0;
  std::size_t digits = 0;
  while (i < n && is_digit(s[i])) {
    secs = secs * 10u + static_cast<uint64_t>(s[i] - '0');
    ++i;
    ++digits;
  }
  if (digits == 0 || digits > 10) {
    return fail(ErrorKind::bad_timestamp, "timestamp seconds must be 1..10 digits", i + 1);
  }
  if (i >= n || s[i] != '.') return fail(ErrorKind::bad_timestamp, "expected '.' in the timestamp", i + 1);
  ++i;
  uint64_t frac = 0;
  digits = 0;
  while (i < n && is_digit(s[i])) {
    if (digits < 9) frac = frac * 10u + static_cast<uint64_t>(s[i] - '0');
    ++i;
    ++digits;
  }
  if (digits == 0 || digits > 9) {
    return fail(ErrorKind::bad_timestamp, "timestamp fraction must be 1..9 digits", i + 1);
  }
  for (std::size_t d = digits; d < 9; ++d) frac *= 10u;
  if (i >= n || s[i] != ')') return fail(ErrorKind::bad_timestamp, "expected ')' after the timestamp", i + 1);
  ++i;
  const uint64_t timestamp_ns = secs * 1'000'000'000u + frac;

  // ---- interface ----
  if (i >= n || !is_blank(s[i])) return fail(ErrorKind::malformed, "expected a blank after ')'", i + 1);
  while (i < n && is_blank(s[i])) ++i;
  const std::size_t iface_start = i;
  while (i < n && !is_blank(s[i])) ++i;
  const std::size_t iface_len = i - iface_start;
  if (iface_len == 0) return fail(ErrorKind::malformed, "missing interface and frame", i + 1);
  if (iface_len > kMaxIfaceLength) {
    return fail(ErrorKind::bad_interface, "interface name longer than 31 characters", iface_start + 1);
  }
  if (i >= n) return fail(ErrorKind::malformed, "missing frame after the interface", i + 1);
  while (i < n && is_blank(s[i])) ++i;

  // ---- the frame token ends at the next blank; an optional direction follows ----
  const std::size_t tok = i;
  while (i < n && !is_blank(s[i])) ++i;
  const std::size_t tok_end = i;
  if (tok_end == tok) return fail(ErrorKind::malformed, "missing frame after the interface", tok + 1);
  while (i < n && is_blank(s[i])) ++i;
  Direction direction = Direction::unknown;
  if (i < n) {
    if ((s[i] == 'R' || s[i] == 'T') && (i + 1 == n || is_blank(s[i + 1]))) {
      direction = s[i] == 'R' ? Direction::rx : Direction::tx;
      ++i;
      while (i < n && is_blank(s[i])) ++i;
    }
    if (i < n) return fail(ErrorKind::malformed, "unexpected text after the frame", i + 1);
  }

  // ---- identifier ----
  std::size_t p = tok;
  std::size_t id_digits = 0;
  uint32_t raw_id = 0;
  while (p < tok_end && s[p] != '#') {
    const uint8_t v = hexval(s[p]);
    if (v > 15) return fail(ErrorKind::bad_id, "identifier is not hexadecimal", p + 1);
    if (id_digits < 8) raw_id = (raw_id << 4) | v;
    ++id_digits;
    ++p;
  }
  if (p >= tok_end) return fail(ErrorKind::malformed, "no '#' between identifier and data", tok + 1);
  // Parse straight into `out` (no temporary, no clearing of the 64 data bytes): only the fields
  // below are set, and `out` is complete only when the parse succeeds.
  LogFrame& f = out;
  f.extended = false;
  f.fd = false;
  f.remote = false;
  f.error = false;
  f.fd_flags = 0;
  f.length = 0;
  f.len8_dlc = 0;
  if (id_digits == 3) {
    if (raw_id > hal::kCanStdIdMax) return fail(ErrorKind::bad_id, "standard identifier above 7FF", tok + 1);
  } else if (id_digits == 8) {
    if ((raw_id & 0xC000'0000u) != 0) {
      return fail(ErrorKind::bad_id, "identifier has flag bits 31..30 set (above 1FFFFFFF)", tok + 1);
    }
    if ((raw_id & kCanErrFlag) != 0) {
      f.error = true;
      raw_id &= hal::kCanExtIdMax;
    } else {
      f.extended = true;
    }
  } else {
    return fail(ErrorKind::bad_id, "identifier must be 3 (standard) or 8 (extended) hex digits", tok + 1);
  }
  f.id = raw_id;
  ++p;  // '#'

  // ---- body ----
  std::size_t max_len = hal::kCanClassicMaxLength;
  if (p < tok_end && (s[p] == 'R' || s[p] == 'r')) {
    if (f.error) return fail(ErrorKind::malformed, "an error frame cannot be a remote request", p + 1);
    f.remote = true;
    ++p;
    if (p < tok_end) {
      const uint8_t len = hexval(s[p]);
      if (len > 15) return fail(ErrorKind::bad_hex, "remote request length is not a hex digit", p + 1);
      if (len > 8) return fail(ErrorKind::bad_length, "remote request length above 8", p + 1);
      f.length = len;
      ++p;
      if (p < tok_end) {
        if (s[p] != '_' || len != 8) {
          return fail(ErrorKind::malformed, "unexpected text after the remote request length", p + 1);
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
      if (f.error) return fail(ErrorKind::malformed, "an error frame cannot be a CAN FD frame", p + 1);
      f.fd = true;
      ++p;
      if (p >= tok_end) return fail(ErrorKind::malformed, "CAN FD frame without its flags digit", p + 1);
      const uint8_t flags = hexval(s[p]);
      if (flags > 15) return fail(ErrorKind::bad_hex, "CAN FD flags are not a hex digit", p + 1);
      f.fd_flags = flags;
      ++p;
      max_len = hal::kCanFdMaxLength;
    }
    std::size_t len = 0;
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
                    f.fd ? "more than 64 data bytes" : "more than 8 data bytes in a classic frame", p + 1);
      }
      f.data[len++] = static_cast<uint8_t>((hi << 4) | lo);
      p += 2;
    }
    f.length = static_cast<uint8_t>(len);
    if (f.fd && !hal::valid_fd_length(f.length)) {
      return fail(ErrorKind::bad_length, "CAN FD length is not a DLC step (0..8, 12, 16, 20, 24, 32, 48, 64)",
                  tok + 1);
    }
    if (p < tok_end) {  // '_'
      if (f.fd || f.error || len != 8) {
        return fail(ErrorKind::bad_dlc, "len8_dlc ('_') only follows 8 bytes of a classic frame", p + 1);
      }
      ++p;
      const uint8_t dlc = p < tok_end ? hexval(s[p]) : uint8_t{16};
      if (dlc < 9 || dlc > 15 || p + 1 != tok_end) {
        return fail(ErrorKind::bad_dlc, "len8_dlc after '_' must be one digit 9..F", p + 1);
      }
      f.len8_dlc = dlc;
    }
  }

  f.timestamp_ns = timestamp_ns;
  std::memcpy(f.iface.data(), s + iface_start, iface_len);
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
    const uint32_t id = f.error ? (kCanErrFlag | (f.id & hal::kCanExtIdMax)) : (f.id & hal::kCanExtIdMax);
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
