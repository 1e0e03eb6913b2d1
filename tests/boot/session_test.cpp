// The update session and the boot decision on the simulated F405 flash: a complete update boots
// the new image and leaves the bootloader's sector and the parameter banks as they were; requests
// out of order are refused with their reason and change nothing; verify refuses a wrong CRC and
// a wrong board; the trial boot gives an unconfirmed image three starts.
#include <gtest/gtest.h>

#include <algorithm>

#include "boot_test_support.hpp"
#include "storage/crc32.hpp"

namespace tjc::boot {
namespace {

using protocol::BootState;
using protocol::UpdateOp;
using protocol::UpdateResult;
using sim::SimFlash;
using test::make_image;
using test::run_update;

SimFlash f405_with_bootloader_and_params() {
  SimFlash flash = SimFlash::stm32f405();
  std::span<uint8_t> boot = flash.raw(0);
  for (std::size_t i = 0; i < boot.size(); ++i) boot[i] = static_cast<uint8_t>(i * 7 + 1);
  const std::vector<storage::ParamEntry> params{{1, 11}, {2, 22}, {16, 0x3F80'0000u}};
  EXPECT_TRUE(storage::ParamStore<SimFlash>(flash, test::param_config()).save(params).ok());
  return flash;
}

std::vector<storage::ParamEntry> load_params(SimFlash& flash) {
  std::vector<storage::ParamEntry> p{{1, 0}, {2, 0}, {16, 0}};
  EXPECT_TRUE(storage::ParamStore<SimFlash>(flash, test::param_config()).load(p).ok());
  return p;
}

protocol::UpdateStatus command(UpdateSession<SimFlash>& s, UpdateOp op, uint32_t value = 0,
                               BootAction* action = nullptr) {
  protocol::UpdateCommand c;
  c.op = op;
  c.value = value;
  protocol::UpdateStatus st;
  const BootAction a = s.on_command(c, st);
  if (action != nullptr) *action = a;
  return st;
}

protocol::UpdateStatus data(UpdateSession<SimFlash>& s, std::span<const uint8_t> file,
                            uint32_t offset, bool fd = false) {
  protocol::UpdateData d;
  d.offset = offset;
  d.fd = fd;
  d.data.fill(0xFF);
  const uint32_t n = fd ? 61u : 5u;
  for (uint32_t i = 0; i < n && offset + i < file.size(); ++i) d.data[i] = file[offset + i];
  protocol::UpdateStatus st;
  s.on_data(d, st);
  return st;
}

TEST(UpdateSession, CompleteUpdateBootsTheNewImageAndKeepsTheRest) {
  SimFlash flash = f405_with_bootloader_and_params();
  const std::vector<uint8_t> boot_before(flash.raw(0).begin(), flash.raw(0).end());
  const std::vector<uint8_t> v2 = make_image(64 * 1024, test::kVersion2, 9);
  std::vector<uint64_t> erases_before;
  for (uint32_t s = 0; s < 12; ++s) erases_before.push_back(flash.erase_count(s));
  ASSERT_EQ(run_update(flash, kStm32f405Slot, v2), UpdateResult::ok);
  // 66,048 B reach into sector 4: sectors 1-4 erased once each, nothing else.
  for (uint32_t s = 0; s < 12; ++s) {
    EXPECT_EQ(flash.erase_count(s) - erases_before[s], (s >= 1 && s <= 4) ? 1u : 0u)
        << "sector " << s;
  }
  EXPECT_TRUE(std::equal(boot_before.begin(), boot_before.end(), flash.raw(0).begin()));
  EXPECT_EQ(load_params(flash),
            (std::vector<storage::ParamEntry>{{1, 11}, {2, 22}, {16, 0x3F80'0000u}}));
  const BootDecision d = decide_boot(flash, kStm32f405Slot, false);
  ASSERT_TRUE(d.jump);
  EXPECT_EQ(d.header.firmware_version, test::kVersion2);
  EXPECT_EQ(d.trial, 1u);
  // The slot holds the file byte for byte, but for the trial word just programmed.
  std::vector<uint8_t> slot(v2.size());
  ASSERT_EQ(slot_read(flash, kStm32f405Slot, 0, slot), hal::FlashStatus::ok);
  std::vector<uint8_t> expected = v2;
  store_le32(expected, field::trial, 0);
  EXPECT_EQ(slot, expected);
}

TEST(UpdateSession, SmallImageErasesOnlyTheHeaderSector) {
  SimFlash flash = f405_with_bootloader_and_params();
  ASSERT_EQ(run_update(flash, kStm32f405Slot, make_image(3000, test::kVersion1, 1)),
            UpdateResult::ok);
  EXPECT_EQ(flash.erase_count(1), 1u);
  EXPECT_EQ(flash.erase_count(2), 0u);
  EXPECT_TRUE(decide_boot(flash, kStm32f405Slot, false).jump);
}

TEST(UpdateSession, RequestsOutOfOrderAreRefusedAndChangeNothing) {
  SimFlash flash = SimFlash::stm32f405();
  const std::vector<uint8_t> file = make_image(100, test::kVersion2, 3);
  UpdateSession<SimFlash> s(flash, kStm32f405Slot, UpdateResult::no_image);
  EXPECT_EQ(s.status().state, BootState::idle);
  EXPECT_EQ(s.status().result, UpdateResult::no_image);
  EXPECT_EQ(s.status().value, kBoardStm32f405Joint);
  EXPECT_EQ(data(s, file, 0).result, UpdateResult::wrong_state);  // before erase
  EXPECT_EQ(command(s, UpdateOp::verify, 1).result, UpdateResult::wrong_state);
  EXPECT_EQ(command(s, UpdateOp::boot).result, UpdateResult::wrong_state);
  EXPECT_EQ(command(s, UpdateOp::erase, 1024 * 1024).result, UpdateResult::too_large);
  EXPECT_EQ(command(s, UpdateOp::erase, 100).result, UpdateResult::too_large);  // < a header
  EXPECT_EQ(flash.operations(), 0u);                                            // nothing erased
  EXPECT_EQ(command(s, UpdateOp::erase, static_cast<uint32_t>(file.size())).state,
            BootState::erasing);
  // A repeated erase (its answer lost) does not start over.
  EXPECT_EQ(command(s, UpdateOp::erase, static_cast<uint32_t>(file.size())).state,
            BootState::erasing);
  protocol::UpdateStatus st;
  while (!s.poll(st)) {
  }
  EXPECT_EQ(st.state, BootState::receiving);
  EXPECT_EQ(flash.erase_count(1), 1u);
  EXPECT_EQ(data(s, file, 5).result, UpdateResult::out_of_order);  // ahead: dropped
  EXPECT_EQ(data(s, file, 0).next_offset, 5u);
  const protocol::UpdateStatus dup = data(s, file, 0);  // a duplicate
  EXPECT_EQ(dup.result, UpdateResult::out_of_order);
  EXPECT_EQ(dup.next_offset, 5u);
  EXPECT_EQ(command(s, UpdateOp::verify, storage::crc32(file)).result, UpdateResult::wrong_state);
  for (uint32_t off = 5; off < file.size(); off += 5)
    ASSERT_EQ(data(s, file, off).result, UpdateResult::ok);
  EXPECT_EQ(s.status().next_offset, file.size());
  BootAction a = BootAction::none;
  command(s, UpdateOp::boot, 0, &a);
  EXPECT_EQ(a, BootAction::none);                                // not verified yet
  EXPECT_FALSE(decide_boot(flash, kStm32f405Slot, false).jump);  // no magic before the commit
  const protocol::UpdateStatus v = command(s, UpdateOp::verify, storage::crc32(file));
  EXPECT_EQ(v.state, BootState::verified);
  EXPECT_EQ(v.value, storage::crc32(file));
  EXPECT_EQ(command(s, UpdateOp::verify, storage::crc32(file)).state, BootState::verified);
  EXPECT_EQ(command(s, UpdateOp::boot, 0, &a).state, BootState::booting);
  EXPECT_EQ(a, BootAction::boot);
}

TEST(UpdateSession, FdFramesCarrySixtyOneBytes) {
  SimFlash flash = SimFlash::stm32f405();
  const std::vector<uint8_t> file = make_image(2000, test::kVersion2, 4);
  UpdateSession<SimFlash> s(flash, kStm32f405Slot, UpdateResult::no_image);
  command(s, UpdateOp::erase, static_cast<uint32_t>(file.size()));
  protocol::UpdateStatus st;
  while (!s.poll(st)) {
  }
  int frames = 0;
  for (uint32_t off = 0; off < file.size(); off += 61, ++frames) {
    ASSERT_EQ(data(s, file, off, true).result, UpdateResult::ok);
  }
  EXPECT_EQ(frames, (2512 + 60) / 61);
  EXPECT_EQ(command(s, UpdateOp::verify, storage::crc32(file)).state, BootState::verified);
}

TEST(UpdateSession, VerifyRefusesAWrongCrcAndAnotherBoardsImage) {
  {
    SimFlash flash = SimFlash::stm32f405();
    const std::vector<uint8_t> file = make_image(600, test::kVersion2, 5);
    UpdateSession<SimFlash> s(flash, kStm32f405Slot, UpdateResult::no_image);
    command(s, UpdateOp::erase, static_cast<uint32_t>(file.size()));
    protocol::UpdateStatus st;
    while (!s.poll(st)) {
    }
    for (uint32_t off = 0; off < file.size(); off += 5) data(s, file, off);
    const protocol::UpdateStatus v = command(s, UpdateOp::verify, storage::crc32(file) ^ 1u);
    EXPECT_EQ(v.state, BootState::idle);
    EXPECT_EQ(v.result, UpdateResult::crc_mismatch);
    EXPECT_EQ(decide_boot(flash, kStm32f405Slot, false).reason, UpdateResult::no_image);
  }
  SimFlash flash = SimFlash::stm32f405();
  const std::vector<uint8_t> other = make_image(600, test::kVersion2, 5, kBoardSilJoint);
  EXPECT_EQ(run_update(flash, kStm32f405Slot, other), UpdateResult::wrong_board);
  EXPECT_EQ(decide_boot(flash, kStm32f405Slot, false).reason, UpdateResult::no_image);
}

TEST(BootDecision, CorruptedImageOrHeaderStays) {
  SimFlash flash = SimFlash::stm32f405();
  ASSERT_EQ(run_update(flash, kStm32f405Slot, make_image(5000, test::kVersion2, 6)),
            UpdateResult::ok);
  SimFlash flipped = flash;
  flipped.raw(1)[kHeaderBytes + 4000] ^= 0x04;
  EXPECT_EQ(decide_boot(flipped, kStm32f405Slot, false).reason, UpdateResult::bad_crc);
  SimFlash header = flash;
  header.raw(1)[field::firmware_version] ^= 0x01;
  EXPECT_EQ(decide_boot(header, kStm32f405Slot, false).reason, UpdateResult::bad_header);
  SlotLayout sil = kStm32f405Slot;
  sil.board_id = kBoardSilJoint;
  EXPECT_EQ(decide_boot(flash, sil, false).reason, UpdateResult::wrong_board);
  EXPECT_EQ(decide_boot(flash, kStm32f405Slot, true).reason, UpdateResult::requested);
}

TEST(BootDecision, AnUnconfirmedImageGetsThreeStartsAConfirmedOneEvery) {
  SimFlash flash = SimFlash::stm32f405();
  ASSERT_EQ(run_update(flash, kStm32f405Slot, make_image(700, test::kVersion2, 7)),
            UpdateResult::ok);
  SimFlash confirmed = flash;
  for (uint32_t t = 1; t <= 3; ++t) {
    const BootDecision d = decide_boot(flash, kStm32f405Slot, false);
    ASSERT_TRUE(d.jump) << t;
    EXPECT_EQ(d.trial, t);
  }
  const BootDecision last = decide_boot(flash, kStm32f405Slot, false);
  EXPECT_FALSE(last.jump);
  EXPECT_EQ(last.reason, UpdateResult::trial_failed);
  // Confirmed in its first start: every later start is a plain one, no flash written.
  ASSERT_TRUE(decide_boot(confirmed, kStm32f405Slot, false).jump);
  ASSERT_TRUE(confirm_image(confirmed, kStm32f405Slot));
  const uint64_t ops = confirmed.operations();
  for (int i = 0; i < 5; ++i) {
    const BootDecision d = decide_boot(confirmed, kStm32f405Slot, false);
    ASSERT_TRUE(d.jump);
    EXPECT_EQ(d.trial, 0u);
  }
  EXPECT_EQ(confirmed.operations(), ops);
}

}  // namespace
}  // namespace tjc::boot
