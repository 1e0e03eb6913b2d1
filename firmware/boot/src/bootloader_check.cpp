// Compiles the bootloader templates on every toolchain (the MCU build included) with the
// project's warnings, over the minimal SectorFlash and CanPort.
#include "boot/bootloader.hpp"
#include "boot/bootloader_node.hpp"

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

struct PortArchetype {
  hal::CanStatus send(const hal::CanFrame& /*frame*/) { return hal::CanStatus::would_block; }
  hal::CanStatus receive(hal::CanFrame& /*frame*/) { return hal::CanStatus::would_block; }
  bool set_filters(std::span<const hal::CanFilter> /*filters*/) { return false; }
  hal::CanBusState state() const { return hal::CanBusState::error_active; }
  hal::CanErrorCounters error_counters() const { return {}; }
  bool poll_event(hal::CanEvent& /*event*/) { return false; }
  hal::CanPortStats stats() const { return {}; }
  bool fd_enabled() const { return false; }
};
static_assert(hal::CanPort<PortArchetype>);

}  // namespace

template class UpdateSession<FlashArchetype>;
template BootDecision decide_boot(FlashArchetype&, const SlotLayout&, bool);
template bool confirm_image(FlashArchetype&, const SlotLayout&);
template class BootloaderNode<FlashArchetype, PortArchetype>;

}  // namespace tjc::boot
