// A joint's parameters as a TOML file (backup and restore: `jointctl params --format toml`,
// `jointctl load`, tjc.Joint.save_config / load_config). Keys the SIL's configuration also has use
// its names and sections (tools/joint_sil/sil_config.cpp: [gains.<compensation>], [controller],
// [controller.dob], [safety], [limits]), so gains tuned in joint_sil load onto a board unchanged;
// the other writable parameters are in [board] by their parameter names. Enums are written as
// their labels, floats in the shortest form that reads back as the same float32.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "joint_client.hpp"

namespace tjc::client {

// The labels of an enum-valued parameter (the *_reaction parameters: the spec's enum reaction;
// compensation: none, dob, friction), index = value; empty for the others.
std::span<const std::string_view> param_enum_labels(const protocol::ParamInfo& info);

// The value as it is written in the TOML file and shown by Python: a label, true/false, an
// integer or the shortest float that reads back as the same float32.
std::string param_toml_value(const protocol::ParamInfo& info, uint32_t bits);

// Where a parameter goes in the file: "gains.dob.torque_kp", "board.telemetry_fast_divider";
// empty for the parameters a file does not carry (read-only, node_id, store_parameters).
std::string param_toml_key(const protocol::ParamInfo& info, std::string_view compensation);

// The file for these values (every parameter a file carries, as read from one joint).
// `header`: comment lines put at the top (without the leading "# ").
std::string format_params_toml(std::span<const ParamValue> values,
                               const std::vector<std::string>& header);

struct ParamFileIssue {
  std::string file;
  int line = 0;
  std::string message;
  std::string to_string() const;  // "joint.toml:12: ..."
};

struct ParamFileEntry {
  const protocol::ParamInfo* info = nullptr;
  uint32_t bits = 0;
  std::string key;
  int line = 0;
};

struct ParsedParamFile {
  std::vector<ParamFileEntry> entries;  // in parameter-id order (compensation before gains)
  std::vector<ParamFileIssue> issues;   // any issue: the file is refused whole
};

// Parses a parameter file. `board_compensation` names the gain set [gains.<name>] loads into
// when the file has no board.compensation of its own.
ParsedParamFile parse_params_toml(std::string_view text, const std::string& file_name,
                                  std::string_view board_compensation);

// Every parameter a file carries, read from `node`.
Result<std::vector<ParamValue>> read_file_params(JointClient& client, uint8_t node);

// The joint's compensation label (which [gains.<name>] a file loads into).
Result<std::string> read_compensation(JointClient& client, uint8_t node);

// Writes the entries in order (then store_parameters when `store`). A refusal names the key and
// its line; the entries before it are written.
Status write_params(JointClient& client, uint8_t node, std::span<const ParamFileEntry> entries,
                    const std::string& file_name, bool store);

}  // namespace tjc::client
