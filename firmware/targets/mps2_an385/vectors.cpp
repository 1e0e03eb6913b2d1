// MPS2 AN385 vector table (Cortex-M3; AN385 interrupt map: 0-5 UARTs, 8 TIMER0, 9 TIMER1, ...
// 32 lines in all).
#include <cstdint>

extern "C" {
extern uint32_t _estack;
void Reset_Handler();
void tjc_fault_handler();
// Not defined by the image: the fault path (tail call keeps EXC_RETURN in lr).
__attribute__((weak, naked)) void TIMER0_IRQHandler() {
  asm volatile("b tjc_fault_handler");
}
}

namespace {
using Handler = void (*)();
constexpr int kIrqs = 32;
constexpr int kIrqTimer0 = 8;

struct VectorTable {
  const void* initial_sp;
  Handler core[15];
  Handler irq[kIrqs];
};

constexpr VectorTable make_table() {
  VectorTable t{&_estack, {}, {}};
  t.core[0] = Reset_Handler;
  for (int i = 1; i < 15; ++i) t.core[i] = tjc_fault_handler;
  for (Handler& h : t.irq) h = tjc_fault_handler;
  t.irq[kIrqTimer0] = TIMER0_IRQHandler;
  return t;
}
}  // namespace

__attribute__((section(".isr_vector"), used)) const VectorTable g_vectors = make_table();
