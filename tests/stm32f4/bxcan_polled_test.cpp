// The bootloader's polled bxCAN (PolledBxCan) against a 3-message FIFO 0 that overruns as
// RM0090 32.7.5 says (FOVR set, RFLM = 0: the newest message replaces the last stored one):
// draining the FIFO before every frame taken keeps up with frames that arrive while each one's
// flash program stalls the CPU; draining once per pass does not, and the overrun is counted.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "fake_bxcan.hpp"
#include "fake_registers.hpp"
#include "hal/stm32f4/bxcan.hpp"
#include "hal/stm32f4/bxcan_polled.hpp"
#include "protocol/protocol.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::hal::CanFrame;
using tjc::hal::CanStatus;
using tjc::test::FakeReg;
using CanRegs = f4::CanBlock<FakeReg>;

namespace {

static_assert(tjc::hal::CanPort<f4::PolledBxCan<f4::BxCan<CanRegs>>>);

// CAN1 with a FIFO 0 of three messages: arrive() is a frame off the bus.
struct FifoFixture : tjc::test::FakeBxCan {
  std::deque<uint32_t> fifo;  // the data word of each stored message
  bool overrun = false;
  FifoFixture() {
    bus.on_write(can.RF0R, [this](uint32_t v) {
      if (v & f4::can::kRfrFovr) overrun = false;  // rc_w1
      if ((v & f4::can::kRfrRfom) && !fifo.empty()) fifo.pop_front();
      load();
    });
  }
  void arrive(uint32_t word) {
    if (fifo.size() == 3) {
      overrun = true;
      fifo.back() = word;
    } else {
      fifo.push_back(word);
    }
    load();
  }
  void load() {
    can.RF0R.value = static_cast<uint32_t>(fifo.size()) | (overrun ? f4::can::kRfrFovr : 0u);
    can.RX[0].RIR.value = 0x2A1u << 21;
    can.RX[0].RDTR.value = 8;
    can.RX[0].RDLR.value = fifo.empty() ? 0 : fifo.front();
    can.RX[0].RDHR.value = 0;
  }
};

// Ten frames; the first three are waiting, then two arrive during each frame's handling (a
// program stalls the CPU for longer than a frame takes on the bus). Returns the words taken.
template <class Receive>
std::vector<uint32_t> run(FifoFixture& f, Receive receive_pass) {
  uint32_t next = 0;
  for (; next < 3; ++next) f.arrive(next);
  std::vector<uint32_t> got;
  for (int pass = 0; pass < 20; ++pass) {
    receive_pass([&](const CanFrame& fr) {
      got.push_back(fr.data[0]);
      for (int i = 0; i < 2 && next < 10; ++i) f.arrive(next++);
    });
  }
  return got;
}

TEST(Stm32BxCanPolled, DrainingBeforeEveryFrameLosesNone) {
  FifoFixture f;
  f4::BxCan<CanRegs, 8> driver(f.can);
  f4::PolledBxCan<f4::BxCan<CanRegs, 8>> port(driver);
  ASSERT_EQ(driver.open(f4::BxCanConfig{}), CanStatus::ok);
  const std::vector<uint32_t> got = run(f, [&](auto handle) {
    CanFrame fr;
    while (port.receive(fr) == CanStatus::ok) handle(fr);
  });
  EXPECT_EQ(got, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(port.stats().rx_dropped, 0u);
  EXPECT_EQ(port.stats().rx_frames, 10u);
}

TEST(Stm32BxCanPolled, DrainingOncePerPassOverrunsAndCountsIt) {
  FifoFixture f;
  f4::BxCan<CanRegs, 8> driver(f.can);
  ASSERT_EQ(driver.open(f4::BxCanConfig{}), CanStatus::ok);
  const std::vector<uint32_t> got = run(f, [&](auto handle) {
    driver.on_rx_interrupt();  // the loop before PolledBxCan: the FIFO once, then every frame
    CanFrame fr;
    while (driver.receive(fr) == CanStatus::ok) handle(fr);
  });
  EXPECT_LT(got.size(), 10u);
  EXPECT_GT(driver.stats().rx_dropped, 0u);
  tjc::hal::CanEvent ev;
  ASSERT_TRUE(driver.poll_event(ev));
  EXPECT_EQ(ev.kind, tjc::hal::CanEventKind::rx_overflow);
}

TEST(Stm32BxCanPolled, BootloaderFiltersPassOnlyItsNodesUpdateFrames) {
  FifoFixture f;
  f4::BxCan<CanRegs> driver(f.can);
  f4::PolledBxCan<f4::BxCan<CanRegs>> port(driver);
  ASSERT_EQ(driver.open(f4::BxCanConfig{}), CanStatus::ok);
  // As main_boot.cpp: update_command and update_data of node 5, exact identifiers.
  const uint32_t command = tjc::protocol::UpdateCommand::can_id(5);
  const uint32_t data = tjc::protocol::UpdateData::can_id(5);
  const std::array<tjc::hal::CanFilter, 2> filters{
      {{command, tjc::hal::kCanStdIdMax, false}, {data, tjc::hal::kCanStdIdMax, false}}};
  ASSERT_TRUE(port.set_filters(filters));
  EXPECT_EQ(f.can.FA1R.value, 0x3u);
  EXPECT_EQ(f.can.FFA1R.value, 0u);  // FIFO 0
  EXPECT_EQ(f.can.FB[0].FR1.value, command << 21);
  EXPECT_EQ(f.can.FB[1].FR1.value, data << 21);
  EXPECT_EQ(f.can.FB[1].FR2.value, (0x7FFu << 21) | f4::can::kIrIde);
}

}  // namespace
