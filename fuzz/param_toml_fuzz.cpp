// libFuzzer target: arbitrary text into the parameter file parser (tjc::client::
// parse_params_toml, tools/joint_client/param_toml.hpp: `jointctl load`, tjc load_config).
// Properties (a violation traps):
// - parse_params_toml returns, never throws; with issues there is nothing to write;
// - without issues, the entries formatted as a file parse back to the same parameters and bits.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "param_toml.hpp"

namespace {

namespace client = tjc::client;

[[noreturn]] void violated() {
  __builtin_trap();
}

client::ParsedParamFile parse_no_throw(const std::string& text) {
  try {
    return client::parse_params_toml(text, "fuzz.toml", "dob");
  } catch (...) {
    violated();  // jointctl's main() does not catch it
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const client::ParsedParamFile parsed = parse_no_throw(text);
  if (!parsed.issues.empty()) {
    if (!parsed.entries.empty()) violated();
    for (const auto& i : parsed.issues) {
      if (i.message.empty() || i.line < 0) violated();
    }
    return 0;
  }
  std::vector<client::ParamValue> values;
  for (const auto& e : parsed.entries) values.push_back({e.info, e.bits});
  const client::ParsedParamFile again = parse_no_throw(client::format_params_toml(values, {}));
  if (!again.issues.empty() || again.entries.size() != parsed.entries.size()) violated();
  for (std::size_t i = 0; i < again.entries.size(); ++i) {
    if (again.entries[i].info != parsed.entries[i].info ||
        again.entries[i].bits != parsed.entries[i].bits) {
      violated();
    }
  }
  return 0;
}
