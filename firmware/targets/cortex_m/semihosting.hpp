// ARM semihosting (the debugger or QEMU `-semihosting-config enable=on,target=native` executes the
// call). TEST IMAGES ONLY: on a board without a debugger a BKPT 0xAB locks the CPU, so the real
// image never includes this header (image_report.py fails the build if a real image contains a
// semihosting call site: it looks for the symbol tjc_semihosting_call).
#pragma once

#include <cstdint>
#include <string_view>

namespace tjc::target::semihosting {

extern "C" inline __attribute__((noinline, used)) uint32_t tjc_semihosting_call(uint32_t op,
                                                                                const void* arg) {
  uint32_t result = 0;
  asm volatile("mov r0, %1\n mov r1, %2\n bkpt 0xAB\n mov %0, r0"
               : "=r"(result)
               : "r"(op), "r"(arg)
               : "r0", "r1", "memory");
  return result;
}

inline void write0(const char* s) {
  tjc_semihosting_call(0x04, s);
}  // SYS_WRITE0

// SYS_EXIT_EXTENDED: ADP_Stopped_ApplicationExit with an exit code; QEMU exits with it.
[[noreturn]] inline void exit(uint32_t code) {
  const uint32_t block[2] = {0x20026u, code};
  tjc_semihosting_call(0x20, block);
  for (;;) {
  }
}

}  // namespace tjc::target::semihosting
