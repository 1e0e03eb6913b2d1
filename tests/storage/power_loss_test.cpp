// The exhaustive power-loss test: for a sequence of saves, the power fails at every single erase
// and program step of every save, with every effect the simulated flash models (the step not
// started, partly done with three different patterns, done but unacknowledged). After each cut
// the device boots with exactly the parameters before the save, or (only when the commit word
// was completely programmed) exactly the new ones: never a mix, never nothing. Then it must be
// able to save again. A second test cuts power twice: during a save and during the retry after
// it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "storage_test_support.hpp"

namespace tjc::storage {
namespace {

using sim::PowerCutEffect;
using sim::SimFlash;
using test::config;
using test::defaults;
using test::make_flash;
using test::overlay;
using test::Store;
using test::value_for;

struct Cut {
  PowerCutEffect effect;
  uint32_t seed;
};
// The partial seeds pick the erase densities 1/16, 1/2 and 15/16 (seed % 3) and different bit
// subsets for the programs.
constexpr Cut kCuts[] = {{PowerCutEffect::before, 1},
                         {PowerCutEffect::partial, 3},
                         {PowerCutEffect::partial, 4},
                         {PowerCutEffect::partial, 5},
                         {PowerCutEffect::completed, 1}};

std::string describe(std::size_t save, uint64_t step, const Cut& c) {
  return "save " + std::to_string(save) + " step " + std::to_string(step) + " " +
         to_string(c.effect) + "/" + std::to_string(c.seed);
}

// The saves: all parameters; all with other values; a subset (the rest must come back as
// defaults); with ids this firmware does not know; an empty record; all again.
std::vector<std::vector<ParamEntry>> save_sequence() {
  std::vector<std::vector<ParamEntry>> saves;
  const std::vector<ParamEntry> all = defaults();
  for (const uint32_t g : {1u, 2u}) {
    std::vector<ParamEntry> s = all;
    for (ParamEntry& e : s) e.value = value_for(e.id, g);
    saves.push_back(s);
  }
  std::vector<ParamEntry> subset(all.begin(), all.begin() + 12);
  for (ParamEntry& e : subset) e.value = value_for(e.id, 3);
  saves.push_back(subset);
  std::vector<ParamEntry> with_unknown = subset;
  for (ParamEntry& e : with_unknown) e.value = value_for(e.id, 4);
  with_unknown.push_back({300, 1});
  with_unknown.push_back({301, 0xFFFF'FFFFu});  // a value that programs nothing
  saves.push_back(with_unknown);
  saves.push_back({});
  std::vector<ParamEntry> last = all;
  for (ParamEntry& e : last) e.value = value_for(e.id, 6);
  saves.push_back(last);
  return saves;
}

// Boots a fresh store on `flash`: the parameters it comes up with, and its report.
std::vector<ParamEntry> boot(SimFlash& flash, LoadReport* report) {
  std::vector<ParamEntry> p = defaults();
  *report = Store(flash, config()).load(p);
  return p;
}

// Operations a successful save from `state` takes.
uint64_t ops_of_save(const SimFlash& state, const std::vector<ParamEntry>& params) {
  SimFlash probe = state;
  Store store(probe, config());
  const uint64_t start = probe.operations();
  EXPECT_TRUE(store.save(params).ok());
  return probe.operations() - start;
}

TEST(PowerLoss, EveryStepOfEverySaveBootsOldOrNew) {
  const std::vector<std::vector<ParamEntry>> saves = save_sequence();
  SimFlash state = make_flash();  // the flash before save s
  std::vector<ParamEntry> before = defaults();
  int scenarios = 0;
  int new_wins = 0;
  for (std::size_t s = 0; s < saves.size(); ++s) {
    const std::vector<ParamEntry> after = overlay(defaults(), saves[s]);
    const uint64_t ops = ops_of_save(state, saves[s]);
    // erase + payload words + header words (commit last)
    ASSERT_EQ(ops, 1 + record::record_bytes(static_cast<uint32_t>(saves[s].size())) / 4);
    for (uint64_t step = 0; step < ops; ++step) {
      for (const Cut& cut : kCuts) {
        const std::string what = describe(s, step, cut);
        SimFlash flash = state;
        const std::vector<uint8_t> code(flash.raw(0).begin(), flash.raw(0).end());
        {
          // The running firmware: booted, then saving when the power fails.
          Store store(flash, config());
          std::vector<ParamEntry> p = defaults();
          store.load(p);
          flash.cut_power_at(flash.operations() + step, cut.effect, cut.seed);
          const StoreResult r = store.save(saves[s]);
          ASSERT_FALSE(r.ok()) << what;
          ASSERT_EQ(r.flash, hal::FlashStatus::power_lost) << what;
        }
        flash.power_on();
        LoadReport report;
        const std::vector<ParamEntry> got = boot(flash, &report);
        const bool committed = step == ops - 1 && cut.effect == PowerCutEffect::completed;
        if (committed) {
          ASSERT_TRUE(report.ok()) << what;
          ASSERT_EQ(report.sequence, s + 1) << what;
          ASSERT_EQ(got, after) << what;
          ++new_wins;
        } else {
          ASSERT_EQ(got, before) << what;
          if (s == 0) {
            // Nothing was ever saved: the defaults, and the report says there is no record.
            ASSERT_FALSE(report.ok()) << what;
            ASSERT_TRUE(report.status == LoadStatus::no_record ||
                        report.status == LoadStatus::no_valid_record)
                << what;
          } else {
            ASSERT_TRUE(report.ok()) << what;
            ASSERT_EQ(report.sequence, s) << what;
          }
        }
        ASSERT_TRUE(std::equal(code.begin(), code.end(), flash.raw(0).begin())) << what;
        // After the interruption the device saves again and boots the new parameters.
        ASSERT_TRUE(Store(flash, config()).save(saves[s]).ok()) << what;
        ASSERT_EQ(boot(flash, &report), after) << what;
        ++scenarios;
      }
    }
    // Move on: the save done completely.
    ASSERT_TRUE(Store(state, config()).save(saves[s]).ok());
    before = after;
  }
  EXPECT_EQ(new_wins, static_cast<int>(saves.size()));
  RecordProperty("scenarios", scenarios);
  std::printf("power-loss scenarios: %d\n", scenarios);
}

TEST(PowerLoss, CutDuringTheRetryAfterACutStillBootsOldOrNew) {
  // Small records keep the (steps x steps) product small: 4 parameters, 1 + 8 + 8 = 13 steps.
  const std::vector<ParamEntry> first{{1, 10}, {2, 20}, {3, 30}, {16, 40}};
  const std::vector<ParamEntry> second{{1, 11}, {2, 21}, {3, 31}, {16, 41}};
  const std::vector<ParamEntry> third{{1, 12}, {2, 22}, {3, 32}, {16, 42}};
  SimFlash base = make_flash();
  ASSERT_TRUE(Store(base, config()).save(first).ok());
  ASSERT_TRUE(Store(base, config()).save(second).ok());
  const std::vector<ParamEntry> old_p = overlay(defaults(), second);
  const std::vector<ParamEntry> new_p = overlay(defaults(), third);
  const uint64_t ops = ops_of_save(base, third);
  int scenarios = 0;
  for (uint64_t i = 0; i < ops; ++i) {
    for (const Cut& c1 : kCuts) {
      SimFlash once = base;
      once.cut_power_at(once.operations() + i, c1.effect, c1.seed);
      ASSERT_FALSE(Store(once, config()).save(third).ok());
      once.power_on();
      for (uint64_t j = 0; j < ops; ++j) {
        for (const Cut& c2 : kCuts) {
          const std::string what = describe(0, i, c1) + " then " + describe(1, j, c2);
          SimFlash flash = once;
          Store store(flash, config());
          std::vector<ParamEntry> p = defaults();
          store.load(p);
          const bool first_committed = i == ops - 1 && c1.effect == PowerCutEffect::completed;
          ASSERT_EQ(p, first_committed ? new_p : old_p) << what;
          flash.cut_power_at(flash.operations() + j, c2.effect, c2.seed);
          ASSERT_FALSE(store.save(third).ok()) << what;
          flash.power_on();
          LoadReport report;
          const std::vector<ParamEntry> got = boot(flash, &report);
          ASSERT_TRUE(report.ok()) << what;
          const bool second_committed = j == ops - 1 && c2.effect == PowerCutEffect::completed;
          if (first_committed || second_committed) {
            ASSERT_EQ(got, new_p) << what;
          } else {
            ASSERT_EQ(got, old_p) << what;
          }
          ++scenarios;
        }
      }
    }
  }
  std::printf("double power-loss scenarios: %d\n", scenarios);
}

}  // namespace
}  // namespace tjc::storage
