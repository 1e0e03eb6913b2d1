#include "cmd_params_toml.hpp"

#include <cstdio>
#include <vector>

#include "param_toml.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"

namespace tjc::jointctl {

namespace p = protocol;

void add_params_toml(CLI::App& app, CLI::App& params, ParamsToml& options) {
  params.add_option("--format", options.format, "table, or toml (a file `load` reads back)")
      ->check(CLI::IsMember({"table", "toml"}));
  options.load = app.add_subcommand(
      "load", "write a parameter file (params --format toml, or joint_sil's shared keys)");
  options.load->add_option("file", options.file, "TOML parameter file")->required();
  options.load->add_flag("--store", options.store,
                         "then store the parameters in non-volatile memory");
}

client::Status print_params_toml(client::JointClient& c, uint8_t node) {
  const auto values = client::read_file_params(c, node);
  if (!values) return values.error();
  const auto version = c.get_param(node, static_cast<uint16_t>(p::ParamId::firmware_version));
  if (!version) return version.error();
  char head[128];
  std::snprintf(head, sizeof head, "node %u, firmware_version %u, spec_hash 0x%08x", node,
                version->bits, p::kSpecHash);
  const std::string text = client::format_params_toml(
      *values, {"tjc joint parameters (jointctl params --format toml)", head,
                "Load with: jointctl load FILE [--store]. Keys shared with joint_sil's",
                "configuration use its names; the others are in [board]."});
  std::fwrite(text.data(), 1, text.size(), stdout);
  return client::Done{};
}

int run_load(client::JointClient& c, uint8_t node, const ParamsToml& options,
             client::Status* status) {
  std::string text;
  if (std::string e = tools::read_regular_file(options.file, tools::kMaxConfigBytes, &text);
      !e.empty()) {
    std::fprintf(stderr, "jointctl: load: %s\n", e.c_str());
    return tools::kInput;
  }
  const auto compensation = client::read_compensation(c, node);
  if (!compensation) {
    *status = compensation.error();
    return tools::kOk;
  }
  const client::ParsedParamFile parsed =
      client::parse_params_toml(text, options.file, *compensation);
  if (!parsed.issues.empty()) {
    for (const auto& i : parsed.issues) {
      std::fprintf(stderr, "jointctl: %s\n", i.to_string().c_str());
    }
    std::fprintf(stderr, "jointctl: load: %s refused, nothing written\n", options.file.c_str());
    return tools::kInput;
  }
  *status = client::write_params(c, node, parsed.entries, options.file, options.store);
  if (*status) {
    std::printf("loaded %zu parameters from %s%s\n", parsed.entries.size(), options.file.c_str(),
                options.store ? ", stored" : "");
  }
  return tools::kOk;
}

}  // namespace tjc::jointctl
