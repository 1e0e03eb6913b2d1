// candump's log format (`candump -L`, read by canplayer, log2asc and python-can's
// CanutilsLogReader), one line at a time: the frame type, the parser and the formatter.
//
// Grammar accepted (checked against can-utils lib.c parse_canframe()/snprintf_canframe() and
// python-can 4.1's can/io/canutils.py; the differences are listed in docs/CAN_REPLAY.md):
//
//   line   := ws* '(' secs '.' frac ')' ws+ iface ws+ frame (ws+ dir)? ws*
//   secs   := 1..10 decimal digits            frac := 1..9 decimal digits (candump writes 6)
//   iface  := 1..31 printable characters other than blanks
//   frame  := id '#' body
//   id     := 3 hex digits (standard, <= 7FF)
//           | 8 hex digits (extended, <= 1FFFFFFF; or an error frame: CAN_ERR_FLAG 20000000 set,
//             the error class in the low 29 bits, bits 31..30 clear)
//   body   := ('R' | 'r') (rlen ('_' dlc)?)?   remote request, requested length 0..8 (one hex
//   digit)
//           | '#' flags data                    CAN FD: flags = one hex digit (1 BRS, 2 ESI, 4 FDF)
//           | data ('_' dlc)?                   classic: '_' + raw DLC 9..F only after 8 bytes
//   data   := (hexbyte ('.'? hexbyte)*)?        at most 8 bytes (classic) or 64 (FD, a DLC step)
//   dir    := 'R' | 'T'                          receive / transmit (candump -x, python-can)
//   ws     := ' ' | '\t'
//
// Stricter than can-utils where it silently ignores or truncates (more than 8/64 bytes, an FD
// length that is no DLC step, a bad len8_dlc digit, ids wider than 11/29 bits): those are errors
// here, because a log that says something else than what was on the bus is worth reporting.
// Nothing here allocates or throws.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hal/can_port.hpp"

namespace tjc::can_log {

inline constexpr uint32_t kCanErrFlag = 0x2000'0000;  // CAN_ERR_FLAG in SocketCAN's can_id
inline constexpr uint32_t kCanErrBusError = 0x80;     // CAN_ERR_BUSERROR error class
inline constexpr std::size_t kMaxIfaceLength = 31;
inline constexpr uint8_t kFdFlagBrs = 0x1;  // CANFD_BRS
inline constexpr uint8_t kFdFlagEsi = 0x2;  // CANFD_ESI
inline constexpr uint8_t kFdFlagFdf = 0x4;  // CANFD_FDF (newer kernels/can-utils set it)
// The longest line format_line() writes (with 9 fraction digits, a 31-character interface, 64
// bytes of FD data and a direction), plus the newline.
inline constexpr std::size_t kMaxFormattedLine =
    1 + 10 + 1 + 9 + 1 + 1 + kMaxIfaceLength + 1 + 8 + 2 + 1 + 128 + 2 + 2 + 1;

enum class Direction : uint8_t { unknown, rx, tx };

// One line of a log: a CAN frame (classic, FD, remote or error) with its time and interface.
struct LogFrame {
  uint64_t timestamp_ns = 0;  // the line's time (seconds since the epoch for candump)
  std::array<char, kMaxIfaceLength + 1> iface{};
  uint8_t iface_length = 0;
  uint32_t id = 0;  // 11/29-bit identifier; for an error frame the error class (no CAN_ERR_FLAG)
  bool extended = false;
  bool fd = false;
  bool remote = false;   // classic only; `length` is the requested length
  bool error = false;    // error frame (SocketCAN CAN_ERR_FLAG); data as the kernel reports it
  uint8_t fd_flags = 0;  // FD only: the flags digit as written (BRS, ESI, FDF, reserved bit 3)
  uint8_t length = 0;    // data bytes (0..8 classic, FD DLC steps up to 64)
  uint8_t len8_dlc = 0;  // classic with 8 bytes only: raw DLC 9..15, 0 when none
  Direction direction = Direction::unknown;
  std::array<uint8_t, hal::kCanFdMaxLength> data{};

