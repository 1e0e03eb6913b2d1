// The updater against simulated joints on the virtual bus: a whole update from the running
// application to the new one answering its version, classic and FD; with frames lost on the bus,
// duplicated and reordered on the way; several joints one after the other; refusals before
// anything is erased (drive enabled, another board, another spec); an update interrupted by a
// power cut and then completed; an image that never starts loses the bootloader's trust.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include "boot_test_support.hpp"
#include "updater.hpp"

namespace tjc::boot {
namespace {

using sim::SimFlash;
using test::make_image;

struct Rig {
  explicit Rig(hal::VirtualCanBusConfig bus_config = {}, test::Mangle mangle = {}, bool fd = false,
               int joints = 1, hal::VirtualCanPortConfig joint_port = {.rx_queue_capacity = 64})
      : bus(bus_config),
        host_port(bus.create_port({.fd = fd, .rx_queue_capacity = 256})),
        host(bus, host_port, mangle) {
    for (int i = 0; i < joints; ++i) {
      flashes.push_back(std::make_unique<SimFlash>(SimFlash::stm32f405()));
      joint_port.fd = fd;
      ports.push_back(&bus.create_port(joint_port));
      joints_.push_back(std::make_unique<test::SimJoint>(*flashes.back(), *ports.back(),
                                                         static_cast<uint8_t>(i + 1)));
      // The old firmware, installed and confirmed.
      EXPECT_EQ(test::run_update(*flashes.back(), kStm32f405Slot,
                                 make_image(3000, test::kVersion1, 100 + i)),
                protocol::UpdateResult::ok);
      EXPECT_TRUE(decide_boot(*flashes.back(), kStm32f405Slot, false).jump);
      EXPECT_TRUE(confirm_image(*flashes.back(), kStm32f405Slot));
      test::SimJoint* j = joints_.back().get();
      j->power_on(0);
      host.devices.push_back([j](uint64_t t) { j->step(t); });
    }
  }
  test::SimJoint& joint(int i) { return *joints_.at(i); }

