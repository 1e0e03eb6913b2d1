// jointctl's parameter backup and restore: `params --format toml` prints every parameter a file
// carries as TOML (tools/joint_client/param_toml.hpp), `load FILE [--store]` writes such a file
// back. A file with an unknown key, a wrong type or a value out of range is refused whole (each
// issue with file:line, exit 8) before anything is written.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "joint_client.hpp"

namespace tjc::jointctl {

struct ParamsToml {
  std::string format = "table";  // params --format
  CLI::App* load = nullptr;
  std::string file;
  bool store = false;
};

// Adds --format to `params` and the `load` subcommand to `app`.
void add_params_toml(CLI::App& app, CLI::App& params, ParamsToml& options);

// params --format toml: the TOML on standard output.
client::Status print_params_toml(client::JointClient& c, uint8_t node);

// load: tools::kInput with the issues on stderr when the file is refused; bus and joint
// errors in *status.
int run_load(client::JointClient& c, uint8_t node, const ParamsToml& options,
             client::Status* status);

}  // namespace tjc::jointctl
