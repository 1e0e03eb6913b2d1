// The host side of a firmware update over CAN: checks an image file, takes a joint into its
// bootloader, erases, streams the image with a window of update_data frames in flight (go-back-N
// on a loss, a duplicate or a reordering), verifies, boots and checks that the new firmware
// answers with the image's version (docs/FIRMWARE.md, "Firmware update over CAN"). Runs over a
// client::HostBus: SocketCAN, the in-process SIL bus or the tests' virtual bus.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>

#include "boot/image_header.hpp"
#include "host_bus.hpp"
#include "joint_client.hpp"
#include "protocol/protocol.hpp"

namespace tjc::update {

// The most any slot takes (the STM32F405's): the file check's bound before a joint is asked.
inline constexpr uint32_t kMaxImageBytes = 96u * 1024u;

struct Options {
  bool fd = false;                       // update_data in the FD layout (61 bytes a frame)
  bool force = false;                    // skip the board id and spec hash checks (not the joint's)
  uint32_t window = 3;                   // frames in flight: bxCAN's receive FIFO holds 3
  uint64_t answer_timeout_us = 200'000;  // per request, then a retry
  int retries = 8;                       // per request (per window position for data)
  uint64_t erase_timeout_us = 20'000'000;   // 4 sectors at the F405's 2.6 s maximum, and margin
  uint64_t restart_timeout_us = 5'000'000;  // into the bootloader, into the new application
};

// Phase, bytes done, bytes in all (for the progress display).
using ProgressFn = std::function<void(const char* phase, uint32_t done, uint32_t total)>;

struct Outcome {
  bool ok = false;
  client::ErrorCode code = client::ErrorCode::timeout;  // when !ok
  std::string message;                                  // when !ok: for a person
  uint32_t firmware_version = 0;                        // the new image's, answering
  uint64_t data_frames = 0;                             // update_data frames sent
  uint64_t retransmitted = 0;                           // of them, sent again
  uint64_t elapsed_us = 0;
};

// The file's own checks (length, magic, format, header CRC, size, image CRC): empty when
// acceptable, else the reason. No joint is needed.
std::string check_file(std::span<const uint8_t> file, boot::ImageHeader* header);

// "1.2.3" for major << 16 | minor << 8 | patch.
std::string version_text(uint32_t version);

class Updater {
 public:
  Updater(client::HostBus& bus, Options options) : bus_(bus), options_(options) {}
  // The whole update of one joint. Nothing is erased unless the file, the board id, the spec hash
  // (unless force) and the drive state checked out.
  Outcome update(uint8_t node, std::span<const uint8_t> file, const ProgressFn& progress);

 private:
  // Sends update_command (op, value) until an update_status of `node` satisfies `done` (or
  // `fail`, whose message ends the wait), again every answer_timeout_us: retries + 1 times, and
  // for at least timeout_us (an erase answers only when it is done).
  bool command(uint8_t node, protocol::UpdateOp op, uint32_t value, uint64_t timeout_us,
               const std::function<bool(const protocol::UpdateStatus&)>& done,
               const std::function<const char*(const protocol::UpdateStatus&)>& fail,
               protocol::UpdateStatus* last, Outcome& out);
  // The next update_status of `node` before `deadline_us`.
  bool next_status(uint8_t node, uint64_t deadline_us, protocol::UpdateStatus& s);
  bool send_data(uint8_t node, std::span<const uint8_t> file, uint32_t offset);
  bool stream(uint8_t node, std::span<const uint8_t> file, const ProgressFn& progress,
              Outcome& out);

  client::HostBus& bus_;
  Options options_;
};

}  // namespace tjc::update
