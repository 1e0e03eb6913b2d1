// Files the tools read and write, checked: an output that cannot be written is an error naming
// the file (never a silent rc 0), an output never replaces an input, a configuration is a bounded
// regular file (not a directory, a FIFO or /dev/zero).
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace tjc::tools {

// Configuration and scenario files are small; anything larger is refused, not read.
inline constexpr std::size_t kMaxConfigBytes = std::size_t{1} << 20;

// Reads a whole regular file of at most max_bytes into *text. Empty on success, else a message
// naming the file ("PATH: is a directory", "PATH: not a regular file (a FIFO)", ...).
std::string read_regular_file(const std::string& path, std::size_t max_bytes, std::string* text);

// For streamed inputs (candump logs): a regular file or a FIFO/pipe, "-" for standard input;
// refused: directories and devices (/dev/zero would be an endless read). Empty when acceptable.
std::string check_stream_input(const std::string& path);

// For a file a tool reads if it is there and creates if not (joint_sil --param-store): empty when
// it is missing or a regular file; else a message naming it ("PATH: is a directory", ...).
std::string check_regular_or_missing(const std::string& path);

// True when both paths name the same existing file (device and inode, not the spelling).
bool same_file(const std::string& a, const std::string& b);

// Empty, or a message when `output` is one of `inputs` (checked before anything is truncated).
std::string check_not_an_input(const std::string& output, const std::vector<std::string>& inputs,
                               std::string_view option = "output");

// A text output file, every write checked. "-" is standard output. The first failure is kept
// (sticky) and names the file; close() reports failures of the last flush and of close(2).
class OutputFile {
 public:
  OutputFile() = default;
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;
  ~OutputFile();

  // False with error() when the file cannot be created, or when it is one of `inputs`.
  bool open(const std::string& path, const std::vector<std::string>& inputs = {});
  bool is_open() const { return file_ != nullptr; }
  void write(std::string_view s);
  void printf(const char* format, ...) __attribute__((format(printf, 2, 3)));
  bool flush();
  // Flushes and closes; false with error() if anything since open() failed. Idempotent.
  bool close();
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }

 private:
  void fail(const char* what, int err);

  std::FILE* file_ = nullptr;
  bool own_ = false;
  std::string path_;
  std::string error_;
};

// At exit, standard output is flushed and checked: `tool > /dev/full` exits kOutput with a
// message instead of 0. Call once at the start of main.
void check_stdout_at_exit(const char* tool);

// Writes `text` to `path` as one checked file: empty on success, else the message.
std::string write_text_file(const std::string& path, std::string_view text,
                            const std::vector<std::string>& inputs = {});

}  // namespace tjc::tools