  hal::VirtualCanBus bus;
  hal::VirtualCanPort& host_port;
  test::TestHostBus host;
  std::vector<std::unique_ptr<SimFlash>> flashes;
  std::vector<hal::VirtualCanPort*> ports;
  std::vector<std::unique_ptr<test::SimJoint>> joints_;
};

update::Outcome run(Rig& rig, uint8_t node, const std::vector<uint8_t>& file,
                    update::Options o = {}) {
  return update::Updater(rig.host, o).update(node, file, nullptr);
}

TEST(Updater, UpdatesARunningJointAndTheNewVersionAnswers) {
  Rig rig;
  const std::vector<uint8_t> v2 = make_image(20000, test::kVersion2, 1);
  std::vector<std::string> phases;
  const update::Outcome out =
      update::Updater(rig.host, {}).update(1, v2, [&](const char* phase, uint32_t, uint32_t) {
        if (phases.empty() || phases.back() != phase) phases.emplace_back(phase);
      });
  ASSERT_TRUE(out.ok) << out.message;
  EXPECT_EQ(out.firmware_version, test::kVersion2);
  EXPECT_TRUE(rig.joint(0).in_application());
  EXPECT_EQ(rig.joint(0).version(), test::kVersion2);
  EXPECT_EQ(out.data_frames, (v2.size() + 4) / 5);  // a clean bus: nothing sent twice
  EXPECT_EQ(out.retransmitted, 0u);
  EXPECT_EQ(phases, (std::vector<std::string>{"restarting into the bootloader", "erasing",
                                              "receiving", "verifying", "booting"}));
  // The new image confirmed itself after its first heartbeat: a reset starts it without a trial.
  const BootDecision d = decide_boot(*rig.flashes[0], kStm32f405Slot, false);
  EXPECT_TRUE(d.jump);
  EXPECT_EQ(d.trial, 0u);
}

TEST(Updater, FdUpdateSendsSixtyOneBytesAFrame) {
  Rig rig({.nominal_bitrate = 1'000'000, .data_bitrate = 5'000'000}, {}, true);
  const std::vector<uint8_t> v2 = make_image(20000, test::kVersion2, 2);
  const update::Outcome out = run(rig, 1, v2, {.fd = true});
  ASSERT_TRUE(out.ok) << out.message;
  EXPECT_EQ(out.data_frames, (v2.size() + 60) / 61);
}

// A joint as the F405 bootloader meets the bus: bxCAN's 3-message receive FIFO and 3 transmit
// mailboxes (the port's queues), the CPU stalled for DS8626's worst erase and program times.
struct BxCanRig : Rig {
  explicit BxCanRig(int joints = 1)
      : Rig({}, {}, false, joints, {.rx_queue_capacity = 3, .tx_queue_capacity = 3}) {
    for (int i = 0; i < joints; ++i) joint(i).stall = {true, test::kF405ProgramWorstUs};
    host.on_step = [this](uint64_t) {
      for (int i = 0; i < static_cast<int>(joints_.size()); ++i) {
        const auto* b = joint(i).bootloader();
        if (b == nullptr) continue;
        most_queued = std::max(most_queued, b->tx_queued());
        tx_failures = std::max<uint64_t>(tx_failures, b->tx_failures());
        if (b->session().state() == protocol::BootState::receiving &&
            b->session().status().next_offset == 0) {
          rx_dropped_at_stream = ports[i]->stats().rx_dropped;
        }
      }
    };
  }
  std::size_t most_queued = 0;
  uint64_t tx_failures = 0;
  uint64_t rx_dropped_at_stream = 0;
};

std::vector<uint8_t> read_slot(SimFlash& flash, std::size_t bytes) {
  std::vector<uint8_t> slot(bytes);
  EXPECT_EQ(slot_read(flash, kStm32f405Slot, 0, slot), hal::FlashStatus::ok);
  return slot;
}

// The header's confirm and trial words are the joint's to program: the file's are erased.
void expect_slot_holds(SimFlash& flash, const std::vector<uint8_t>& file) {
  std::vector<uint8_t> slot = read_slot(flash, file.size());
  for (uint32_t o = field::confirm; o < field::checked_end; ++o) slot[o] = file[o];
  EXPECT_TRUE(slot == file);
}

TEST(Updater, BxCanJointWithTheDefaultWindowLosesNoDataFrameAndNoAnswer) {
  BxCanRig rig;
  const std::vector<uint8_t> v2 = make_image(64u * 1024u, test::kVersion2, 9);
  const update::Outcome out = run(rig, 1, v2);
  ASSERT_TRUE(out.ok) << out.message;
  expect_slot_holds(*rig.flashes[0], v2);
  // The erase stalls the CPU for seconds: the host's repeated requests overran the FIFO...
  EXPECT_GT(rig.rx_dropped_at_stream, 0u);
  // ...but none of the stream's frames was lost, though each frame's program stalls it too.
  EXPECT_EQ(rig.ports[0]->stats().rx_dropped, rig.rx_dropped_at_stream);
  EXPECT_EQ(out.retransmitted, 0u);
  EXPECT_EQ(out.data_frames, (v2.size() + 4) / 5);
  // Answers waited for a mailbox (the host's data frames win arbitration), none was dropped.
  EXPECT_GT(rig.most_queued, 0u);
  EXPECT_EQ(rig.tx_failures, 0u);
  // Worst-case erase and program times, the bus at 1 Mbit/s: inside the 10 s goal.
  EXPECT_LT(out.elapsed_us, 10'000'000u);
  std::printf("64 KiB over the bxCAN model, window %u: %.2f s\n", update::Options{}.window,
              static_cast<double>(out.elapsed_us) * 1e-6);
}

// Word programs 2.5 times DS8626's longest: a frame's 1.25 words stall the CPU longer than the
// next frame takes on the bus, so a backlog builds. The default window still fits the FIFO; a
// window past it loses frames, which the go-back sends again: at most a window per loss.
TEST(Updater, BxCanJointWithSlowProgramsLosesFramesOnlyPastTheFifoDepth) {
  const std::vector<uint8_t> v2 = make_image(16u * 1024u, test::kVersion2, 10);
  for (const uint32_t window : {3u, 12u}) {
    BxCanRig rig;
    rig.joint(0).stall.program_us = 250;
    const update::Outcome out = run(rig, 1, v2, {.window = window});
    ASSERT_TRUE(out.ok) << window << ": " << out.message;
    expect_slot_holds(*rig.flashes[0], v2);
    const uint64_t lost = rig.ports[0]->stats().rx_dropped - rig.rx_dropped_at_stream;
    if (window == 3) {
      EXPECT_EQ(lost, 0u);
      EXPECT_EQ(out.retransmitted, 0u);
    } else {
      EXPECT_GT(lost, 0u);
      EXPECT_GT(out.retransmitted, 0u);
      EXPECT_LE(out.retransmitted, lost * window);
    }
    std::printf("window %u: %llu frames lost, %llu sent again\n", window,
                static_cast<unsigned long long>(lost),
                static_cast<unsigned long long>(out.retransmitted));
  }
}

TEST(Updater, SurvivesLossDuplicatesAndReordering) {
  for (const uint64_t seed : {1u, 2u, 3u}) {
    Rig rig({.loss_probability = 0.05, .seed = seed},
            {.duplicate = 0.05, .reorder = 0.05, .seed = static_cast<uint32_t>(seed)});
    const std::vector<uint8_t> v2 = make_image(8000, test::kVersion2, 3);
    const update::Outcome out = run(rig, 1, v2);
    ASSERT_TRUE(out.ok) << "seed " << seed << ": " << out.message;
    EXPECT_GT(out.retransmitted, 0u) << seed;
    EXPECT_EQ(rig.joint(0).version(), test::kVersion2);
    // Whatever arrived twice or late, the slot holds the file.
    std::vector<uint8_t> slot(v2.size());
    ASSERT_EQ(slot_read(*rig.flashes[0], kStm32f405Slot, 0, slot), hal::FlashStatus::ok);
    for (uint32_t o = field::confirm; o < field::checked_end; ++o) slot[o] = v2[o];
    EXPECT_EQ(slot, v2) << seed;
  }
}

TEST(Updater, SeveralJointsOneAfterTheOther) {
  Rig rig({}, {}, false, 3);
  const std::vector<uint8_t> v2 = make_image(6000, test::kVersion2, 4);
  update::Updater u(rig.host, {});
  for (uint8_t node = 1; node <= 3; ++node) {
    const update::Outcome out = u.update(node, v2, nullptr);
    ASSERT_TRUE(out.ok) << int{node} << ": " << out.message;
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(rig.joint(i).version(), test::kVersion2);
}

TEST(Updater, RefusesBeforeAnythingIsErased) {
  Rig rig;
  const uint64_t ops = rig.flashes[0]->operations();
  rig.joint(0).drive_enabled = true;
  update::Outcome out = run(rig, 1, make_image(3000, test::kVersion2, 5));
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.code, client::ErrorCode::refused);
  EXPECT_NE(out.message.find("drive is enabled"), std::string::npos) << out.message;
  rig.joint(0).drive_enabled = false;
  out = run(rig, 1, make_image(3000, test::kVersion2, 5, kBoardSilJoint));
  EXPECT_EQ(out.code, client::ErrorCode::mismatch);
  EXPECT_NE(out.message.find("is board 0x0F405001"), std::string::npos) << out.message;
  std::vector<uint8_t> other_spec = make_image(3000, test::kVersion2, 5);
  store_le32(other_spec, field::spec_hash, protocol::kSpecHash ^ 1u);
  store_le32(other_spec, field::header_crc,
             storage::crc32(std::span<const uint8_t>(other_spec).first(field::header_crc)));
  out = run(rig, 1, other_spec);
  EXPECT_EQ(out.code, client::ErrorCode::mismatch);
  EXPECT_NE(out.message.find("protocol spec"), std::string::npos) << out.message;
  std::vector<uint8_t> bad = make_image(3000, test::kVersion2, 5);
  bad[1000] ^= 1;
  out = run(rig, 1, bad);
  EXPECT_EQ(out.code, client::ErrorCode::invalid_argument);
  EXPECT_EQ(out.message, "image refused: bad_crc (image CRC-32 mismatch)");
  EXPECT_EQ(rig.flashes[0]->operations(), ops);
  EXPECT_TRUE(rig.joint(0).in_application());
  EXPECT_EQ(rig.joint(0).version(), test::kVersion1);
  // --force sends another board's image; the joint's bootloader still refuses it at verify, and
  // stays in control.
  out = run(rig, 1, make_image(3000, test::kVersion2, 5, kBoardSilJoint), {.force = true});
  EXPECT_FALSE(out.ok);
  EXPECT_NE(out.message.find("wrong_board"), std::string::npos) << out.message;
  EXPECT_FALSE(rig.joint(0).in_application());
}

TEST(Updater, InterruptedByAPowerCutThenCompleted) {
  Rig rig;
  const std::vector<uint8_t> v2 = make_image(30000, test::kVersion2, 6);
  // The power fails half way through the stream; it comes back 200 ms later.
  uint64_t cut_at = 0;
  rig.host.on_step = [&](uint64_t t) {
    SimFlash& f = *rig.flashes[0];
    if (cut_at == 0 && f.erase_count(1) == 2 && rig.joint(0).decisions.size() == 2) {
      std::vector<uint8_t> probe(4);
      (void)slot_read(f, kStm32f405Slot, 15000, probe);
      if (probe[0] != 0xFF || probe[1] != 0xFF) {
        cut_at = t;
        f.cut_power_at(f.operations(), sim::PowerCutEffect::partial, 3);
        rig.joint(0).powered = false;
      }
    }
    if (cut_at != 0 && !rig.joint(0).powered && t >= cut_at + 200'000) {
      f.power_on();
      rig.joint(0).powered = true;
      rig.joint(0).power_on(t);
    }
  };
  const update::Outcome first = run(rig, 1, v2, {.retries = 2});
  ASSERT_NE(cut_at, 0u);
  EXPECT_FALSE(first.ok);
  rig.host.on_step = nullptr;
  // Back in the bootloader (no image): the next run skips the restart and completes.
  EXPECT_FALSE(rig.joint(0).in_application());
  EXPECT_EQ(rig.joint(0).decisions.back().reason, protocol::UpdateResult::no_image);
  const update::Outcome second = run(rig, 1, v2);
  ASSERT_TRUE(second.ok) << second.message;
  EXPECT_EQ(rig.joint(0).version(), test::kVersion2);
}

TEST(Updater, AnImageThatNeverAnswersEndsInTheBootloader) {
  Rig rig;
  rig.joint(0).app_silent = true;  // the new image runs but never gets on the bus
  const std::vector<uint8_t> v2 = make_image(3000, test::kVersion2, 7);
  // The old image is not silent: flip the flag when the new one starts.
  rig.joint(0).app_silent = false;
  rig.host.on_step = [&](uint64_t) {
    rig.joint(0).app_silent =
        rig.joint(0).in_application() && rig.joint(0).version() == test::kVersion2;
  };
  const update::Outcome out = run(rig, 1, v2, {.restart_timeout_us = 1'000'000});
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.code, client::ErrorCode::timeout);
  // Its watchdog resets it (here: three resets); the fourth start is the bootloader's.
  for (int i = 0; i < 3; ++i) rig.joint(0).power_on(rig.bus.now_us());
  EXPECT_FALSE(rig.joint(0).in_application());
  EXPECT_EQ(rig.joint(0).decisions.back().reason, protocol::UpdateResult::trial_failed);
  rig.host.on_step = nullptr;
  rig.joint(0).app_silent = false;
  // And it takes the update again.
  const update::Outcome again = run(rig, 1, make_image(3000, test::kVersion2 + 1, 8));
  ASSERT_TRUE(again.ok) << again.message;
}

}  // namespace
}  // namespace tjc::boot
