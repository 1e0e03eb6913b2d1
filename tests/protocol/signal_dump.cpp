// Prints the codec's compiled-in tables (kMessages, kSignals, kEnumValues) as JSON, for
// check_dbc.py to compare with the DBC files. Doubles are printed with 17 significant digits so
// they parse back to the same value.
#include <cstdio>
#include <string_view>

#include "protocol/protocol.hpp"

namespace {

using namespace tjc::protocol;

void str(std::string_view s) {
  std::putchar('"');
  for (const char c : s) {
    if (c == '"' || c == '\\') std::putchar('\\');
    std::putchar(c);
  }
  std::putchar('"');
}

const char* type_name(SignalType t) {
  switch (t) {
    case SignalType::scaled:
      return "scaled";
    case SignalType::integer:
      return "integer";
    case SignalType::enumeration:
      return "enum";
    case SignalType::boolean:
      return "bool";
    case SignalType::float32:
      return "float32";
  }
  return "?";
}

const char* scope_name(NodeScope s) {
  switch (s) {
    case NodeScope::unicast:
      return "unicast";
    case NodeScope::broadcast:
      return "broadcast";
    case NodeScope::any:
      return "any";
  }
  return "?";
}

}  // namespace

int main() {
  std::printf("{\"spec_hash\": %u, \"messages\": [\n", static_cast<unsigned>(kSpecHash));
  for (std::size_t i = 0; i < kMessages.size(); ++i) {
    const MessageInfo& m = kMessages[i];
    std::printf("  {\"name\": ");
    str(m.name);
    std::printf(
        ", \"function\": %u, \"direction\": \"%s\", \"nodes\": \"%s\", \"classic_length\": %u, "
        "\"fd_length\": %u, \"rate_hz\": %u}%s\n",
        unsigned{m.function},
        m.direction == Direction::host_to_joint ? "host->joint" : "joint->host",
        scope_name(m.nodes), unsigned{m.classic_length}, unsigned{m.fd_length}, unsigned{m.rate_hz},
        i + 1 < kMessages.size() ? "," : "");
  }
  std::printf("], \"signals\": [\n");
  for (std::size_t i = 0; i < kSignals.size(); ++i) {
    const SignalInfo& s = kSignals[i];
    std::printf("  {\"message\": ");
    str(s.message);
    std::printf(", \"name\": ");
    str(s.name);
    std::printf(
        ", \"start\": %u, \"length\": %u, \"little_endian\": %s, \"signed\": %s, \"type\": \"%s\", "
        "\"fd_only\": %s, \"scale\": %.17g, \"offset\": %.17g, \"min\": %.17g, \"max\": %.17g, "
        "\"unit\": ",
        unsigned{s.start}, unsigned{s.length}, s.little_endian ? "true" : "false",
        s.is_signed ? "true" : "false", type_name(s.type), s.fd_only ? "true" : "false", s.scale,
        s.offset, s.min, s.max);
    str(s.unit);
    std::printf(", \"enum\": ");
    str(s.enum_name);
    std::printf("}%s\n", i + 1 < kSignals.size() ? "," : "");
  }
  std::printf("], \"enum_values\": [\n");
  for (std::size_t i = 0; i < kEnumValues.size(); ++i) {
    const EnumValueInfo& e = kEnumValues[i];
    std::printf("  {\"enum\": ");
    str(e.enum_name);
    std::printf(", \"name\": ");
    str(e.name);
    std::printf(", \"value\": %u}%s\n", unsigned{e.value}, i + 1 < kEnumValues.size() ? "," : "");
  }
  std::printf("]}\n");
  return 0;
}
