// Compiles the bootloader templates on every toolchain (the MCU build included) with the
// project's warnings, over the minimal SectorFlash.
#include "boot/bootloader.hpp"

namespace tjc::boot {
namespace {

struct FlashArchetype {
  uint32_t sector_count() const { return 5; }
  uint32_t sector_size(uint32_t sector) const { return sector < 5 ? 16384 : 0; }
  hal::FlashStatus erase_sector(uint32_t /*sector*/) { return hal::FlashStatus::hardware_error; }
  hal::FlashStatus program_word(uint32_t /*sector*/, uint32_t /*offset*/, uint32_t /*word*/) {
    return hal::FlashStatus::hardware_error;
  }
  hal::FlashStatus read(uint32_t /*sector*/, uint32_t /*offset*/,
                        std::span<uint8_t> /*out*/) const {
    return hal::FlashStatus::hardware_error;
  }
};
static_assert(hal::SectorFlash<FlashArchetype>);

}  // namespace

template class UpdateSession<FlashArchetype>;
template BootDecision decide_boot(FlashArchetype&, const SlotLayout&, bool);
template bool confirm_image(FlashArchetype&, const SlotLayout&);

}  // namespace tjc::boot
