// jointctl's exit status for a host-library error (the tools' convention:
// tool_common/exit_codes.hpp, docs/JOINTCTL.md "Exit status"), shared by every subcommand.
#pragma once

#include "joint_client.hpp"
#include "tool_common/exit_codes.hpp"

namespace tjc::jointctl {

inline int exit_code(client::ErrorCode c) {
  switch (c) {
    case client::ErrorCode::timeout:
      return tools::kNoAnswer;
    case client::ErrorCode::refused:
      return tools::kRefused;
    case client::ErrorCode::fault:
      return tools::kFault;
    case client::ErrorCode::transport:
      return tools::kTransport;
    case client::ErrorCode::invalid_argument:
      return tools::kUsage;
    case client::ErrorCode::mismatch:
      return tools::kMismatch;
  }
  return tools::kNegative;
}

}  // namespace tjc::jointctl
