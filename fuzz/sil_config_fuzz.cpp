// libFuzzer target: arbitrary text into the SIL's TOML configuration parser
// (tjc::sil::parse_config, tools/joint_sil/sil_config.hpp). joint_sil's main() catches no
// exception around load_config_file(), so any exception escaping parse_config would end the
// program with std::terminate: the contract checked here is "errors come back as values".
// Properties (a violation traps):
// - parse_config returns, never throws; each issue has a message and a line >= 0;
// - with issues, `out` is left as it was; without, the configuration prints (to_toml) to text
//   that parses back without issues to the same configuration (prints the same again).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "sil_config.hpp"

namespace {

using tjc::sil::ConfigIssue;
using tjc::sil::SilConfig;

[[noreturn]] void violated() {
  __builtin_trap();
}

std::vector<ConfigIssue> parse_no_throw(const std::string& text, const SilConfig& base,
                                        SilConfig* out) {
  try {
    return tjc::sil::parse_config(text, "fuzz.toml", base, out);
  } catch (...) {
    violated();  // escapes to joint_sil's main(), which does not catch it
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static const SilConfig base = tjc::sil::default_config();
  static const std::string base_text = tjc::sil::to_toml(base);
  const std::string text(reinterpret_cast<const char*>(data), size);
  SilConfig out = base;
  const std::vector<ConfigIssue> issues = parse_no_throw(text, base, &out);
  for (const ConfigIssue& i : issues) {
    if (i.message.empty() || i.line < 0) violated();
  }
  const std::string printed = tjc::sil::to_toml(out);
  if (!issues.empty()) {
    if (printed != base_text) violated();  // out must not be written
    return 0;
  }
  SilConfig again = base;
  if (!parse_no_throw(printed, base, &again).empty()) violated();
  if (tjc::sil::to_toml(again) != printed) violated();
  return 0;
}
