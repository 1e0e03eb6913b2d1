// The candump line grammar: every frame kind parsed and written back exactly as candump -L
// writes it, and every kind of bad line refused with its error kind and column.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include "can_replay/candump_format.hpp"

namespace {

using namespace tjc::can_log;

LogFrame parse_ok(std::string_view line) {
  LogFrame f;
  const ParseResult r = parse_line(line, f);
  EXPECT_TRUE(r.ok) << line << ": " << r.message;
  return f;
}

std::string format(const LogFrame& f) {
  char buf[kMaxFormattedLine];
  return std::string(buf, format_line(f, buf));
}

ParseResult parse_bad(std::string_view line) {
  LogFrame f;
  return parse_line(line, f);
}

TEST(CandumpFormat, ClassicFrame) {
  const LogFrame f = parse_ok("(1700000000.123456) can0 123#DEADBEEF");
  EXPECT_EQ(f.timestamp_ns, 1'700'000'000'123'456'000ull);
  EXPECT_EQ(f.interface_name(), "can0");
  EXPECT_EQ(f.id, 0x123u);
  EXPECT_FALSE(f.extended || f.fd || f.remote || f.error);
  ASSERT_EQ(f.length, 4);
  EXPECT_EQ(f.data[0], 0xDE);
  EXPECT_EQ(f.data[3], 0xEF);
  EXPECT_EQ(f.direction, Direction::unknown);
  EXPECT_EQ(format(f), "(1700000000.123456) can0 123#DEADBEEF\n");
}

TEST(CandumpFormat, ExtendedZeroLengthAndLowercase) {
  const LogFrame f = parse_ok("(0.5) vcan1 1fffffff#");
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x1FFFFFFFu);
  EXPECT_EQ(f.length, 0);
  EXPECT_EQ(f.timestamp_ns, 500'000'000u);
  EXPECT_EQ(format(f), "(0000000000.500000) vcan1 1FFFFFFF#\n");
  const LogFrame small = parse_ok("(1.000000) can0 00000123#ab.cd");
  EXPECT_TRUE(small.extended);
  EXPECT_EQ(small.id, 0x123u);
  EXPECT_EQ(small.length, 2);
  EXPECT_EQ(format(small), "(0000000001.000000) can0 00000123#ABCD\n");
}

TEST(CandumpFormat, RemoteFrames) {
  LogFrame f = parse_ok("(1.000000) can0 123#R");
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.length, 0);
  EXPECT_EQ(format(f), "(0000000001.000000) can0 123#R\n");
  f = parse_ok("(1.000000) can0 12345678#r5");
  EXPECT_TRUE(f.remote && f.extended);
  EXPECT_EQ(f.length, 5);
  EXPECT_EQ(format(f), "(0000000001.000000) can0 12345678#R5\n");
  f = parse_ok("(1.000000) can0 123#R8_C");
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(f.len8_dlc, 0xC);
  EXPECT_EQ(format(f), "(0000000001.000000) can0 123#R8_C\n");
}

TEST(CandumpFormat, FdFramesKeepTheirFlags) {
  LogFrame f = parse_ok("(1.000001) can0 123##1001122334455667788990011");
  EXPECT_TRUE(f.fd);
  EXPECT_TRUE(f.brs());
  EXPECT_FALSE(f.esi());
  EXPECT_EQ(f.length, 12);
  EXPECT_EQ(format(f), "(0000000001.000001) can0 123##1001122334455667788990011\n");
  f = parse_ok("(1.000001) can0 1ABCDEF0##3");
  EXPECT_TRUE(f.extended && f.fd && f.brs() && f.esi());
  EXPECT_EQ(f.length, 0);
  f = parse_ok("(1.000001) can0 123##5.11.22");  // FDF set (newer kernels), separators
  EXPECT_EQ(f.fd_flags, 5);
  EXPECT_TRUE(f.brs());
  EXPECT_EQ(f.length, 2);
  EXPECT_EQ(format(f), "(0000000001.000001) can0 123##51122\n");
}

TEST(CandumpFormat, ErrorFrames) {
  const LogFrame f = parse_ok("(1.000000) can0 20000080#0000000000000000");
  EXPECT_TRUE(f.error);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.id, 0x80u);
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(format(f), "(0000000001.000000) can0 20000080#0000000000000000\n");
  const LogFrame empty = parse_ok("(1.000000) can0 20000004#");  // python-can writes no data
  EXPECT_TRUE(empty.error);
  EXPECT_EQ(empty.length, 0);
}

