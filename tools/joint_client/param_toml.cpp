#include "param_toml.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>

namespace tjc::client {

namespace p = protocol;

namespace {

// control::Compensation's values (firmware/control/joint_controller.hpp).
constexpr std::array<std::string_view, 3> kCompensations{"none", "dob", "friction"};

// The spec's enum reaction, in value order.
const std::vector<std::string_view>& reactions() {
  static const std::vector<std::string_view> names = [] {
    std::vector<std::string_view> v;
    for (const p::EnumValueInfo& e : p::kEnumValues) {
      if (e.enum_name != "reaction") continue;
      if (v.size() <= e.value) v.resize(e.value + 1u);
      v[e.value] = e.name;
    }
    return v;
  }();
  return names;
}

// Parameters whose key is joint_sil's. "{gains}" stands for gains.<compensation>.
struct SharedKey {
  std::string_view param;
  std::string_view key;
};
constexpr std::array<SharedKey, 22> kShared{{
    {"torque_ref_limit_nm", "controller.torque_ref_limit_nm"},
    {"pi_output_max_nm", "controller.motor_torque_limit_nm"},
    {"dob_nominal_inertia_kg_m2", "controller.dob.nominal_inertia_kg_m2"},
    {"dob_nominal_damping_nm_s_per_rad", "controller.dob.nominal_damping_nm_s_per_rad"},
    {"dob_filter_time_constant_s", "controller.dob.filter_time_constant_s"},
    {"dob_estimate_limit_nm", "controller.dob.estimate_limit_nm"},
    {"pi_kp", "{gains}.torque_kp"},
    {"pi_ki", "{gains}.torque_ki"},
    {"pd_kp_nm_per_rad", "{gains}.position_kp"},
    {"pd_kd_nm_s_per_rad", "{gains}.position_kd"},
    {"command_timeout_s", "safety.command_timeout_s"},
    {"command_timeout_reaction", "safety.command_timeout_reaction"},
    {"heartbeat_timeout_s", "safety.heartbeat_timeout_s"},
    {"heartbeat_reaction", "safety.heartbeat_reaction"},
    {"limit_fault_reaction", "safety.limit_fault_reaction"},
    {"damping_nm_s_per_rad", "safety.damping_nm_s_per_rad"},
    {"quick_stop_hold_velocity_rad_s", "safety.quick_stop_hold_velocity_rad_s"},
    {"max_joint_torque_nm", "limits.max_joint_torque_nm"},
    {"max_link_velocity_rad_s", "limits.max_link_velocity_rad_s"},
    {"min_angle_rad", "limits.min_angle_rad"},
    {"max_angle_rad", "limits.max_angle_rad"},
    {"angle_margin_rad", "limits.angle_margin_rad"},
}};

bool carried(const p::ParamInfo& info) {
  const auto id = static_cast<p::ParamId>(info.id);
  return info.writable && id != p::ParamId::node_id && id != p::ParamId::store_parameters;
}

std::string shortest_float(float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";  // a TOML float, not an integer
  return s;
}

std::string range_text(const p::ParamInfo& info) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%g..%g", info.min, info.max);
  std::string s = buf;
  if (!info.unit.empty()) s += " " + std::string(info.unit);
  return s;
}

// The value of one TOML leaf as the parameter's bits, or the reason it is not one.
std::optional<uint32_t> bits_of(const p::ParamInfo& info, const toml::node& node,
                                std::string* why) {
  const std::span<const std::string_view> labels = param_enum_labels(info);
  if (!labels.empty()) {
    const auto* s = node.as_string();
    std::string names;
    for (const std::string_view l : labels)
      names += (names.empty() ? "\"" : ", \"") + std::string(l) + "\"";
    if (s == nullptr) {
      *why = "expects one of " + names;
      return std::nullopt;
    }
    const auto it = std::find(labels.begin(), labels.end(), s->get());
    if (it == labels.end()) {
      *why = "\"" + s->get() + "\" is not one of " + names;
      return std::nullopt;
    }
    const auto bits = static_cast<uint32_t>(it - labels.begin());
    if (!p::param_value_in_range(info, bits)) {
      *why = "\"" + s->get() + "\" is outside the parameter's range " + range_text(info);
      return std::nullopt;
    }
    return bits;
  }
  uint32_t bits = 0;
  switch (info.type) {
    case p::ParamType::boolean: {
      const auto* b = node.as_boolean();
      if (b == nullptr) {
        *why = "expects true or false";
        return std::nullopt;
      }
      return b->get() ? 1u : 0u;
    }
    case p::ParamType::float32: {
      double v = 0;
      if (const auto* f = node.as_floating_point()) {
        v = f->get();
      } else if (const auto* i = node.as_integer()) {
        v = static_cast<double>(i->get());
      } else {
        *why = "expects a number";
        return std::nullopt;
      }
      if (!std::isfinite(v) || v < info.min || v > info.max) {
        *why = shortest_float(static_cast<float>(v)) + " is outside " + range_text(info);
        return std::nullopt;
      }
      bits = p::param_bits(static_cast<float>(v));
      break;
    }
    case p::ParamType::int32:
    case p::ParamType::uint8:
    case p::ParamType::uint16:
    case p::ParamType::uint32: {
      const auto* i = node.as_integer();
      if (i == nullptr) {
        *why = "expects an integer";
        return std::nullopt;
      }
      const int64_t v = i->get();
      if (static_cast<double>(v) < info.min || static_cast<double>(v) > info.max) {
        *why = std::to_string(v) + " is outside " + range_text(info);
        return std::nullopt;
      }
      bits = info.type == p::ParamType::int32 ? p::param_bits(static_cast<int32_t>(v))
                                              : static_cast<uint32_t>(v);
      break;
    }
  }
  if (!p::param_value_in_range(info, bits)) {
    *why = "is outside " + range_text(info);
    return std::nullopt;
  }
  return bits;
}

int line_of(const toml::node& n) {
  return static_cast<int>(n.source().begin.line);
}

}  // namespace

