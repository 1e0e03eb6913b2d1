// CAN1's registers on a FakeBus with the part of the hardware every bxCAN test needs: all three
// transmit mailboxes empty, and INAK following INRQ at once (RM0090 32.4.1) unless `acknowledges`
// is cleared (a bus stuck dominant, or QEMU, whose bxCAN registers read 0). The tests add the rest
// (reset values, a receive FIFO) in their own fixtures.
#pragma once

#include <cstdint>

#include "fake_registers.hpp"
#include "hal/stm32f4/bxcan.hpp"

namespace tjc::test {

struct FakeBxCan {
  FakeBus bus;
  hal::stm32f4::CanBlock<FakeReg> can{};
  bool acknowledges = true;
  FakeBxCan() {
    namespace can_bits = hal::stm32f4::can;
    bus.add_block(can, "CAN");
    can.TSR.value = can_bits::kTsrTmeAll;  // all mailboxes empty, CODE = 0
    bus.on_write(can.MCR, [this](uint32_t v) {
      if (!acknowledges) return;
      can.MSR.value = (v & can_bits::kMcrInrq) ? can_bits::kMsrInak : 0u;
    });
  }
  // The hooks capture `this`.
  FakeBxCan(const FakeBxCan&) = delete;
  FakeBxCan& operator=(const FakeBxCan&) = delete;
};

}  // namespace tjc::test
