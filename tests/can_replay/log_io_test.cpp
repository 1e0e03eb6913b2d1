// The streaming reader: line numbers and kinds of every error, blank lines, truncated and
// over-long lines, time going backwards, strict stop, reading across buffer refills, rewind; the
// writer's output read back.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "can_replay/log_io.hpp"

namespace {

using namespace tjc::can_log;

struct Event {
  ReadStatus status;
  uint64_t line;
  ErrorKind kind;
  LogFrame frame;
};

std::vector<Event> read_all(LogReader& r) {
  std::vector<Event> out;
  LogFrame f;
  for (;;) {
    const ReadStatus s = r.next(f);
    if (s == ReadStatus::end) break;
    Event e{s, r.line_number(), s == ReadStatus::error ? r.error().kind : ErrorKind::malformed, f};
    if (s == ReadStatus::error) {
      EXPECT_EQ(r.error().line, r.line_number());
    }
    out.push_back(e);
    if (out.size() > 10000) break;
  }
  return out;
}

TEST(LogReader, ReportsEveryErrorWithItsLineAndCountsByKind) {
  const std::string text =
      "(1.000000) can0 123#00\n"        // 1 ok
      "\n"                              // 2 blank: skipped
      "(1.000100) can0 12G#00\n"        // 3 bad_id
      "(1.000200) can0 123#0\n"         // 4 bad_length
      "garbage\n"                       // 5 malformed
      "(1.000300) can0 123#\x01\xff\n"  // 6 binary
      "(0.999000) can0 124#01\n"        // 7 non_monotonic, frame valid
      "(1.000400) can0 125#02\n"        // 8 ok
      "(1.000500) can0 126#0";          // 9 truncated (no newline, does not parse)
  LogReader r;
  r.open_memory(text);
  const std::vector<Event> ev = read_all(r);
  ASSERT_EQ(ev.size(), 8u);
  EXPECT_EQ(ev[0].status, ReadStatus::frame);
  EXPECT_EQ(ev[0].line, 1u);
  EXPECT_EQ(ev[1].line, 3u);
  EXPECT_EQ(ev[1].kind, ErrorKind::bad_id);
  EXPECT_EQ(ev[2].line, 4u);
  EXPECT_EQ(ev[2].kind, ErrorKind::bad_length);
  EXPECT_EQ(ev[3].line, 5u);
  EXPECT_EQ(ev[3].kind, ErrorKind::malformed);
  EXPECT_EQ(ev[4].line, 6u);
  EXPECT_EQ(ev[4].kind, ErrorKind::binary);
  EXPECT_EQ(ev[5].line, 7u);
  EXPECT_EQ(ev[5].kind, ErrorKind::non_monotonic);
  EXPECT_EQ(ev[5].frame.id, 0x124u);
  EXPECT_EQ(ev[6].status, ReadStatus::frame);
  EXPECT_EQ(ev[6].line, 8u);
  EXPECT_EQ(ev[6].frame.id, 0x125u);
  EXPECT_EQ(ev[7].line, 9u);
  EXPECT_EQ(ev[7].kind, ErrorKind::truncated);
  const ErrorCounts& c = r.error_counts();
  EXPECT_EQ(c.total(), 6u);
  EXPECT_EQ(c[ErrorKind::non_monotonic], 1u);
  EXPECT_EQ(c[ErrorKind::truncated], 1u);
  EXPECT_EQ(r.frames(), 3u);  // 1, 7 and 8
}

TEST(LogReader, LastLineWithoutNewlineIsFineWhenItParses) {
  LogReader r;
  r.open_memory("(1.0) can0 123#00\n(2.0) can0 124#01");
  const std::vector<Event> ev = read_all(r);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[1].status, ReadStatus::frame);
  EXPECT_EQ(ev[1].frame.id, 0x124u);
}

