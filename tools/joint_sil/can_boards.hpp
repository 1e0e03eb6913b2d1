// `joint_sil --can IFACE --node N[,M...]`: simulated joint boards on a SocketCAN interface, in
// real time, answering exactly as a board would (the same Joint and CanEndpoint as the MCU).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sil_config.hpp"

namespace tjc::sil {

struct CanBoardsOptions {
  std::string interface;
  std::vector<uint8_t> nodes;
  bool fd = false;
  double duration_s = 0;  // 0: until SIGINT or SIGTERM
  bool quiet = false;
  bool link_locked = false;
  std::vector<std::string> param_stores;  // empty, or one parameter flash file per node
  // Empty, or one boot flash file per node: the joint then has a bootloader and an application
  // slot in that file (booted_board.hpp) and takes firmware updates (jointctl update).
  std::vector<std::string> boot_flashes;
};

// Returns the process exit status (0; 2 for a bad configuration or parameter file; 6 when the
// interface cannot be used).
int run_boards_on_can(const SilConfig& config, control::Compensation compensation,
                      const CanBoardsOptions& options);

}  // namespace tjc::sil
