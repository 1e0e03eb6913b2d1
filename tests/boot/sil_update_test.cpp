// joint_sil's joint with a bootloader (booted_board.hpp: the real SilBoard and CanEndpoint as the
// application) updated by the updater over the virtual bus: an empty slot stays in the bootloader
// and takes a first image; the running application refuses to restart with its drive enabled and
// updates once it is disabled, answering with the new version; a power cut in the middle leaves
// the bootloader, and the update then completes. What the VM test runs over vcan, here in-process.
#include <gtest/gtest.h>

#include "boot_test_support.hpp"
#include "booted_board.hpp"
#include "joint_client.hpp"
#include "updater.hpp"

namespace tjc::sil {
namespace {

using boot::test::make_image;

struct SilRig {
  SilRig()
      : flash(sil_boot_sectors()),
        host_port(bus.create_port({.rx_queue_capacity = 256})),
        joint_port(bus.create_port({.rx_queue_capacity = 64})),
        host(bus, host_port),
        board(default_config(), control::Compensation::dob, joint_port, endpoint_config(), false,
              nullptr, flash) {
    board.start(0);
    host.devices.push_back([this](uint64_t t) {
      if (!powered || t < next_tick_us) return;
      next_tick_us = t + 1000;  // the 1 kHz control period
      board.step(t);
    });
  }
  static app::CanEndpointConfig endpoint_config() {
    app::CanEndpointConfig c;
    c.node = 1;
    return c;
  }
  std::vector<uint8_t> image(uint32_t version, uint32_t seed) {
    return make_image(12000, version, seed, boot::kBoardSilJoint);
  }

  sim::SimFlash flash;
  hal::VirtualCanBus bus;
  hal::VirtualCanPort& host_port;
  hal::VirtualCanPort& joint_port;
  boot::test::TestHostBus host;
  BootedSilBoard<hal::VirtualCanPort, sim::SimFlash> board;
  bool powered = true;
  uint64_t next_tick_us = 0;
};

TEST(SilUpdate, EmptySlotTakesAnImageThenTheApplicationUpdates) {
  SilRig rig;
  EXPECT_FALSE(rig.board.in_application());
  EXPECT_EQ(rig.board.decision().reason, protocol::UpdateResult::no_image);
  update::Updater updater(rig.host, {});
  const update::Outcome first = updater.update(1, rig.image(0x000100u, 1), nullptr);
  ASSERT_TRUE(first.ok) << first.message;
  ASSERT_TRUE(rig.board.in_application());
  EXPECT_EQ(rig.board.board()->endpoint().firmware_version(), 0x000100u);

  client::JointClient c(rig.host);
  ASSERT_TRUE(c.enable(1).ok());
  const update::Outcome refused = updater.update(1, rig.image(0x000200u, 2), nullptr);
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.code, client::ErrorCode::refused);
  EXPECT_NE(refused.message.find("drive is enabled"), std::string::npos) << refused.message;
  EXPECT_TRUE(rig.board.in_application());
  EXPECT_EQ(rig.board.board()->endpoint().firmware_version(), 0x000100u);

  ASSERT_TRUE(c.disable(1).ok());
  const update::Outcome second = updater.update(1, rig.image(0x000200u, 2), nullptr);
  ASSERT_TRUE(second.ok) << second.message;
  EXPECT_EQ(second.firmware_version, 0x000200u);
  EXPECT_EQ(rig.board.decision().trial, 1u);
  // Confirmed after its first heartbeat period: the next start is no trial.
  c.listen(200'000);
  EXPECT_EQ(boot::decide_boot(rig.flash, kSilSlot, false).trial, 0u);
}

TEST(SilUpdate, PowerCutInTheMiddleThenCompleted) {
  SilRig rig;
  update::Updater updater(rig.host, {});
  ASSERT_TRUE(updater.update(1, rig.image(0x000100u, 3), nullptr).ok);
  const std::vector<uint8_t> v2 = rig.image(0x000300u, 4);
  bool cut = false;
  rig.host.on_step = [&](uint64_t t) {
    std::array<uint8_t, 4> probe{};
    if (!cut && !rig.board.in_application() &&
        boot::slot_read(rig.flash, kSilSlot, 6000, probe) == hal::FlashStatus::ok &&
        probe != std::array<uint8_t, 4>{0xFF, 0xFF, 0xFF, 0xFF}) {
      cut = true;  // half the stream is in: the supply fails, and is back at once
      rig.flash.cut_power_at(rig.flash.operations(), sim::PowerCutEffect::partial, 5);
      (void)rig.flash.program_word(1, 0, 0);  // whatever was next: the cut one
      rig.flash.power_on();
      rig.joint_port.close();
      rig.joint_port.open();
      rig.board.start(t);
    }
  };
  const update::Outcome interrupted = updater.update(1, v2, nullptr);
  EXPECT_TRUE(cut);
  EXPECT_FALSE(interrupted.ok);
  rig.host.on_step = nullptr;
  EXPECT_FALSE(rig.board.in_application());
  const update::Outcome again = updater.update(1, v2, nullptr);
  ASSERT_TRUE(again.ok) << again.message;
  EXPECT_EQ(rig.board.board()->endpoint().firmware_version(), 0x000300u);
}

TEST(SilUpdate, AJointWithoutABootloaderRefusesToRestart) {
  hal::VirtualCanBus bus;
  hal::VirtualCanPort& host_port = bus.create_port({.rx_queue_capacity = 256});
  hal::VirtualCanPort& joint_port = bus.create_port({});
  boot::test::TestHostBus host(bus, host_port);
  SilBoard<hal::VirtualCanPort> plain(default_config(), control::Compensation::dob, joint_port,
                                      SilRig::endpoint_config());
  uint64_t next_tick_us = 0;
  host.devices.push_back([&](uint64_t t) {
    if (t < next_tick_us) return;
    next_tick_us = t + 1000;
    plain.step(t);
  });
  const update::Outcome out =
      update::Updater(host, {.force = true})
          .update(1, make_image(1000, 0x000200u, 9, boot::kBoardSilJoint), nullptr);
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.code, client::ErrorCode::refused);
  EXPECT_NE(out.message.find("cannot restart into a bootloader"), std::string::npos) << out.message;
}

}  // namespace
}  // namespace tjc::sil