TEST(CandumpFormat, Len8Dlc) {
  const LogFrame f = parse_ok("(1.000000) can0 123#1122334455667788_B");
  EXPECT_EQ(f.length, 8);
  EXPECT_EQ(f.len8_dlc, 0xB);
  EXPECT_EQ(f.dlc(), 0xB);
  EXPECT_EQ(format(f), "(0000000001.000000) can0 123#1122334455667788_B\n");
}

TEST(CandumpFormat, DirectionNanosecondsBlanksAndCrlf) {
  LogFrame f = parse_ok("  (1700000000.123456789)\tcan0  123#01 T \r");
  EXPECT_EQ(f.direction, Direction::tx);
  EXPECT_EQ(f.timestamp_ns, 1'700'000'000'123'456'789ull);
  EXPECT_EQ(format(f), "(1700000000.123456789) can0 123#01 T\n");
  f = parse_ok("(1.5) can0 123#R R");  // remote request received
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.direction, Direction::rx);
}

struct BadLine {
  const char* line;
  ErrorKind kind;
  std::size_t column;
};

class CandumpBadLine : public ::testing::TestWithParam<BadLine> {};

TEST_P(CandumpBadLine, IsRefusedWithItsKindAndColumn) {
  const BadLine& b = GetParam();
  const ParseResult r = parse_bad(b.line);
  EXPECT_FALSE(r.ok) << b.line;
  EXPECT_EQ(r.kind, b.kind) << b.line << ": " << r.message << " (got " << to_string(r.kind) << ")";
  if (b.column != 0) {
    EXPECT_EQ(r.column, b.column) << b.line << ": " << r.message;
  }
}

INSTANTIATE_TEST_SUITE_P(
    All, CandumpBadLine,
    ::testing::Values(BadLine{"1.0 can0 123#00", ErrorKind::malformed, 1},
                      BadLine{"(1.0) can0", ErrorKind::malformed, 0},
                      BadLine{"(1.0) can0 123", ErrorKind::malformed, 0},
                      BadLine{"(1.0) can0 123#00 X", ErrorKind::malformed, 19},
                      BadLine{"(1.0) can0 123#00 R extra", ErrorKind::malformed, 0},
                      BadLine{"(1) can0 123#00", ErrorKind::bad_timestamp, 3},
                      BadLine{"(.5) can0 123#00", ErrorKind::bad_timestamp, 0},
                      BadLine{"(12345678901.0) can0 123#00", ErrorKind::bad_timestamp, 0},
                      BadLine{"(1.0123456789) can0 123#00", ErrorKind::bad_timestamp, 0},
                      BadLine{"(1.0 can0 123#00", ErrorKind::bad_timestamp, 0},
                      BadLine{"(1.0) can0123456789012345678901234567890 123#00",
                              ErrorKind::bad_interface, 7},
                      BadLine{"(1.0) can0 800#00", ErrorKind::bad_id, 12},
                      BadLine{"(1.0) can0 12#00", ErrorKind::bad_id, 12},
                      BadLine{"(1.0) can0 1234#00", ErrorKind::bad_id, 12},
                      BadLine{"(1.0) can0 1G3#00", ErrorKind::bad_id, 13},
                      BadLine{"(1.0) can0 40000123#00", ErrorKind::bad_id, 12},
                      BadLine{"(1.0) can0 123#0G", ErrorKind::bad_hex, 17},
                      BadLine{"(1.0) can0 123##X00", ErrorKind::bad_hex, 17},
                      BadLine{"(1.0) can0 123#RZ", ErrorKind::bad_hex, 17},
                      BadLine{"(1.0) can0 123#012", ErrorKind::bad_length, 0},
                      BadLine{"(1.0) can0 123#112233445566778899", ErrorKind::bad_length, 32},
                      BadLine{"(1.0) can0 123##0112233445566778899", ErrorKind::bad_length, 0},
                      BadLine{"(1.0) can0 123#R9", ErrorKind::bad_length, 17},
                      BadLine{"(1.0) can0 123#11_B", ErrorKind::bad_dlc, 0},
                      BadLine{"(1.0) can0 123#1122334455667788_7", ErrorKind::bad_dlc, 0},
                      BadLine{"(1.0) can0 123#1122334455667788_", ErrorKind::bad_dlc, 0},
                      BadLine{"(1.0) can0 123##01122334455667788_B", ErrorKind::bad_dlc, 0},
                      BadLine{"(1.0) can0 20000080#R", ErrorKind::malformed, 0},
                      BadLine{"(1.0) can0 20000080##100", ErrorKind::malformed, 0},
                      BadLine{"(1.0) can0 123#11..22", ErrorKind::malformed, 0},
                      BadLine{"", ErrorKind::malformed, 1}));

