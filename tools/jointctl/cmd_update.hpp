// `jointctl update FILE --node N [--node M ...] [--force]`: a firmware update over CAN, joint by
// joint (tools/update/updater.hpp); `jointctl update --inspect FILE`: the image's header and
// whether it would be accepted, without a bus.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>
#include <vector>

#include "host_bus.hpp"

namespace tjc::jointctl {

struct UpdateCommand {
  CLI::App* app = nullptr;
  std::string file;
  std::vector<int> nodes;
  bool force = false;
  bool inspect = false;
  unsigned window = 3;
};

std::unique_ptr<UpdateCommand> add_update_command(CLI::App& parent);
// True when `update --inspect` is all the command line asks for (no bus needed).
bool update_inspect_only(const CLI::App& parent, const UpdateCommand& u);
int run_update_inspect(const UpdateCommand& u);
// `default_node`: the global --node, when the subcommand names none.
int run_update(const UpdateCommand& u, client::HostBus& bus, bool fd, int default_node);

}  // namespace tjc::jointctl
