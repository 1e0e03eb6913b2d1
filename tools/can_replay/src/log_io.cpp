// Streaming reader and buffered writer for candump logs (POSIX read/write, one buffer each).
#include "can_replay/log_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>

#include "word_ops.hpp"

namespace tjc::can_log {

namespace {

bool has_binary_bytes(std::string_view line) {
  for (const char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && c != '\t' && c != '\r') || u >= 0x7F) return true;
  }
  return false;
}

// The first '\n' in p[0..n), or nullptr: eight bytes at a time over a log line's usual length
// (no library call per line), memchr past it.
const char* find_newline(const char* p, std::size_t n) {
  std::size_t i = 0;
  for (; n - i >= 8 && i < 128; i += 8) {
    const uint64_t z = word::zero_bytes(word::load8(p + i) ^ (word::kOnes * '\n'));
    if (z != 0) return p + i + static_cast<std::size_t>(std::countr_zero(z)) / 8;
  }
  return static_cast<const char*>(std::memchr(p + i, '\n', n - i));
}

}  // namespace

// ---- LogReader
// ------------------------------------------------------------------------------------

LogReader::LogReader(const ReaderOptions& options) : options_(options) {
  if (options_.max_line_bytes < 64) options_.max_line_bytes = 64;
  if (options_.buffer_bytes < 2 * options_.max_line_bytes) {
    options_.buffer_bytes = 2 * options_.max_line_bytes;
  }
}

LogReader::~LogReader() {
  if (own_fd_ && fd_ >= 0) ::close(fd_);
}

bool LogReader::open_file(const std::string& path) {
  if (own_fd_ && fd_ >= 0) ::close(fd_);
  own_fd_ = false;
  from_memory_ = false;
  if (path == "-") {
    fd_ = STDIN_FILENO;
  } else {
    fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) {
      open_error_ = "cannot open " + path + ": " + std::strerror(errno);
      return false;
    }
    own_fd_ = true;
  }
  struct stat st {};
  seekable_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  size_ = seekable_ ? static_cast<uint64_t>(st.st_size) : 0;
  if (!buffer_) buffer_ = std::make_unique_for_overwrite<char[]>(options_.buffer_bytes);
  data_ = buffer_.get();
  avail_ = 0;
  eof_ = false;
  line_ = frames_ = consumed_ = 0;
  have_last_time_ = false;
  return true;
}

void LogReader::open_memory(std::string_view text) {
  if (own_fd_ && fd_ >= 0) ::close(fd_);
  own_fd_ = false;
  fd_ = -1;
  from_memory_ = true;
  seekable_ = true;
  memory_ = text;
  size_ = text.size();
  data_ = text.data();
  avail_ = text.size();
  eof_ = true;
  line_ = frames_ = consumed_ = 0;
  have_last_time_ = false;
}

bool LogReader::rewind() {
  if (!seekable_) return false;
  if (from_memory_) {
    open_memory(memory_);
    return true;
  }
  if (::lseek(fd_, 0, SEEK_SET) != 0) return false;
  data_ = buffer_.get();
  avail_ = 0;
  eof_ = false;
  line_ = frames_ = consumed_ = 0;
  have_last_time_ = false;
  return true;
}

bool LogReader::fill() {
  if (eof_ || from_memory_) return false;
  char* const base = buffer_.get();
  if (avail_ > 0 && data_ != base) std::memmove(base, data_, avail_);
  data_ = base;
  for (;;) {
    const ssize_t n = ::read(fd_, base + avail_, options_.buffer_bytes - avail_);
    if (n > 0) {
      avail_ += static_cast<std::size_t>(n);
      return true;
    }
    if (n == 0) {
      eof_ = true;
      return false;
    }
    if (errno == EINTR) continue;
    message_ = std::string("read failed: ") + std::strerror(errno);
    eof_ = true;
    return false;
  }
}

bool LogReader::next_line(std::string_view& line, bool& complete, bool& too_long) {
  complete = true;
  too_long = false;
  bool skipping = false;  // inside a line longer than the limit: drop bytes up to its newline
  for (;;) {
    const char* const nl = avail_ > 0 ? find_newline(data_, avail_) : nullptr;
    if (nl != nullptr) {
      const auto len = static_cast<std::size_t>(nl - data_);
      line = std::string_view(data_, len);
      data_ += len + 1;
      avail_ -= len + 1;
      consumed_ += len + 1;
      ++line_;
      if (skipping || len > options_.max_line_bytes) {
        too_long = true;
        line = {};
      }
      return true;
    }
    if (eof_ || (!from_memory_ && avail_ >= options_.max_line_bytes)) {
      if (avail_ == 0 && !skipping) return false;
      if (eof_) {
        line = std::string_view(data_, avail_);
        consumed_ += avail_;
        data_ += avail_;
        ++line_;
        complete = false;
        if (skipping || avail_ > options_.max_line_bytes) {
          too_long = true;
          line = {};
        }
        avail_ = 0;
        return true;
      }
      // Too long and more to come: drop what we have and keep looking for the newline.
      skipping = true;
      consumed_ += avail_;
      data_ = buffer_.get();
      avail_ = 0;
    }
    fill();
  }
}

