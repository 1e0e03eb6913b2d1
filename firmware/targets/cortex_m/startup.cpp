// Reset handler, C runtime initialisation, fault handlers with the persistent fault record, and
// stack painting, for the Cortex-M3/M4 boards. The vector tables live in the board files.
#include <cstdint>
#include <cstring>

#include "cortex_m.hpp"

extern "C" {
// From the linker script (the toolchain's reserved names, as the linker defines them).
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
// NOLINTBEGIN(bugprone-reserved-identifier)
extern const uint32_t __vector_table[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
// NOLINTEND(bugprone-reserved-identifier)
int tjc_board_main();  // the image's entry (not main: ISO C++ forbids calling main)
void Reset_Handler();
void tjc_fault_entry(const uint32_t* frame, uint32_t exc_return);
}

namespace {
constexpr uint32_t kStackPaint = 0xC0FF'EE11u;
// Not initialised by startup (.noinit, NOLOAD): survives a system reset.
__attribute__((section(".noinit"))) tjc::target::FaultRecord g_fault_record;
}  // namespace

namespace tjc::target {

void system_reset() {
  asm volatile("dsb" ::: "memory");
  scb::AIRCR() = scb::kAircrReset;
  asm volatile("dsb" ::: "memory");
  for (;;) {
  }
}

const FaultRecord* last_fault() {
  return g_fault_record.magic == FaultRecord::kMagic ? &g_fault_record : nullptr;
}
void clear_fault_record() {
  g_fault_record.magic = 0;
}

std::size_t stack_size() {
  return static_cast<std::size_t>(reinterpret_cast<uintptr_t>(&_estack) -
                                  reinterpret_cast<uintptr_t>(&_sstack));
}
std::size_t stack_used() {
  const uint32_t* p = &_sstack;
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  while (p < &_estack && *p == kStackPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<uintptr_t>(&_estack) -
                                  reinterpret_cast<uintptr_t>(p));
}

}  // namespace tjc::target

extern "C" {

// Entry from reset. The FPU (when there is one) is enabled before any code that may use it.
__attribute__((noreturn, used)) void Reset_Handler() {
  // The image's own vector table, whatever started it (a bootloader leaves its own in VTOR; the
  // reset value 0 only works for an image at the start of flash, aliased there by BOOT0 = 0).
  tjc::target::scb::VTOR() = static_cast<uint32_t>(reinterpret_cast<uintptr_t>(__vector_table));
  asm volatile("dsb\n isb" ::: "memory");
#if defined(__ARM_FP)
  tjc::target::scb::CPACR() = tjc::target::scb::CPACR() | (0xFu << 20);  // CP10, CP11 full access
  asm volatile("dsb\n isb" ::: "memory");
#endif
  // Paint the stack below the current frame (the reset handler's own frame is at the top).
  uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  for (uint32_t* p = &_sstack; p < sp - 16; ++p) *p = kStackPaint;
  // .data from flash, .bss zero.
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  for (uint32_t *src = &_sidata, *dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // Usage/bus/memory faults get their own handlers (they escalate to HardFault otherwise), and a
  // division by zero traps instead of returning 0.
  tjc::target::scb::SHCSR() = tjc::target::scb::SHCSR() | tjc::target::scb::kShcsrFaultsEnable;
  tjc::target::scb::CCR() = tjc::target::scb::CCR() | tjc::target::scb::kCcrDiv0Trap;
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  for (auto f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  // cppcheck-suppress comparePointers ; linker symbols: the two ends of one region
  for (auto f = __init_array_start; f < __init_array_end; ++f) (*f)();
  tjc_board_main();
  tjc::target::system_reset();
}

// Common fault path: record what the stacked frame and the fault status registers say, then
// reset. The next boot reports it (tjc::target::last_fault()).
__attribute__((used, noreturn)) void tjc_fault_entry(const uint32_t* frame, uint32_t) {
  using namespace tjc::target;
  uint32_t ipsr = 0;
  asm volatile("mrs %0, ipsr" : "=r"(ipsr));
  const uint32_t count = g_fault_record.magic == FaultRecord::kMagic ? g_fault_record.count : 0;
  g_fault_record.exception = ipsr & 0x1FFu;
  g_fault_record.lr = frame[5];
  g_fault_record.pc = frame[6];
  g_fault_record.psr = frame[7];
  g_fault_record.cfsr = scb::CFSR();
  g_fault_record.hfsr = scb::HFSR();
  g_fault_record.mmfar = scb::MMFAR();
  g_fault_record.bfar = scb::BFAR();
  g_fault_record.count = count + 1;
  g_fault_record.magic = FaultRecord::kMagic;
  scb::CFSR() = scb::CFSR();  // write-one-to-clear
  system_reset();
}

// HardFault, MemManage, BusFault, UsageFault: pick the stack the exception frame is on.
__attribute__((naked)) void tjc_fault_handler() {
  asm volatile(
      "tst lr, #4\n"
      "ite eq\n"
      "mrseq r0, msp\n"
      "mrsne r0, psp\n"
      "mov r1, lr\n"
      "b tjc_fault_entry\n");
}

// Freestanding: no atexit destructors, no C++ runtime shutdown. The names are the C++ ABI's.
// NOLINTBEGIN(bugprone-reserved-identifier)
void* __dso_handle = nullptr;
int __aeabi_atexit(void*, void (*)(void*), void*) {
  return 0;
}
// NOLINTEND(bugprone-reserved-identifier)
}