std::span<const std::string_view> param_enum_labels(const p::ParamInfo& info) {
  const std::string_view name = info.name;
  if (name == "compensation") return kCompensations;
  constexpr std::string_view kReaction = "_reaction";
  if (name.size() > kReaction.size() && name.substr(name.size() - kReaction.size()) == kReaction) {
    return reactions();
  }
  return {};
}

std::string param_toml_value(const p::ParamInfo& info, uint32_t bits) {
  const std::span<const std::string_view> labels = param_enum_labels(info);
  if (!labels.empty() && bits < labels.size()) return "\"" + std::string(labels[bits]) + "\"";
  switch (info.type) {
    case p::ParamType::boolean:
      return bits != 0 ? "true" : "false";
    case p::ParamType::float32:
      return shortest_float(p::param_float(bits));
    case p::ParamType::int32:
      return std::to_string(p::param_int(bits));
    case p::ParamType::uint8:
    case p::ParamType::uint16:
    case p::ParamType::uint32:
      return std::to_string(bits);
  }
  return std::to_string(bits);
}

std::string param_toml_key(const p::ParamInfo& info, std::string_view compensation) {
  if (!carried(info)) return {};
  for (const SharedKey& k : kShared) {
    if (k.param != info.name) continue;
    std::string key(k.key);
    if (key.rfind("{gains}", 0) == 0) {
      key = "gains." + std::string(compensation) + key.substr(7);
    }
    return key;
  }
  return "board." + std::string(info.name);
}

std::string format_params_toml(std::span<const ParamValue> values,
                               const std::vector<std::string>& header) {
  std::string compensation = "dob";
  for (const ParamValue& v : values) {
    if (v.info->name == "compensation" && v.bits < kCompensations.size()) {
      compensation = kCompensations[v.bits];
    }
  }
  // Sections in a fixed order, keys in parameter order within each.
  struct Line {
    std::string key, value;
    const p::ParamInfo* info;
  };
  std::map<std::string, std::vector<Line>> sections;
  std::vector<std::string> order;
  for (const ParamValue& v : values) {
    const std::string key = param_toml_key(*v.info, compensation);
    if (key.empty()) continue;
    const size_t dot = key.rfind('.');
    const std::string section = key.substr(0, dot);
    if (sections.find(section) == sections.end()) order.push_back(section);
    sections[section].push_back({key.substr(dot + 1), param_toml_value(*v.info, v.bits), v.info});
  }
  std::ostringstream out;
  for (const std::string& h : header) out << "# " << h << "\n";
  for (const std::string& section : order) {
    out << "\n[" << section << "]\n";
    for (const Line& l : sections[section]) {
      out << l.key << " = " << l.value;
      if (!l.info->unit.empty() && param_enum_labels(*l.info).empty())
        out << "  # " << l.info->unit;
      out << "\n";
    }
  }
  return out.str();
}

std::string ParamFileIssue::to_string() const {
  std::string s = file.empty() ? "<parameters>" : file;
  if (line > 0) s += ":" + std::to_string(line);
  return s + ": " + message;
}

