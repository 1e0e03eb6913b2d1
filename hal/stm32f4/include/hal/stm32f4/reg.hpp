// Register access for the STM32F4 drivers. Every driver is a template over a register *block*
// type whose fields are registers with read()/write(); on the MCU a block is the memory-mapped
// peripheral (fields are MmioReg, the block is placed at the RM0090 address), on the host the same
// block layout is instantiated with a fake register that records every access and can react to
// writes like the hardware (tests/stm32f4). Nothing else differs: the driver code under test is
// the code in the image.
#pragma once

#include <cstdint>

namespace tjc::hal::stm32f4 {

// One memory-mapped 32-bit register. volatile access through read()/write() only (C++20 deprecates
// compound assignment on volatile, and explicit accesses make the sequences visible in review).
struct MmioReg {
  volatile uint32_t value;
  uint32_t read() const noexcept { return value; }
  void write(uint32_t v) noexcept { value = v; }
};
static_assert(sizeof(MmioReg) == 4);

// Read-modify-write helpers for any register type with read()/write().
template <class R>
inline void set_bits(R& r, uint32_t mask) noexcept {
  r.write(r.read() | mask);
}
template <class R>
inline void clear_bits(R& r, uint32_t mask) noexcept {
  r.write(r.read() & ~mask);
}
template <class R>
inline void modify(R& r, uint32_t clear_mask, uint32_t set_mask) noexcept {
  r.write((r.read() & ~clear_mask) | set_mask);
}

// Polls until (r & mask) == expected or `budget` polls have passed: every wait on hardware is
// bounded (QEMU's RCC never sets its ready flags, a broken board may not either).
template <class R>
inline bool wait_bits(const R& r, uint32_t mask, uint32_t expected, uint32_t budget) noexcept {
  for (uint32_t i = 0; i < budget; ++i) {
    if ((r.read() & mask) == expected) return true;
  }
  return (r.read() & mask) == expected;
}

// A placed block on the MCU: `Block` at a fixed address. Only used in target code; host tests
// hand the drivers a reference to a fake block instead.
template <class Block, uintptr_t kAddress>
struct Placed {
  // NOLINTNEXTLINE(performance-no-int-to-ptr): the peripheral is at kAddress
  static Block& get() noexcept { return *reinterpret_cast<Block*>(kAddress); }
};

}  // namespace tjc::hal::stm32f4
