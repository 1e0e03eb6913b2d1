// The exhaustive power-cut test of an update: the power fails at every single erase and program
// step of an update (the erases, every word of the stream, the commit, the trial word at the
// next boot and the application's confirm), with every effect the simulated flash models. After
// each cut the device boots into the bootloader or into a complete, valid image (the old one or
// the new one, byte for byte), never anything else; the bootloader's sector and the parameters
// are unchanged; and the update then completes and the new image boots. A second test cuts
// twice: during the update and during the retry after it.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "boot_test_support.hpp"

namespace tjc::boot {
namespace {

using protocol::UpdateResult;
using sim::PowerCutEffect;
using sim::SimFlash;

// A small flash of the F405's shape, so that every step can be cut: a bootloader sector, a
// three-sector slot (2 + 2 + 4 KiB) and two parameter banks.
SimFlash small_flash() {
  return SimFlash({4096, 2048, 2048, 4096, 4096, 4096});
}
constexpr SlotLayout kSlot{1, 3, 0x0800'4200u, 7 * 1024, kBoardStm32f405Joint};
storage::ParamStoreConfig params_config() {
  storage::ParamStoreConfig c;
  c.bank_a_sector = 4;
  c.bank_b_sector = 5;
  return c;
}
const std::vector<storage::ParamEntry> kParams{{1, 5}, {2, 0xDEAD'BEEFu}, {16, 0x4049'0FDBu}};

struct Cut {
  PowerCutEffect effect;
  uint32_t seed;
};
constexpr Cut kCuts[] = {{PowerCutEffect::before, 1},
                         {PowerCutEffect::partial, 3},
                         {PowerCutEffect::partial, 4},
                         {PowerCutEffect::partial, 5},
                         {PowerCutEffect::completed, 1}};

// The update, the boot that follows it and the new image's confirm: the operations a cut can hit.
bool update_boot_confirm(SimFlash& flash, std::span<const uint8_t> file) {
  if (test::run_update(flash, kSlot, file) != UpdateResult::ok) return false;
  if (!decide_boot(flash, kSlot, false).jump) return false;
  return confirm_image(flash, kSlot);
}

// The image bytes in the slot equal one of the files' (the header's words the boot writes aside).
bool slot_holds(const SimFlash& flash, std::span<const uint8_t> file) {
  std::vector<uint8_t> slot(file.size());
  if (file.size() < kHeaderBytes) return false;
  if (slot_read(flash, kSlot, 0, slot) != hal::FlashStatus::ok) return false;
  std::copy(file.begin() + field::confirm, file.begin() + field::checked_end,
            slot.begin() + field::confirm);
  return std::equal(slot.begin(), slot.end(), file.begin());
}

void expect_bootloader_or_valid(SimFlash& flash, std::span<const uint8_t> old_file,
                                std::span<const uint8_t> new_file, const std::string& what,
                                int& to_old, int& to_new, int& stayed) {
  const BootDecision d = decide_boot(flash, kSlot, false);
  if (!d.jump) {
    ++stayed;
    ASSERT_NE(d.reason, UpdateResult::ok) << what;
    return;
  }
  if (d.header.firmware_version == test::kVersion1) {
    ASSERT_TRUE(slot_holds(flash, old_file)) << what;
    ++to_old;
  } else {
    ASSERT_EQ(d.header.firmware_version, test::kVersion2) << what;
    ASSERT_TRUE(slot_holds(flash, new_file)) << what;
    ++to_new;
  }
}

SimFlash installed_old(std::span<const uint8_t> old_file) {
  SimFlash flash = small_flash();
  std::span<uint8_t> boot = flash.raw(0);
  for (std::size_t i = 0; i < boot.size(); ++i) boot[i] = static_cast<uint8_t>(i ^ 0x5A);
  EXPECT_TRUE(storage::ParamStore<SimFlash>(flash, params_config()).save(kParams).ok());
  EXPECT_TRUE(update_boot_confirm(flash, old_file));
  return flash;
}

void expect_params(SimFlash& flash, const std::string& what) {
  std::vector<storage::ParamEntry> p{{1, 0}, {2, 0}, {16, 0}};
  ASSERT_TRUE(storage::ParamStore<SimFlash>(flash, params_config()).load(p).ok()) << what;
  ASSERT_EQ(p, kParams) << what;
}

TEST(PowerCut, EveryStepOfAnUpdateBootsTheBootloaderOrAValidImage) {
  // The old image fits in sector 1, the new one spans all three: the cut hits each erase.
  const std::vector<uint8_t> old_file = test::make_image(1200, test::kVersion1, 11);
  const std::vector<uint8_t> new_file = test::make_image(5000, test::kVersion2, 12);
  const SimFlash base = installed_old(old_file);
  const std::vector<uint8_t> boot_sector(base.raw(0).begin(), base.raw(0).end());
  SimFlash probe = base;
  const uint64_t start = probe.operations();
  ASSERT_TRUE(update_boot_confirm(probe, new_file));
  const uint64_t ops = probe.operations() - start;
  // 3 erases, the stream's words but the magic and the all-ones ones, the magic, a trial word,
  // the confirm word.
  const uint32_t words = static_cast<uint32_t>(new_file.size() + 3) / 4;
  uint32_t blank = 0;
  for (uint32_t w = 1; w < words; ++w) {
    if (load_le32(new_file, 4 * w) == 0xFFFF'FFFFu) ++blank;
  }
  ASSERT_EQ(ops, 3 + (words - 1 - blank) + 1 + 1 + 1);
  int to_old = 0, to_new = 0, stayed = 0, scenarios = 0;
  for (uint64_t step = 0; step < ops; ++step) {
    for (const Cut& cut : kCuts) {
      const std::string what = "step " + std::to_string(step) + " " + to_string(cut.effect) + "/" +
                               std::to_string(cut.seed);
      SimFlash flash = base;
      flash.cut_power_at(flash.operations() + step, cut.effect, cut.seed);
      ASSERT_FALSE(update_boot_confirm(flash, new_file)) << what;
      ASSERT_FALSE(flash.powered()) << what;
      flash.power_on();
      expect_bootloader_or_valid(flash, old_file, new_file, what, to_old, to_new, stayed);
      ASSERT_TRUE(std::equal(boot_sector.begin(), boot_sector.end(), flash.raw(0).begin())) << what;
      expect_params(flash, what);
      // The host tries again: the update completes and the new image starts.
      ASSERT_TRUE(update_boot_confirm(flash, new_file)) << what;
      const BootDecision d = decide_boot(flash, kSlot, false);
      ASSERT_TRUE(d.jump) << what;
      ASSERT_EQ(d.header.firmware_version, test::kVersion2) << what;
      expect_params(flash, what);
      ++scenarios;
    }
  }
  // The old image survives only a cut before the first erase took effect; the new one runs only
  // once its magic is programmed; in between, the bootloader keeps control.
  EXPECT_GT(to_old, 0);
  EXPECT_GT(to_new, 0);
  EXPECT_GT(stayed, scenarios / 2);
  std::printf("update power-cut scenarios: %d (old image %d, new image %d, bootloader %d)\n",
              scenarios, to_old, to_new, stayed);
}

TEST(PowerCut, CutDuringTheRetryAfterACutStillBootsTheBootloaderOrAValidImage) {
  const std::vector<uint8_t> old_file = test::make_image(100, test::kVersion1, 21);
  const std::vector<uint8_t> new_file = test::make_image(2100, test::kVersion2, 22);
  const SimFlash base = installed_old(old_file);
  SimFlash probe = base;
  const uint64_t start = probe.operations();
  ASSERT_TRUE(update_boot_confirm(probe, new_file));
  const uint64_t ops = probe.operations() - start;
  int to_old = 0, to_new = 0, stayed = 0, scenarios = 0;
  // Every 7th first step (the pairs are many): each erase and the commit among them.
  for (uint64_t i = 0; i < ops; ++i) {
    if (i % 7 != 0 && i + 3 < ops) continue;
    for (const Cut& c1 : kCuts) {
      SimFlash once = base;
      once.cut_power_at(once.operations() + i, c1.effect, c1.seed);
      ASSERT_FALSE(update_boot_confirm(once, new_file));
      once.power_on();
      SimFlash retry_probe = once;
      const uint64_t from = retry_probe.operations();
      ASSERT_TRUE(update_boot_confirm(retry_probe, new_file));
      const uint64_t retry_ops = retry_probe.operations() - from;
      for (uint64_t j = 0; j < retry_ops; j += 5) {
        const Cut& c2 = kCuts[(i + j) % std::size(kCuts)];
        const std::string what = "first " + std::to_string(i) + " " + to_string(c1.effect) +
                                 ", retry " + std::to_string(j) + " " + to_string(c2.effect);
        SimFlash flash = once;
        flash.cut_power_at(flash.operations() + j, c2.effect, c2.seed);
        ASSERT_FALSE(update_boot_confirm(flash, new_file)) << what;
        flash.power_on();
        expect_bootloader_or_valid(flash, old_file, new_file, what, to_old, to_new, stayed);
        expect_params(flash, what);
        ASSERT_TRUE(update_boot_confirm(flash, new_file)) << what;
        ++scenarios;
      }
    }
  }
  EXPECT_GT(stayed, 0);
  std::printf("double power-cut scenarios: %d\n", scenarios);
}

}  // namespace
}  // namespace tjc::boot
