// The application's update-image header template (docs/FIRMWARE.md, "Image header"): 512 B in
// `.image_header` at the slot's start (0x0800 4000, stm32f405_app.ld), the vectors right after.
// What the source knows is filled in here (magic, format, firmware version, protocol spec hash,
// board id, load address); the post-link step (firmware/boot/make_image.py --template) fills in
// the image's size and CRC-32 and the header's CRC into the .img. The .elf's own header has
// neither, so a bootloader refuses an .elf written as it is: flash the .img.
#include <array>
#include <cstdint>

#include "app/can_endpoint.hpp"
#include "boot/bootloader.hpp"
#include "protocol/joint_protocol.hpp"

namespace {

namespace boot = tjc::boot;

constexpr std::array<uint32_t, boot::kHeaderBytes / 4> make_header() {
  std::array<uint32_t, boot::kHeaderBytes / 4> w{};
  for (uint32_t& x : w) x = 0xFFFF'FFFFu;  // confirm, trial words and the rest: erased
  for (uint32_t i = 32 / 4; i < boot::field::header_crc / 4; ++i) w[i] = 0;  // reserved
  w[boot::field::magic / 4] = boot::kImageMagic;
  w[boot::field::format / 4] = boot::kImageFormatVersion | (boot::kHeaderBytes << 16);
  w[boot::field::image_size / 4] = 0;  // make_image.py
  w[boot::field::image_crc / 4] = 0;   // make_image.py
  w[boot::field::firmware_version / 4] = tjc::app::kFirmwareVersion;
  w[boot::field::spec_hash / 4] = tjc::protocol::kSpecHash;
  w[boot::field::board_id / 4] = boot::kStm32f405Slot.board_id;
  w[boot::field::load_address / 4] = boot::kStm32f405Slot.load_address;  // the linker asserts it
  w[boot::field::header_crc / 4] = 0;                                    // make_image.py
  return w;
}

}  // namespace

__attribute__((section(".image_header"), used)) const std::array<uint32_t, boot::kHeaderBytes / 4>
    g_image_header = make_header();