ParsedParamFile parse_params_toml(std::string_view text, const std::string& file_name,
                                  std::string_view board_compensation) {
  ParsedParamFile out;
  toml::table root;
  try {
    root = toml::parse(text, file_name);
  } catch (const toml::parse_error& e) {
    out.issues.push_back(
        {file_name, static_cast<int>(e.source().begin.line), std::string(e.description())});
    return out;
  }
  // The gain set the file's [gains.<name>] goes to: its own board.compensation, else the board's.
  std::string compensation(board_compensation);
  if (const auto* c = root["board"]["compensation"].as_string()) {
    if (std::find(kCompensations.begin(), kCompensations.end(), c->get()) != kCompensations.end()) {
      compensation = c->get();
    }
  }
  // key -> parameter, for every parameter a file may carry.
  std::map<std::string, const p::ParamInfo*> keys;
  for (const p::ParamInfo& info : p::kParameters) {
    if (const std::string k = param_toml_key(info, compensation); !k.empty()) keys[k] = &info;
  }
  const auto walk = [&](const auto& self, const toml::table& table,
                        const std::string& prefix) -> void {
    for (const auto& [k, node] : table) {
      const std::string key =
          prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
      if (const auto* sub = node.as_table()) {
        self(self, *sub, key);
        continue;
      }
      const int line = line_of(node);
      const auto it = keys.find(key);
      if (it == keys.end()) {
        std::string why = "unknown key '" + key + "'";
        const p::ParamInfo* named = JointClient::find_param(std::string(k.str()));
        if (key.rfind("gains.", 0) == 0 && key.rfind("gains." + compensation + ".", 0) != 0) {
          why += " (a board holds one gain set: this file loads [gains." + compensation + "])";
        } else if (named != nullptr && !carried(*named)) {
          why += " (" + std::string(named->name) + " is not loadable)";
        } else {
          why += " (not a joint parameter)";
        }
        out.issues.push_back({file_name, line, why});
        continue;
      }
      std::string why;
      const std::optional<uint32_t> bits = bits_of(*it->second, node, &why);
      if (!bits) {
        out.issues.push_back({file_name, line, key + ": " + why});
        continue;
      }
      out.entries.push_back({it->second, *bits, key, line});
    }
  };
  walk(walk, root, "");
  std::sort(
      out.entries.begin(), out.entries.end(),
      [](const ParamFileEntry& a, const ParamFileEntry& b) { return a.info->id < b.info->id; });
  // toml++ tables are ordered by key: report in the file's order.
  std::stable_sort(
      out.issues.begin(), out.issues.end(),
      [](const ParamFileIssue& a, const ParamFileIssue& b) { return a.line < b.line; });
  if (!out.issues.empty()) out.entries.clear();
  return out;
}

Result<std::vector<ParamValue>> read_file_params(JointClient& client, uint8_t node) {
  std::vector<ParamValue> values;
  for (const p::ParamInfo& info : p::kParameters) {
    if (!carried(info)) continue;
    Result<ParamValue> v = client.get_param(node, info.id);
    if (!v) return v.error();
    values.push_back(*v);
  }
  return values;
}

Result<std::string> read_compensation(JointClient& client, uint8_t node) {
  const Result<ParamValue> v =
      client.get_param(node, static_cast<uint16_t>(p::ParamId::compensation));
  if (!v) return v.error();
  if (v->bits >= kCompensations.size()) {
    return ClientError{ErrorCode::mismatch,
                       "compensation " + std::to_string(v->bits) + " is not one this host knows"};
  }
  return std::string(kCompensations[v->bits]);
}

Status write_params(JointClient& client, uint8_t node, std::span<const ParamFileEntry> entries,
                    const std::string& file_name, bool store) {
  size_t written = 0;
  for (const ParamFileEntry& e : entries) {
    const Result<ParamValue> v = client.set_param(node, e.info->id, e.bits);
    if (!v) {
      return ClientError{
          v.error().code,
          ParamFileIssue{file_name, e.line, e.key + ": " + v.error().message}.to_string() + " (" +
              std::to_string(written) + " of " + std::to_string(entries.size()) +
              " parameters written before it)"};
    }
    ++written;
  }
  if (store) {
    const Result<ParamValue> v =
        client.set_param(node, static_cast<uint16_t>(p::ParamId::store_parameters), 1);
    if (!v) return v.error();
  }
  return Done{};
}

}  // namespace tjc::client
