// Compiles the whole ParamStore template on every toolchain (the MCU build included, with
// -fno-exceptions -fno-rtti) with the project's warnings, and gives the static analysers a
// translation unit that contains it. The flash here is an archetype: the minimal SectorFlash.
#include "storage/param_store.hpp"

namespace tjc::storage {
namespace {

struct FlashArchetype {
  uint32_t sector_count() const { return 2; }
  uint32_t sector_size(uint32_t sector) const { return sector < 2 ? 16384 : 0; }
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

template class ParamStore<FlashArchetype>;
template class ParamStore<FlashArchetype, 16>;

}  // namespace tjc::storage