TEST(LogReader, OverLongAndNewlineFreeBinaryIsOneErrorPerLine) {
  ReaderOptions o;
  o.buffer_bytes = 256;
  o.max_line_bytes = 100;
  const std::string path =
      ::testing::TempDir() + "can_log_long_" + std::to_string(::getpid()) + ".log";
  {
    std::ofstream f(path, std::ios::binary);
    f << "(1.0) can0 123#00\n";
    for (int i = 0; i < 5000; ++i) f << static_cast<char>('A' + i % 26);  // 5000 bytes, one line
    f << "\n(2.0) can0 124#01\n";
    for (int i = 0; i < 3000; ++i)
      f << static_cast<char>((i * 37) % 256 == 10 ? 0 : (i * 37) % 256);  // no newline
  }
  LogReader r(o);
  ASSERT_TRUE(r.open_file(path));
  const std::vector<Event> ev = read_all(r);
  ASSERT_EQ(ev.size(), 4u);
  EXPECT_EQ(ev[0].frame.id, 0x123u);
  EXPECT_EQ(ev[1].kind, ErrorKind::line_too_long);
  EXPECT_EQ(ev[1].line, 2u);
  EXPECT_EQ(ev[2].frame.id, 0x124u);
  EXPECT_EQ(ev[2].line, 3u);
  EXPECT_EQ(ev[3].status, ReadStatus::error);
  EXPECT_GE(ev[3].line, 4u);
  std::filesystem::remove(path);
}

TEST(LogReader, SmallBufferFileReadsLikeMemory) {
  std::string text;
  for (int i = 0; i < 500; ++i) {
    char line[96];
    std::snprintf(line, sizeof line, "(%d.%06d) can%d %03X#%02X%s\n", 100 + i / 1000, i, i % 3,
                  i & 0x7FF, i & 0xFF, i % 7 == 0 ? " R" : "");
    text += line;
    if (i % 50 == 0) text += "junk line\r\n";
  }
  const std::string path =
      ::testing::TempDir() + "can_log_small_" + std::to_string(::getpid()) + ".log";
  {
    std::ofstream f(path, std::ios::binary);
    f << text;
  }
  ReaderOptions o;
  o.buffer_bytes = 128;
  o.max_line_bytes = 64;
  LogReader file(o);
  ASSERT_TRUE(file.open_file(path));
  LogReader mem;
  mem.open_memory(text);
  const std::vector<Event> a = read_all(file);
  const std::vector<Event> b = read_all(mem);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), 510u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].status, b[i].status) << i;
    EXPECT_EQ(a[i].line, b[i].line) << i;
    if (a[i].status == ReadStatus::frame) {
      EXPECT_EQ(a[i].frame, b[i].frame) << i;
    }
  }
  // Rewind starts over with line numbers from 1.
  ASSERT_TRUE(file.rewind());
  LogFrame f;
  ASSERT_EQ(file.next(f), ReadStatus::frame);
  EXPECT_EQ(file.line_number(), 1u);
  EXPECT_EQ(f.id, 0u);
  std::filesystem::remove(path);
}

TEST(LogWriter, WrittenFramesReadBackIdentically) {
  std::vector<LogFrame> frames;
  const char* lines[] = {"(1700000000.000001) can0 123#DEADBEEF",
                         "(1700000000.000002) can1 1FFFFFFF#R",
                         "(1700000000.000003) can0 7FF#R8_F R",
                         ("(1700000000.000004) can0 000##3"
                          "00112233445566778899AABBCCDDEEFF"),
                         "(1700000000.000005) can0 20000004#0004000000000000",
                         "(1700000000.000006) can0 456#1122334455667788_9 T",
                         "(1700000000.000006500) vcan0 00000001##1"};
  for (const char* l : lines) {
    LogFrame f;
    ASSERT_TRUE(parse_line(l, f).ok) << l;
    frames.push_back(f);
  }
  OutputBuffer out(4096);
  out.open_string();
  LogWriter w(out);
  for (int rep = 0; rep < 100; ++rep) {  // more than one buffer's worth
    for (LogFrame f : frames) {
      f.timestamp_ns += static_cast<uint64_t>(rep) * 1'000'000u;
      w.write(f);
    }
  }
  ASSERT_TRUE(out.flush());
  LogReader r;
  r.open_memory(out.str());
  LogFrame f;
  for (int rep = 0; rep < 100; ++rep) {
    for (LogFrame expect : frames) {
      expect.timestamp_ns += static_cast<uint64_t>(rep) * 1'000'000u;
      ASSERT_EQ(r.next(f), ReadStatus::frame) << r.error().message;
      EXPECT_EQ(f, expect);
    }
  }
  EXPECT_EQ(r.next(f), ReadStatus::end);
  EXPECT_EQ(r.error_counts().total(), 0u);
}

TEST(LogReader, MissingFileIsAnErrorValue) {
  LogReader r;
  EXPECT_FALSE(r.open_file("/nonexistent/dir/x.log"));
  EXPECT_NE(r.open_error().find("/nonexistent/dir/x.log"), std::string::npos);
}

}  // namespace
