#include "tool_common/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdarg>
#include <cstdlib>
#include <cstring>

#include "tool_common/exit_codes.hpp"

namespace tjc::tools {

namespace {

const char* kind_of(mode_t mode) {
  if (S_ISDIR(mode)) return "is a directory";
  if (S_ISFIFO(mode)) return "is a FIFO or pipe, not a regular file";
  if (S_ISCHR(mode)) return "is a character device, not a regular file";
  if (S_ISBLK(mode)) return "is a block device, not a regular file";
  if (S_ISSOCK(mode)) return "is a socket, not a regular file";
  return "is not a regular file";
}

}  // namespace

std::string read_regular_file(const std::string& path, std::size_t max_bytes, std::string* text) {
  // O_NONBLOCK: opening a FIFO with no writer must not hang before fstat refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return path + ": cannot open: " + std::strerror(errno);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    return path + ": cannot stat: " + std::strerror(err);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return path + ": " + kind_of(st.st_mode);
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    ::close(fd);
    return path + ": larger than " + std::to_string(max_bytes) + " bytes";
  }
  text->clear();
  char buf[8192];
  for (;;) {
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return path + ": read failed: " + std::strerror(err);
    }
    if (n == 0) break;
    // The size can change under us (or be 0 for /proc files): the cap holds for what is read.
    if (text->size() + static_cast<std::size_t>(n) > max_bytes) {
      ::close(fd);
      return path + ": larger than " + std::to_string(max_bytes) + " bytes";
    }
    text->append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return {};
}

std::string check_stream_input(const std::string& path) {
  if (path == "-") return {};
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return path + ": cannot open: " + std::strerror(errno);
  if (S_ISREG(st.st_mode) || S_ISFIFO(st.st_mode)) return {};
  return path + ": " + kind_of(st.st_mode);
}

std::string check_regular_or_missing(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return {};
    return path + ": cannot open: " + std::strerror(errno);
  }
  if (S_ISREG(st.st_mode)) return {};
  return path + ": " + kind_of(st.st_mode);
}

bool same_file(const std::string& a, const std::string& b) {
  if (a == "-" || b == "-") return false;
  struct stat sa {
  }, sb{};
  if (::stat(a.c_str(), &sa) != 0 || ::stat(b.c_str(), &sb) != 0) return false;
  return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

std::string check_not_an_input(const std::string& output, const std::vector<std::string>& inputs,
                               std::string_view option) {
  for (const std::string& in : inputs) {
    if (!in.empty() && same_file(output, in)) {
      return std::string(option) + " " + output + " is the input " + in +
             ": refusing to overwrite it";
    }
  }
  return {};
}

OutputFile::~OutputFile() {
  close();
}

bool OutputFile::open(const std::string& path, const std::vector<std::string>& inputs) {
  close();
  error_.clear();
  path_ = path == "-" ? "standard output" : path;
  if (std::string e = check_not_an_input(path, inputs, "the output"); !e.empty()) {
    error_ = std::move(e);
    return false;
  }
  if (path == "-") {
    file_ = stdout;
    own_ = false;
    return true;
  }
  file_ = std::fopen(path.c_str(), "we");
  if (file_ == nullptr) {
    fail("cannot create", errno);
    return false;
  }
  own_ = true;
  return true;
}

void OutputFile::fail(const char* what, int err) {
  if (error_.empty()) error_ = path_ + ": " + what + ": " + std::strerror(err);
}

void OutputFile::write(std::string_view s) {
  if (file_ == nullptr || !error_.empty() || s.empty()) return;
  if (std::fwrite(s.data(), 1, s.size(), file_) != s.size()) fail("write failed", errno);
}

void OutputFile::printf(const char* format, ...) {
  if (file_ == nullptr || !error_.empty()) return;
  std::va_list args;
  va_start(args, format);
  const int n = std::vfprintf(file_, format, args);
  va_end(args);
  if (n < 0) fail("write failed", errno);
}

bool OutputFile::flush() {
  if (file_ != nullptr && error_.empty() && std::fflush(file_) != 0) fail("write failed", errno);
  return error_.empty();
}

bool OutputFile::close() {
  if (file_ == nullptr) return error_.empty();
  flush();
  if (own_ && std::fclose(file_) != 0) fail("close failed", errno);
  file_ = nullptr;
  own_ = false;
  return error_.empty();
}

namespace {
const char* g_stdout_tool = "tool";
extern "C" void check_stdout() {
  // std::cout is synchronised with stdio (the default), so this covers both.
  if (std::fflush(stdout) != 0 || std::ferror(stdout) != 0) {
    std::fprintf(stderr, "%s: standard output: write failed: %s\n", g_stdout_tool,
                 std::strerror(errno != 0 ? errno : EIO));
    std::_Exit(kOutput);
  }
}
}  // namespace

void check_stdout_at_exit(const char* tool) {
  g_stdout_tool = tool;
  std::atexit(check_stdout);
}

std::string write_text_file(const std::string& path, std::string_view text,
                            const std::vector<std::string>& inputs) {
  OutputFile out;
  if (!out.open(path, inputs)) return out.error();
  out.write(text);
  out.close();
  return out.error();
}

}  // namespace tjc::tools
