// Runs a tool as a test would from a shell: the command line (the tool's path and its arguments,
// paths without spaces), its output (stderr joined to stdout unless join_stderr is false: then it
// goes to the test's own stderr) and its exit status (-1: it did not exit).
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace tjc::test {

struct Outcome {
  int status;
  std::string out;
};

inline Outcome run_command(const std::string& command_line, bool join_stderr = true) {
  const std::string cmd = command_line + (join_stderr ? " 2>&1" : "");
  FILE* pipe = popen(cmd.c_str(), "r");
  EXPECT_NE(pipe, nullptr) << cmd;
  if (pipe == nullptr) return {-1, {}};
  std::string out;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

}  // namespace tjc::test
