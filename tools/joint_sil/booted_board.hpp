// A simulated joint with a bootloader (`joint_sil --can IFACE --boot-flash FILE`): a file-backed
// flash holds the application slot (firmware/boot, the F405's sectors 0-4 in shape: sector 0 the
// bootloader's, 1-4 the slot), and every start goes through the boot decision as on the board.
// A valid image "runs" as the SIL board (SilBoard, with the image's firmware version and the SIL
// board id); otherwise, or after update_command enter_bootloader, the bootloader's loop
// (BootloaderNode) takes the bus. The image's bytes are not executed: the slot, the header and
// the update protocol are what is simulated. The application confirms its trial after its first
// heartbeat period (100 ms), as the board's does after its first heartbeat.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "boot/bootloader.hpp"
#include "boot/bootloader_node.hpp"
#include "sil_board.hpp"

namespace tjc::sil {

inline constexpr boot::SlotLayout kSilSlot{1, 4, boot::kStm32f405Slot.load_address,
                                           boot::kStm32f405Slot.max_image_bytes,
                                           boot::kBoardSilJoint};
// The boot flash file's sectors: the F405's first five.
inline std::vector<uint32_t> sil_boot_sectors() {
  return {16384, 16384, 16384, 16384, 65536};
}

template <hal::CanPort Port, hal::SectorFlash BootFlash>
class BootedSilBoard {
 public:
  BootedSilBoard(const SilConfig& config, control::Compensation compensation, Port& port,
                 const app::CanEndpointConfig& endpoint, bool link_locked,
                 sim::FileFlash* param_store, BootFlash& boot_flash)
      : config_(config),
        compensation_(compensation),
        port_(port),
        endpoint_(endpoint),
        link_locked_(link_locked),
        param_store_(param_store),
        flash_(boot_flash) {}

  // A power-on or reset at `now_us`: the boot decision, then the application or the bootloader.
  void start(uint64_t now_us) {
    board_.reset();
    loader_.reset();
    decision_ = boot::decide_boot(flash_, kSilSlot, stay_);
    stay_ = false;
    ++starts_;
    if (decision_.jump) {
      board_.emplace(config_, compensation_, port_, endpoint_, link_locked_, param_store_);
      board_->endpoint().set_firmware_version(decision_.header.firmware_version);
      board_->endpoint().set_board_id(kSilSlot.board_id);
      board_->endpoint().enable_restart();
      started_us_ = now_us;
      confirmed_ = decision_.trial == 0;
    } else {
      loader_.emplace(flash_, port_, kSilSlot, endpoint_.node, decision_.reason);
    }
  }

  void step(uint64_t now_us) {
    if (loader_) {
      if (!restarting_ && loader_->service(now_us) != boot::BootAction::none) restarting_ = true;
      if (restarting_ && loader_->flush()) {  // its answers out first, as on the board
        restarting_ = false;
        start(now_us);
      }
      return;
    }
    board_->step(now_us);
    if (!confirmed_ && now_us - started_us_ >= 100'000) {
      confirmed_ = boot::confirm_image(flash_, kSilSlot);
    }
    switch (board_->endpoint().take_restart_request()) {
      case app::RestartRequest::none:
        break;
      case app::RestartRequest::bootloader:
        stay_ = true;
        start(now_us);
        break;
      case app::RestartRequest::reset:
        start(now_us);
        break;
    }
  }

  bool in_application() const { return board_.has_value(); }
  // Null in the bootloader.
  SilBoard<Port>* board() { return board_ ? &*board_ : nullptr; }
  const boot::BootDecision& decision() const { return decision_; }
  uint32_t starts() const { return starts_; }
  control::ConfigError configure_error() const {
    return board_ ? board_->configure_error() : control::ConfigError{};
  }

 private:
  SilConfig config_;
  control::Compensation compensation_;
  Port& port_;
  app::CanEndpointConfig endpoint_;
  bool link_locked_;
  sim::FileFlash* param_store_;
  BootFlash& flash_;
  std::optional<SilBoard<Port>> board_;
  std::optional<boot::BootloaderNode<BootFlash, Port>> loader_;
  boot::BootDecision decision_{};
  bool stay_ = false;
  bool restarting_ = false;
  bool confirmed_ = false;
  uint64_t started_us_ = 0;
  uint32_t starts_ = 0;
};

}  // namespace tjc::sil
