// Helper programs (the plotters) run with an argv through posix_spawn, never a shell: a path with
// quotes or $(...) reaches the helper as it is written.
#pragma once

#include <string>
#include <vector>

namespace tjc::tools {

struct SpawnOptions {
  bool quiet = false;  // the helper's stdout and stderr to /dev/null
};

// Runs argv[0] (a path, or a name looked up in PATH) with argv and waits. Empty when it exited 0;
// else what went wrong ("cannot run /usr/bin/python3: ...", "... exited with status 1").
std::string run_helper(const std::vector<std::string>& argv, const SpawnOptions& options = {});

}  // namespace tjc::tools