  bool brs() const { return fd && (fd_flags & kFdFlagBrs) != 0; }
  bool esi() const { return fd && (fd_flags & kFdFlagEsi) != 0; }
  std::string_view interface_name() const { return {iface.data(), iface_length}; }
  // Sets the interface (false, unchanged, when empty, too long or containing blanks/controls).
  bool set_interface(std::string_view name);
  // The raw DLC field as on the wire (len8_dlc if set, else the length's DLC code).
  uint8_t dlc() const;
};

// Same frame, same time, same interface and direction; bytes past `length` are not compared.
bool operator==(const LogFrame& a, const LogFrame& b);

// hal::CanFrame conversion (time in microseconds; error frames and len8_dlc have no place there:
// to_can_frame() of an error frame gives a frame validate_frame() refuses only by chance, so
// callers skip error frames first).
hal::CanFrame to_can_frame(const LogFrame& f);
LogFrame from_can_frame(const hal::CanFrame& f, std::string_view iface);

// Why a line (or, at decode, a frame) was refused. Kept in one enum so readers, the decoder and
// the summary count them alike.
enum class ErrorKind : uint8_t {
  malformed,      // not "(time) iface id#data": missing parenthesis, field, '#', stray text
  bad_timestamp,  // the time is not secs.frac with 1..10 and 1..9 digits
  bad_interface,  // interface name longer than 31 characters
  bad_id,         // not 3 or 8 hex digits, or wider than 11/29 bits, or flag bits set
  bad_hex,        // a character that is not a hex digit where data or flags belong
  bad_length,     // odd number of data digits, more than 8/64 bytes, FD length not a DLC step,
                  // remote length above 8
  bad_dlc,        // a len8_dlc suffix ('_' + digit) that is not 9..F or not after 8 bytes
  binary,         // control characters or non-ASCII bytes in the line (binary garbage)
  line_too_long,  // a line longer than the reader's limit (no newline in sight)
  truncated,      // the last line ends without a newline and does not parse
  non_monotonic,  // the time is earlier than the previous frame's (the frame itself is valid)
  unknown_id,     // decode: no protocol message with this identifier (incl. extended, remote)
  wrong_length,   // decode: the message exists, the length is neither its classic nor FD one
  out_of_range,   // decode: a signal's raw value outside its limits
  bad_enum,       // decode: an enum signal outside its values
  io_error,       // reading the file failed
};
inline constexpr std::size_t kErrorKindCount = static_cast<std::size_t>(ErrorKind::io_error) + 1;

std::string_view to_string(ErrorKind kind);

// Per-kind counters.
struct ErrorCounts {
  std::array<uint64_t, kErrorKindCount> by_kind{};
  void add(ErrorKind k) { ++by_kind[static_cast<std::size_t>(k)]; }
  uint64_t operator[](ErrorKind k) const { return by_kind[static_cast<std::size_t>(k)]; }
  uint64_t total() const;
};

struct ParseResult {
  bool ok = true;
  ErrorKind kind = ErrorKind::malformed;
  const char* message = "";  // static text saying what was wrong
  std::size_t column = 0;    // 1-based column of the problem in the line (0: the whole line)
};

// Parses one line (without its '\n'; a trailing '\r' is allowed). An empty or all-blank line is
// not a frame: the caller skips it (is_blank_line). `out` is complete only when ok.
ParseResult parse_line(std::string_view line, LogFrame& out);

bool is_blank_line(std::string_view line);

// The bytes parse_canonical_line may read.
inline constexpr std::size_t kCanonicalPeek = 64;
// A line as candump -L writes it at the start of `text` (kCanonicalPeek readable bytes, the line
// and what follows): parsed into `out` (what parse_line gives for it) and its length to the '\n'
// returned, without a search for the newline first; 0 when it is no such line (then split it
// off and parse_line it).
std::size_t parse_canonical_line(const char* text, LogFrame& out);

// Writes `f` as candump -L does ("(%010lu.%06lu) iface id#data", 9 fraction digits when the time
// has sub-microsecond digits, " R"/" T" when the direction is known) and a '\n' into `out`
// (at least kMaxFormattedLine bytes). Returns the bytes written.
std::size_t format_line(const LogFrame& f, char* out);

}  // namespace tjc::can_log