ReadStatus LogReader::report(ErrorKind kind, std::string_view message, std::size_t column,
                             bool frame_valid) {
  counts_.add(kind);
  error_ = LogError{line_, kind, message, column, frame_valid};
  return ReadStatus::error;
}

ReadStatus LogReader::next(LogFrame& frame) {
  // candump -L's own lines parsed where they are, their end found by the parser.
  if (avail_ >= kCanonicalPeek) {
    const std::size_t n = parse_canonical_line(data_, frame);
    if (n != 0) {
      data_ += n + 1;
      avail_ -= n + 1;
      consumed_ += n + 1;
      ++line_;
      return accept(frame);
    }
  }
  for (;;) {
    std::string_view line;
    bool complete = true;
    bool too_long = false;
    if (!next_line(line, complete, too_long)) {
      if (!message_.empty()) {  // a read error ends the file early: report it once
        error_text_ = message_;
        message_.clear();
        return report(ErrorKind::io_error, error_text_, 0, false);
      }
      return ReadStatus::end;
    }
    if (too_long) {
      return report(ErrorKind::line_too_long, "line longer than the limit (binary data?)", 0,
                    false);
    }
    if ((line.empty() || line[0] != '(') && is_blank_line(line)) continue;
    const ParseResult r = parse_line(line, frame);
    if (!r.ok) {
      if (has_binary_bytes(line)) {
        return report(ErrorKind::binary, "control or non-ASCII bytes in the line (binary data?)",
                      r.column, false);
      }
      if (!complete) {
        error_text_ = std::string("last line has no newline and does not parse: ") + r.message;
        return report(ErrorKind::truncated, error_text_, r.column, false);
      }
      return report(r.kind, r.message, r.column, false);
    }
    return accept(frame);
  }
}

ReadStatus LogReader::accept(const LogFrame& frame) {
  ++frames_;
  if (options_.check_monotonic && have_last_time_ && frame.timestamp_ns < last_time_ns_) {
    last_time_ns_ = frame.timestamp_ns;
    return report(ErrorKind::non_monotonic, "timestamp earlier than the previous frame's", 2, true);
  }
  have_last_time_ = true;
  last_time_ns_ = frame.timestamp_ns;
  return ReadStatus::frame;
}

// ---- OutputBuffer
// ---------------------------------------------------------------------------------

OutputBuffer::OutputBuffer(std::size_t capacity)
    : buffer_(std::make_unique_for_overwrite<char[]>(capacity < 4096 ? 4096 : capacity)),
      capacity_(capacity < 4096 ? 4096 : capacity) {}

OutputBuffer::~OutputBuffer() {
  close();
}

bool OutputBuffer::close() {
  flush();
  if (own_fd_ && fd_ >= 0 && ::close(fd_) != 0 && error_.empty()) {
    error_ = path_ + ": close failed: " + std::strerror(errno);
  }
  own_fd_ = false;
  fd_ = -1;
  return error_.empty();
}

bool OutputBuffer::open_file(const std::string& path) {
  to_string_ = false;
  if (path == "-") {
    fd_ = STDOUT_FILENO;
    path_ = "standard output";
    return true;
  }
  path_ = path;
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    error_ = "cannot create " + path + ": " + std::strerror(errno);
    return false;
  }
  own_fd_ = true;
  return true;
}

void OutputBuffer::open_string() {
  to_string_ = true;
  string_.clear();
}

void OutputBuffer::set_fill(char c) {
  flush_buffer();
  fill_ = true;
  fill_byte_ = c;
  std::memset(buffer_.get(), c, capacity_);
}

void OutputBuffer::write(std::string_view s) {
  while (!s.empty()) {
    const std::size_t room = capacity_ - used_;
    if (room == 0) {
      flush_buffer();
      continue;
    }
    const std::size_t n = s.size() < room ? s.size() : room;
    std::memcpy(buffer_.get() + used_, s.data(), n);
    used_ += n;
    s.remove_prefix(n);
  }
}

void OutputBuffer::flush_buffer() {
  if (used_ == 0) return;
  if (to_string_) {
    string_.append(buffer_.get(), used_);
  } else if (fd_ >= 0 && error_.empty()) {
    const char* p = buffer_.get();
    std::size_t left = used_;
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error_ = path_ + ": write failed: " + std::strerror(errno);
        break;
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  // What was written, and past it what an appender's last block copy may have touched (a slot of
  // at most 64 bytes past its text): the rest still holds the fill.
  if (fill_) std::memset(buffer_.get(), fill_byte_, std::min(capacity_, used_ + kFillSlack));
  used_ = 0;
}

bool OutputBuffer::flush() {
  flush_buffer();
  return error_.empty();
}

}  // namespace tjc::can_log
