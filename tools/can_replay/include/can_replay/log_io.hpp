// Streaming candump log reader and writer: constant memory (one buffer, a line at a time), line
// numbers in every error, errors counted by kind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "can_replay/candump_format.hpp"

namespace tjc::can_log {

enum class ReadStatus : uint8_t {
  frame,  // `frame` holds the next frame
  error,  // error() says what and where; with error().frame_valid the frame is usable too
  end,    // no more lines
};

struct LogError {
  uint64_t line = 0;  // 1-based line number (0: not tied to a line, e.g. an open failure)
  ErrorKind kind = ErrorKind::malformed;
  std::string_view message;  // static text, or the reader's own buffer until the next call
  std::size_t column = 0;    // 1-based column, 0 when not known
  bool frame_valid = false;  // non_monotonic: the frame was parsed and is returned as well
};

struct ReaderOptions {
  // Read buffer (lines must fit in it); 256 KiB keeps it and the output's in L2 (faster than 1
  // MiB).
  std::size_t buffer_bytes = std::size_t{1} << 18;
  std::size_t max_line_bytes = 4096;  // longer lines are one line_too_long error
  bool check_monotonic = true;        // report time going backwards
};

class LogReader {
 public:
  explicit LogReader(const ReaderOptions& options = {});
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  // Reads the file at `path` ("-": standard input). False with open_error() when it cannot be
  // opened.
  bool open_file(const std::string& path);
  // Reads `text` (which must outlive the reader's use of it).
  void open_memory(std::string_view text);
  const std::string& open_error() const { return open_error_; }

  // Back to the first line (counters and line numbers restart; error counts are kept). False for
  // a pipe or standard input.
  bool rewind();

  // The next frame or error. Blank lines are skipped silently.
  ReadStatus next(LogFrame& frame);
  const LogError& error() const { return error_; }

  uint64_t line_number() const { return line_; }
  uint64_t frames() const { return frames_; }
  uint64_t bytes_consumed() const { return consumed_; }
  uint64_t size_bytes() const { return size_; }  // 0 when unknown (a pipe)
  const ErrorCounts& error_counts() const { return counts_; }

 private:
  // Gives the next line (without '\n'); false at the end. Sets *complete=false for a last line
  // without newline, *too_long for a line over the limit (its bytes are skipped).
  bool next_line(std::string_view& line, bool& complete, bool& too_long);
  bool fill();
  ReadStatus report(ErrorKind kind, std::string_view message, std::size_t column, bool frame_valid);
  // A parsed frame: counted, its time checked against the previous frame's.
  ReadStatus accept(const LogFrame& frame);

  ReaderOptions options_;
  int fd_ = -1;
  bool own_fd_ = false;
  bool seekable_ = false;
  std::unique_ptr<char[]> buffer_;
  const char* data_ = nullptr;  // start of unread bytes
  std::size_t avail_ = 0;       // unread bytes at data_
  bool eof_ = false;
  std::string_view memory_;
  bool from_memory_ = false;
  uint64_t line_ = 0;
  uint64_t frames_ = 0;
  uint64_t consumed_ = 0;
  uint64_t size_ = 0;
  bool have_last_time_ = false;
  uint64_t last_time_ns_ = 0;
  LogError error_;
  ErrorCounts counts_;
  std::string open_error_;
  std::string message_;     // a pending read error, reported after the last line
  std::string error_text_;  // composed error messages (error().message points here)
};

// Buffered output to a file descriptor: one write(2) per buffer (256 KiB by default, see
// ReaderOptions), no iostreams.
class OutputBuffer {
 public:
  explicit OutputBuffer(std::size_t capacity = std::size_t{1} << 18);
  ~OutputBuffer();
  OutputBuffer(const OutputBuffer&) = delete;
  OutputBuffer& operator=(const OutputBuffer&) = delete;

  // "-" is standard output. False with error() when the file cannot be created.
  bool open_file(const std::string& path);
  // Collects everything in memory instead (tests): see str().
  void open_string();
  const std::string& str() const { return string_; }

  // Room for at least `n` more bytes at the returned pointer; commit(n) after writing them.
  char* reserve(std::size_t n) {
    if (capacity_ - used_ < n) flush_buffer();
    return buffer_.get() + used_;
  }
  void commit(std::size_t n) { used_ += n; }
  // From now on every byte reserve() hands out holds `c` until written: the buffer is filled
  // with it now and again after each flush (the wide CSV's empty columns are then skipped, not
  // written).
  void set_fill(char c);
  bool filled() const { return fill_; }
  void write(std::string_view s);
  void put(char c) {
    *reserve(1) = c;
    ++used_;
  }
  // Writes out what is buffered; false (with error(), naming the file) if a write failed (sticky).
  bool flush();
  // Flushes and closes the file; false with error() if a write or close(2) failed. Idempotent.
  bool close();
  const std::string& error() const { return error_; }

 private:
  void flush_buffer();
  static constexpr std::size_t kFillSlack = 256;

  std::unique_ptr<char[]> buffer_;
  std::size_t capacity_;
  std::size_t used_ = 0;
  int fd_ = -1;
  bool own_fd_ = false;
  bool to_string_ = false;
  bool fill_ = false;
  char fill_byte_ = 0;
  std::string string_;
  std::string path_;
  std::string error_;
};

// Writes frames in candump -L format.
class LogWriter {
 public:
  explicit LogWriter(OutputBuffer& out) : out_(out) {}
  void write(const LogFrame& f) { out_.commit(format_line(f, out_.reserve(kMaxFormattedLine))); }

 private:
  OutputBuffer& out_;
};

}  // namespace tjc::can_log
