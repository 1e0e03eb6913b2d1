// Cortex-M3/M4 core pieces shared by the boards (ARMv7-M architecture reference manual, B3):
// System Control Block, NVIC, SysTick, the fault record kept across resets, stack painting, and
// interrupt masking. No vendor CMSIS: the few registers are spelled out here.
#pragma once

#include <cstddef>
#include <cstdint>

namespace tjc::target {

namespace scb {
inline volatile uint32_t& reg(uintptr_t a) {
  return *reinterpret_cast<volatile uint32_t*>(a);  // NOLINT(performance-no-int-to-ptr): MMIO
}
inline volatile uint32_t& ICSR() {
  return reg(0xE000'ED04);
}
inline volatile uint32_t& VTOR() {
  return reg(0xE000'ED08);
}
inline volatile uint32_t& AIRCR() {
  return reg(0xE000'ED0C);
}
inline volatile uint32_t& CCR() {
  return reg(0xE000'ED14);
}
inline volatile uint32_t& SHCSR() {
  return reg(0xE000'ED24);
}
inline volatile uint32_t& CFSR() {
  return reg(0xE000'ED28);
}
inline volatile uint32_t& HFSR() {
  return reg(0xE000'ED2C);
}
inline volatile uint32_t& MMFAR() {
  return reg(0xE000'ED34);
}
inline volatile uint32_t& BFAR() {
  return reg(0xE000'ED38);
}
inline volatile uint32_t& CPACR() {
  return reg(0xE000'ED88);
}
inline constexpr uint32_t kAircrReset = (0x05FAu << 16) | (1u << 2);  // VECTKEY | SYSRESETREQ
inline constexpr uint32_t kShcsrFaultsEnable = (1u << 16) | (1u << 17) | (1u << 18);
inline constexpr uint32_t kCcrDiv0Trap = 1u << 4;
}  // namespace scb

namespace nvic {
inline void enable(uint32_t irq) {
  scb::reg(0xE000'E100 + 4u * (irq / 32u)) = 1u << (irq % 32u);
}
inline void disable(uint32_t irq) {
  scb::reg(0xE000'E180 + 4u * (irq / 32u)) = 1u << (irq % 32u);
}
// Priority 0 (highest) .. 15 in the implemented upper 4 bits (STM32F4 and the AN385 both have 3+).
inline void set_priority(uint32_t irq, uint32_t prio) {
  // NOLINTNEXTLINE(performance-no-int-to-ptr): NVIC_IPR, memory-mapped
  *reinterpret_cast<volatile uint8_t*>(0xE000'E400 + irq) = static_cast<uint8_t>(prio << 4);
}
}  // namespace nvic

namespace systick {
inline volatile uint32_t& CTRL() {
  return scb::reg(0xE000'E010);
}
inline volatile uint32_t& LOAD() {
  return scb::reg(0xE000'E014);
}
inline volatile uint32_t& VAL() {
  return scb::reg(0xE000'E018);
}
inline constexpr uint32_t kEnable = 1u << 0, kTickInt = 1u << 1, kCpuClock = 1u << 2;
}  // namespace systick

inline void disable_irq() {
  asm volatile("cpsid i" ::: "memory");
}
inline void enable_irq() {
  asm volatile("cpsie i" ::: "memory");
}
inline void wait_for_interrupt() {
  asm volatile("wfi" ::: "memory");
}
// 256 straight-line instructions: a busy wait's body under QEMU, where WFI loses every other timer
// wake-up under -icount (PLATFORM_NOTES) and a short poll loop runs as tiny translation blocks
// (slow); an interrupt is taken at the end of a block.
inline void busy_256_instructions() {
  asm volatile(".rept 256\n nop\n .endr" ::: "memory");
}
[[noreturn]] void system_reset();

// What a fault handler leaves for the next boot, in RAM that startup does not initialise.
struct FaultRecord {
  static constexpr uint32_t kMagic = 0xFA17'C0DEu;
  uint32_t magic;
  uint32_t exception;  // IPSR: 3 HardFault, 4 MemManage, 5 BusFault, 6 UsageFault
  uint32_t pc, lr, psr;
  uint32_t cfsr, hfsr, mmfar, bfar;
  uint32_t count;  // faults since power-on (survives fault resets)
};
// The record of the last fault, or nullptr; clear_fault_record() after reporting it.
const FaultRecord* last_fault();
void clear_fault_record();

// Stack painting: startup fills the stack with a pattern; the high-water mark is how much of it
// has ever been overwritten.
std::size_t stack_size();
std::size_t stack_used();

}  // namespace tjc::target