// candump -L's own lines take a fast path in parse_line; the same frame spelt so that it cannot
// (a leading blank, a CR, nine fraction digits, two blanks, a direction) goes the general way.
// Both must give the same frame, and lines the fast path refuses the general way's error.
TEST(CandumpFormat, CanonicalLinesParseAsTheirOtherSpellings) {
  std::mt19937 rng(24);
  const char* const kIfaces[] = {"can0", "c", "vcan12", "abcdefg", "abcdefgh"};
  for (int k = 0; k < 4000; ++k) {
    const unsigned id = rng() % 0x800;
    const std::size_t bytes = rng() % 9;
    std::string data;
    for (std::size_t b = 0; b < bytes; ++b) {
      char hex[3];
      std::snprintf(hex, sizeof hex, k % 3 == 0 ? "%02x" : "%02X",
                    static_cast<unsigned>(rng() % 256));
      data += hex;
    }
    char head[64];
    const unsigned long secs = k % 5 == 0 ? rng() % 1000 : 1'700'000'000ul + rng() % 100000;
    const unsigned long micros = rng() % 1'000'000;
    const char* const iface = kIfaces[k % 5];
    std::snprintf(head, sizeof head, "(%010lu.%06lu) %s %03X#", secs, micros, iface, id);
    const std::string line = head + data;
    char other[64];
    std::snprintf(other, sizeof other, "(%010lu.%06lu000)  %s\t%03X#", secs, micros, iface, id);
    const LogFrame fast = parse_ok(line);
    EXPECT_EQ(fast, parse_ok(" " + line + "\r")) << line;
    EXPECT_EQ(fast, parse_ok(std::string(other) + data)) << line;
    LogFrame rx = parse_ok(line + " R");
    EXPECT_EQ(rx.direction, Direction::rx);
    rx.direction = Direction::unknown;
    EXPECT_EQ(fast, rx) << line;
    EXPECT_EQ(fast.timestamp_ns, secs * 1'000'000'000ull + micros * 1000ull);
    EXPECT_EQ(fast.id, id);
    EXPECT_EQ(fast.length, bytes);
    if (k % 3 != 0) {  // upper-case hex: candump's own text
      EXPECT_EQ(format(fast), line + "\n");
    }
  }
  // What the fast path turns away, the general way refuses for its own reason.
  const std::pair<const char*, ErrorKind> kBad[] = {
      {"(1700000000.000001) can0 800#00", ErrorKind::bad_id},
      {"(1700000000.000001) can0 123#001", ErrorKind::bad_length},
      {"(1700000000.000001) can0 123#001122334455667788", ErrorKind::bad_length},
      {"(1700000000.000001) can0 123#00G1", ErrorKind::bad_hex},
      {"(1700000000.00000x) can0 123#0011", ErrorKind::bad_timestamp},
      {"(1700000000.000001) can0 123#0011 X", ErrorKind::malformed},
      {"(1700000000.000001) can0 12G#0011", ErrorKind::bad_id},
  };
  for (const auto& [line, kind] : kBad) {
    const ParseResult r = parse_bad(line);
    EXPECT_FALSE(r.ok) << line;
    EXPECT_EQ(r.kind, kind) << line;
  }
}

TEST(CandumpFormat, HalFrameConversionKeepsFlags) {
  LogFrame f = parse_ok("(2.000003) can1 123##3AABB");
  const tjc::hal::CanFrame c = to_can_frame(f);
  EXPECT_TRUE(c.fd && c.brs && c.esi);
  EXPECT_EQ(c.timestamp_us, 2'000'003u);
  EXPECT_EQ(c.length, 2);
  const LogFrame back = from_can_frame(c, "can1");
  EXPECT_EQ(back, f);
}

}  // namespace
