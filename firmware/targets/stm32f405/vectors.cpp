// STM32F405 vector table (RM0090 12.2, table 61: 82 maskable interrupts). Handlers an image does
// not define are weak aliases of the fault path: an unexpected interrupt is recorded and resets.
#include <cstdint>

extern "C" {
extern uint32_t _estack;
void Reset_Handler();
void tjc_fault_handler();
// Not defined by the image: the fault path (tail call keeps EXC_RETURN in lr).
__attribute__((weak, naked)) void TIM3_IRQHandler() {
  asm volatile("b tjc_fault_handler");
}
__attribute__((weak, naked)) void CAN1_RX0_IRQHandler() {
  asm volatile("b tjc_fault_handler");
}
__attribute__((weak, naked)) void CAN1_SCE_IRQHandler() {
  asm volatile("b tjc_fault_handler");
}
__attribute__((weak, naked)) void NMI_Handler() {
  asm volatile("b tjc_fault_handler");
}
__attribute__((weak, naked)) void SysTick_Handler() {
  asm volatile("b tjc_fault_handler");
}
}

namespace {
using Handler = void (*)();
constexpr int kIrqs = 82;
constexpr int kIrqTim3 = 29, kIrqCan1Rx0 = 20, kIrqCan1Sce = 22;

struct VectorTable {
  const void* initial_sp;
  Handler core[15];
  Handler irq[kIrqs];
};

constexpr VectorTable make_table() {
  VectorTable t{&_estack, {}, {}};
  t.core[0] = Reset_Handler;
  for (int i = 1; i < 15; ++i) t.core[i] = tjc_fault_handler;  // faults, SVC, PendSV...
  t.core[1] = NMI_Handler;  // the clock security system's (main_joint.cpp)
  t.core[14] = SysTick_Handler;
  for (Handler& h : t.irq) h = tjc_fault_handler;
  t.irq[kIrqTim3] = TIM3_IRQHandler;
  t.irq[kIrqCan1Rx0] = CAN1_RX0_IRQHandler;
  t.irq[kIrqCan1Sce] = CAN1_SCE_IRQHandler;
  return t;
}
}  // namespace

__attribute__((section(".isr_vector"), used)) const VectorTable g_vectors = make_table();
static_assert(sizeof(VectorTable) == 4 * (16 + kIrqs));
