// libFuzzer target: the bootloader's update session on arbitrary requests, and the image check on
// arbitrary bytes. Input: byte 0 = bit 0: the first request is an erase for the rest of the input
// as a stream (so the data path is reached); then records of 1 + 5 bytes: kind (even: a command,
// op = kind / 2 % 8, value = the next 4 bytes; odd: update_data at offset = the next 2 bytes, the
// following 5 bytes its data, classic), interleaved with boot decisions.
// Properties (a violation traps):
// - the boot decision never jumps to a slot whose bytes fail check_image (header, board, size,
//   image CRC), whatever was received;
// - the bootloader's sector and the parameter sectors are never written;
// - check_image on the raw input returns without reading past it.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "boot/bootloader.hpp"
#include "sim_hal/sim_flash.hpp"

namespace {

using namespace tjc;

[[noreturn]] void violated() {
  __builtin_trap();
}

constexpr boot::SlotLayout kSlot{1, 2, 0x0800'4200u, 3 * 1024, boot::kBoardStm32f405Joint};

void check_decision(sim::SimFlash& flash) {
  const boot::BootDecision d = boot::decide_boot(flash, kSlot, false);
  if (!d.jump) return;
  std::vector<uint8_t> slot(boot::kHeaderBytes + d.header.image_size);
  if (boot::slot_read(flash, kSlot, 0, slot) != hal::FlashStatus::ok) violated();
  for (uint32_t o = boot::field::confirm; o < boot::field::checked_end; ++o) slot[o] = 0xFF;
  if (boot::check_image(slot, kSlot.target()) != boot::ImageCheck::ok) violated();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::span<const uint8_t> in(data, size);
  (void)boot::check_image(in, kSlot.target());
  if (size < 1) return 0;
  sim::SimFlash flash({1024, 2048, 2048, 1024});
  for (uint8_t& b : flash.raw(0)) b = 0xA5;
  for (uint8_t& b : flash.raw(3)) b = 0x5A;
  boot::UpdateSession<sim::SimFlash> s(flash, kSlot, protocol::UpdateResult::no_image);
  protocol::UpdateStatus st;
  if ((data[0] & 1u) != 0) {
    protocol::UpdateCommand c;
    c.op = protocol::UpdateOp::erase;
    c.value = static_cast<uint32_t>(size - 1);
    s.on_command(c, st);
  }
  std::size_t at = 1;
  while (at + 6 <= size) {
    const uint8_t kind = data[at];
    if ((kind & 1u) == 0) {
      protocol::UpdateCommand c;
      c.op = static_cast<protocol::UpdateOp>((kind / 2) % 7);
      c.value = uint32_t{data[at + 1]} | (uint32_t{data[at + 2]} << 8) |
                (uint32_t{data[at + 3]} << 16) | (uint32_t{data[at + 4]} << 24);
      s.on_command(c, st);
      at += 5;
    } else {
      if (at + 8 > size) break;
      protocol::UpdateData d;
      d.offset = uint32_t{data[at + 1]} | (uint32_t{data[at + 2]} << 8);
      for (int i = 0; i < 5; ++i) d.data[static_cast<std::size_t>(i)] = data[at + 3 + i];
      s.on_data(d, st);
      at += 8;
    }
    while (s.state() == protocol::BootState::erasing && !s.poll(st)) {
    }
    if (kind % 16 == 15) check_decision(flash);
  }
  check_decision(flash);
  for (const uint8_t b : flash.raw(0)) {
    if (b != 0xA5) violated();
  }
  for (const uint8_t b : flash.raw(3)) {
    if (b != 0x5A) violated();
  }
  return 0;
}
