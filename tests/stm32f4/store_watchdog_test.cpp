// The board's store supervision (firmware/targets/stm32f405/store_watchdog.hpp) on the IWDG
// driver over register fakes: the setting computed from DS8626's worst case is what reaches PR
// and RLR for a store, the running 100 ms comes back after, and a setting that does not go
// through is reported to the store flow.
#include "store_watchdog.hpp"

#include <gtest/gtest.h>

#include "fake_registers.hpp"
#include "hal/stm32f4/system.hpp"

namespace {

namespace f4 = tjc::hal::stm32f4;
using tjc::test::FakeBus;
using tjc::test::FakeReg;
using namespace tjc::board;

using Wd = f4::Watchdog<f4::IwdgBlock<FakeReg>>;
static_assert(tjc::app::StoreWatchdog<F4StoreWatchdog<Wd>>);

TEST(StoreWatchdog, TheStoresSettingReachesTheIwdgAndTheRunningOneComesBack) {
  FakeBus bus;
  f4::IwdgBlock<FakeReg> w{};
  bus.add_block(w, "IWDG");
  Wd wd(w);
  ASSERT_TRUE(wd.start(0, 799));
  F4StoreWatchdog<Wd> store(wd, {0, 799});
  ASSERT_TRUE(store.widen_to_at_least_ms(kStoreSupervisionMs));
  EXPECT_EQ(w.PR.value, kStoreIwdg.prescaler_code);
  EXPECT_EQ(w.RLR.value, kStoreIwdg.reload);
  // /128 and 2450 counts (the record with the friction feed-forward's two parameters): 6.67 s at
  // the fastest LSI (past the flash driver's longest BSY wait, 4.4 s), 9.8 s nominal (the
  // driver's own figure).
  EXPECT_EQ(w.PR.value, 5u);
  EXPECT_EQ(w.RLR.value, 2449u);
  EXPECT_EQ(Wd::nominal_timeout_ms(w.PR.value, w.RLR.value), 9800u);
  ASSERT_TRUE(store.restore_run_timeout());
  EXPECT_EQ(w.PR.value, 0u);
  EXPECT_EQ(w.RLR.value, 799u);
  w.SR.value = f4::iwdg::kSrPvu;  // an update that never completes
  EXPECT_FALSE(store.widen_to_at_least_ms(kStoreSupervisionMs));
  EXPECT_FALSE(store.restore_run_timeout());
}

TEST(StoreWatchdog, TheSettingIsTheFinestThatLastsAtTheFastestLsi) {
  for (const uint32_t ms : {1u, 100u, 348u, 349u, 1000u, 3066u, 5000u, 20000u}) {
    const IwdgSetting s = iwdg_at_least_ms(ms);
    EXPECT_GE(iwdg_timeout_ms(s, kLsiMaxHz), ms) << ms << " ms";
    EXPECT_LE(s.reload, 4095u);
    if (s.prescaler_code > 0) {  // the next finer divider could not count that far
      const IwdgSetting finer{s.prescaler_code - 1, 4095};
      EXPECT_LT(iwdg_timeout_ms(finer, kLsiMaxHz), ms) << ms << " ms";
    }
    if (s.reload > 0) {  // one count less would be too short
      const IwdgSetting shorter{s.prescaler_code, s.reload - 1};
      EXPECT_LT(iwdg_timeout_ms(shorter, kLsiMaxHz), ms) << ms << " ms";
    }
  }
  // Beyond what the IWDG can count: the longest setting.
  const IwdgSetting longest = iwdg_at_least_ms(60'000);
  EXPECT_EQ(longest.prescaler_code, 6u);
  EXPECT_EQ(longest.reload, 4095u);
}

}  // namespace
