// The STM32F4 flash driver as a hal::SectorFlash (F4SectorFlash), against a register fake that
// plays the controller (keys, BSY, SR error flags) and a fake flash array that erases on STRT and
// programs (old & new) only while PG is set; the cache reset after each operation; the parameter
// store running on top of it; the watchdog's run-time timeout change.
#include <gtest/gtest.h>

#include <array>
#include <map>
#include <vector>

#include "fake_registers.hpp"
#include "hal/stm32f4/flash.hpp"
#include "hal/stm32f4/system.hpp"
#include "storage/param_store.hpp"

namespace f4 = tjc::hal::stm32f4;
using tjc::hal::FlashStatus;
using tjc::test::FakeBus;
using tjc::test::FakeReg;

namespace {

struct FlashHw {
  FakeBus bus;
  f4::FlashBlock<FakeReg> fl{};
  std::map<uint32_t, uint32_t> cells;  // absent: erased
  int busy_polls = 0;
  bool unlockable = true;
  bool memory_writable = true;
  uint32_t raise_on_strt = 0;   // SR flags the next erase raises
  uint32_t raise_on_write = 0;  // SR flags a programmed word raises (nothing programmed then)
  uint32_t last_key = 0;

  FlashHw() {
    bus.add_block(fl, "FLASH");
    fl.CR.value = f4::flash::kCrLock;
    fl.ACR.value = 5u | f4::flash::kAcrPrften | f4::flash::kAcrIcen | f4::flash::kAcrDcen;
    bus.on_write(fl.KEYR, [this](uint32_t v) {
      if (unlockable && last_key == f4::flash::kKey1 && v == f4::flash::kKey2) {
        fl.CR.value &= ~f4::flash::kCrLock;
      }
      last_key = v;
    });
    bus.on_write(fl.CR, [this](uint32_t v) {
      if ((bus.old_value & f4::flash::kCrLock) != 0 && (v & f4::flash::kCrLock) == 0) {
        fl.CR.value = bus.old_value;  // LOCK is only cleared by the key sequence
        return;
      }
      if ((v & f4::flash::kCrStrt) != 0 && (v & f4::flash::kCrSer) != 0) {
        const uint32_t sector = (v & f4::flash::kCrSnbMask) >> f4::flash::kCrSnbShift;
        fl.SR.value |= f4::flash::kSrBsy | raise_on_strt;
        busy_polls = 3;
        if (raise_on_strt == 0) {
          const uint32_t lo = f4::flash_sector_address(sector);
          const uint32_t hi = lo + f4::flash_sector_size(sector);
          cells.erase(cells.lower_bound(lo), cells.lower_bound(hi));
        }
        fl.CR.value &= ~f4::flash::kCrStrt;  // STRT reads back 0 once the operation starts
      }
    });
    bus.on_write(fl.SR, [this](uint32_t v) { fl.SR.value = bus.old_value & ~v; });  // rc_w1
    bus.on_read(fl.SR, [this] {
      if (busy_polls > 0 && --busy_polls == 0) fl.SR.value &= ~f4::flash::kSrBsy;
    });
  }
  uint32_t word(uint32_t a) const {
    auto it = cells.find(a);
    return it == cells.end() ? 0xFFFF'FFFFu : it->second;
  }
  // The ACR writes that reset the D-cache (DCRST with DCEN off).
  int dcache_resets() const {
    int n = 0;
    for (const uint32_t v : bus.writes_to("FLASH", 0x00)) {
      if ((v & f4::flash::kAcrDcrst) != 0 && (v & f4::flash::kAcrDcen) == 0) ++n;
    }
    return n;
  }
};

struct FakeFlashMemory {
  FlashHw* hw;
  void write32(uint32_t a, uint32_t v) {
    if ((hw->fl.CR.value & f4::flash::kCrPg) == 0) {
      hw->fl.SR.value |= f4::flash::kSrPgserr;  // a write without PG: sequence error
      return;
    }
    if (hw->raise_on_write != 0) {
      hw->fl.SR.value |= hw->raise_on_write;
      return;
    }
    hw->busy_polls = 1;
    hw->fl.SR.value |= f4::flash::kSrBsy;
    if (hw->memory_writable) hw->cells[a] = hw->word(a) & v;
  }
  uint32_t read32(uint32_t a) const { return hw->word(a); }
  void copy(uint32_t a, std::span<uint8_t> out) const {
    for (std::size_t i = 0; i < out.size(); ++i) {
      const uint32_t addr = a + static_cast<uint32_t>(i);
      out[i] = static_cast<uint8_t>(hw->word(addr & ~3u) >> (8 * (addr & 3u)));
    }
  }
};

using Flash = f4::F4SectorFlash<f4::FlashBlock<FakeReg>, FakeFlashMemory>;
static_assert(tjc::hal::SectorFlash<Flash>);

TEST(Stm32SectorFlash, GeometryOfTheF405) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  EXPECT_EQ(flash.sector_count(), 12u);
  EXPECT_EQ(flash.sector_size(0), 16384u);
  EXPECT_EQ(flash.sector_size(3), 16384u);
  EXPECT_EQ(flash.sector_size(4), 65536u);
  EXPECT_EQ(flash.sector_size(5), 131072u);
  EXPECT_EQ(flash.sector_size(11), 131072u);
  EXPECT_EQ(flash.sector_size(12), 0u);
  uint32_t total = 0;
  for (uint32_t s = 0; s < flash.sector_count(); ++s) {
    EXPECT_EQ(f4::flash_sector_address(s), 0x0800'0000u + total) << "sector " << s;
    total += flash.sector_size(s);
  }
  EXPECT_EQ(total, 1024u * 1024u);
}

TEST(Stm32SectorFlash, EraseThroughTheConceptUnlocksErasesFlushesAndLocks) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  hw.cells[0x080C'0010] = 0x1234'5678u;  // in sector 10
  hw.cells[0x080E'0000] = 0x0u;          // sector 11: untouched by erasing 10
  const uint32_t acr_before = hw.fl.ACR.value;
  ASSERT_EQ(flash.erase_sector(10), FlashStatus::ok);
  EXPECT_EQ(hw.word(0x080C'0010), 0xFFFF'FFFFu);
  EXPECT_EQ(hw.word(0x080E'0000), 0x0u);
  const std::vector<uint32_t> keys = hw.bus.writes_to("FLASH", 0x04);
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0], 0x4567'0123u);
  EXPECT_EQ(keys[1], 0xCDEF'89ABu);
  const std::vector<uint32_t> cr = hw.bus.writes_to("FLASH", 0x10);
  ASSERT_GE(cr.size(), 4u);
  EXPECT_EQ(cr[0], f4::flash::kCrSer | (10u << 3) | f4::flash::kCrPsizeX32);
  EXPECT_EQ(cr[1], cr[0] | f4::flash::kCrStrt);
  EXPECT_EQ(cr.back() & f4::flash::kCrLock, f4::flash::kCrLock);  // locked again
  EXPECT_EQ(hw.fl.CR.value & (f4::flash::kCrSer | f4::flash::kCrSnbMask), 0u);
  // The key sequence comes before the erase, the lock after it.
  EXPECT_LT(hw.bus.first_write("FLASH", 0x04), hw.bus.first_write("FLASH", 0x10));
  // Both caches reset after the erase (I and D), ACR as it was.
  EXPECT_EQ(hw.dcache_resets(), 1);
  bool icache_reset = false;
  for (const uint32_t v : hw.bus.writes_to("FLASH", 0x00)) {
    if ((v & f4::flash::kAcrIcrst) != 0 && (v & f4::flash::kAcrIcen) == 0) icache_reset = true;
  }
  EXPECT_TRUE(icache_reset);
  EXPECT_EQ(hw.fl.ACR.value, acr_before);
  EXPECT_GT(hw.bus.first_write("FLASH", 0x00, f4::flash::kAcrDcrst, f4::flash::kAcrDcrst),
            hw.bus.first_write("FLASH", 0x10, f4::flash::kCrStrt, f4::flash::kCrStrt));
}

TEST(Stm32SectorFlash, ProgramWordAtASectorOffsetAndReadItBack) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  ASSERT_EQ(flash.program_word(11, 8, 0x1234'5678u), FlashStatus::ok);
  EXPECT_EQ(hw.word(0x080E'0008), 0x1234'5678u);
  const std::vector<uint32_t> cr = hw.bus.writes_to("FLASH", 0x10);
  ASSERT_GE(cr.size(), 2u);
  EXPECT_EQ(cr.front(), f4::flash::kCrPg | f4::flash::kCrPsizeX32);
  EXPECT_EQ(hw.fl.CR.value & f4::flash::kCrPg, 0u);
  EXPECT_TRUE(hw.fl.CR.value & f4::flash::kCrLock);
  EXPECT_EQ(hw.dcache_resets(), 1);  // before the driver's read back
  std::array<uint8_t, 6> out{};
  ASSERT_EQ(flash.read(11, 7, out), FlashStatus::ok);  // little-endian, unaligned start
  EXPECT_EQ(out[0], 0xFF);
  EXPECT_EQ(out[1], 0x78);
  EXPECT_EQ(out[4], 0x12);
  EXPECT_EQ(out[5], 0xFF);
  // Clearing further bits is allowed; a 0 -> 1 change is refused before anything is written.
  EXPECT_EQ(flash.program_word(11, 8, 0x0234'5678u), FlashStatus::ok);
  EXPECT_EQ(hw.word(0x080E'0008), 0x0234'5678u);
  hw.bus.clear();
  EXPECT_EQ(flash.program_word(11, 8, 0x1234'5678u), FlashStatus::not_erased);
  EXPECT_TRUE(hw.bus.writes_to("FLASH", 0x04).empty());  // not even unlocked
  EXPECT_EQ(hw.word(0x080E'0008), 0x0234'5678u);
}

TEST(Stm32SectorFlash, ArgumentErrorsAreCaughtBeforeTheController) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  std::array<uint8_t, 8> out{};
  EXPECT_EQ(flash.erase_sector(12), FlashStatus::out_of_range);
  EXPECT_EQ(flash.program_word(12, 0, 0), FlashStatus::out_of_range);
  EXPECT_EQ(flash.program_word(0, 0x4000, 0), FlashStatus::out_of_range);  // past 16 KiB
  EXPECT_EQ(flash.program_word(0, 0x3FFE, 0), FlashStatus::out_of_range);  // straddles the end
  EXPECT_EQ(flash.program_word(4, 0xFFFC, 0), FlashStatus::ok);            // last word of 64 KiB
  EXPECT_EQ(flash.program_word(5, 2, 0), FlashStatus::misaligned);
  EXPECT_EQ(flash.read(0, 0x3FFC, out), FlashStatus::out_of_range);
  EXPECT_EQ(flash.read(12, 0, out), FlashStatus::out_of_range);
  EXPECT_EQ(flash.read(0, 0x3FF8, out), FlashStatus::ok);
  EXPECT_EQ(flash.read(0, 0x4000, std::span<uint8_t>{}), FlashStatus::ok);
}

TEST(Stm32SectorFlash, ControllerErrorsMapToTheConceptsStatuses) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  hw.raise_on_strt = f4::flash::kSrWrperr;  // the sector is write protected (option bytes)
  EXPECT_EQ(flash.erase_sector(6), FlashStatus::write_protected);
  hw.raise_on_strt = f4::flash::kSrPgserr;
  EXPECT_EQ(flash.erase_sector(6), FlashStatus::hardware_error);
  hw.raise_on_strt = f4::flash::kSrOperr;
  EXPECT_EQ(flash.erase_sector(6), FlashStatus::hardware_error);
  hw.raise_on_strt = 0;
  EXPECT_EQ(flash.erase_sector(6), FlashStatus::ok);  // the stale flags are cleared first
  hw.raise_on_write = f4::flash::kSrPgaerr;
  EXPECT_EQ(flash.program_word(6, 0, 0xA5A5'A5A5u), FlashStatus::misaligned);
  hw.raise_on_write = f4::flash::kSrPgperr;
  EXPECT_EQ(flash.program_word(6, 0, 0xA5A5'A5A5u), FlashStatus::misaligned);
  hw.raise_on_write = f4::flash::kSrWrperr;
  EXPECT_EQ(flash.program_word(6, 0, 0xA5A5'A5A5u), FlashStatus::write_protected);
  hw.raise_on_write = 0;
  hw.memory_writable = false;  // the word does not take: the driver's read back sees it
  EXPECT_EQ(flash.program_word(6, 0, 0xA5A5'A5A5u), FlashStatus::hardware_error);
  EXPECT_TRUE(hw.fl.CR.value & f4::flash::kCrLock);  // locked after every failure too
}

TEST(Stm32SectorFlash, LockedControllerAndStuckBusy) {
  FlashHw hw;
  hw.unlockable = false;  // keys refused (a second wrong sequence locks until reset)
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 50);
  EXPECT_EQ(flash.erase_sector(10), FlashStatus::write_protected);
  EXPECT_EQ(flash.program_word(10, 0, 0), FlashStatus::write_protected);
  EXPECT_EQ(hw.bus.first_write("FLASH", 0x10, f4::flash::kCrSer, f4::flash::kCrSer), -1);
  hw.unlockable = true;
  hw.fl.SR.value = f4::flash::kSrBsy;  // BSY never clears
  hw.bus.on_read(hw.fl.SR, [] {});
  EXPECT_EQ(flash.erase_sector(10), FlashStatus::hardware_error);
}

// The QEMU netduinoplus2 case: controller registers read 0 (no LOCK, never BSY, no flags) and the
// flash array is ROM. The erase "succeeds" but changes nothing: the store's blank check fails.
TEST(Stm32SectorFlash, UnmodelledControllerOverRomEndsInTheStoresBlankCheck) {
  FakeBus bus;
  f4::FlashBlock<FakeReg> fl{};
  bus.add_block(fl, "FLASH");
  for (FakeReg* r : {&fl.ACR, &fl.KEYR, &fl.SR, &fl.CR}) {
    bus.on_write(*r, [r](uint32_t) { r->value = 0; });  // writes ignored, reads 0
  }
  struct RomMemory {
    void write32(uint32_t, uint32_t) {}
    uint32_t read32(uint32_t) const { return 0; }
    void copy(uint32_t, std::span<uint8_t> out) const {
      for (uint8_t& b : out) b = 0;
    }
  };
  f4::F4SectorFlash<f4::FlashBlock<FakeReg>, RomMemory> flash(fl, RomMemory{}, 1000);
  tjc::storage::ParamStore<decltype(flash), 8> store(flash, {10, 11});
  std::array<tjc::storage::ParamEntry, 2> params{{{1, 5}, {2, 7}}};
  const tjc::storage::LoadReport load = store.load(params);
  EXPECT_EQ(load.status, tjc::storage::LoadStatus::no_valid_record);
  const tjc::storage::StoreResult r = store.save(params);
  EXPECT_EQ(r.status, tjc::storage::StoreStatus::blank_check_failed);
  EXPECT_EQ(r.bank, tjc::storage::Bank::a);
}

TEST(Stm32SectorFlash, TheParameterStoreRunsOnTheRegisterLevelDriver) {
  FlashHw hw;
  Flash flash(hw.fl, FakeFlashMemory{&hw}, 1000);
  using Store = tjc::storage::ParamStore<Flash, 8>;
  std::array<tjc::storage::ParamEntry, 3> params{{{1, 5}, {2, 7}, {9, 0xDEAD'BEEFu}}};
  {
    Store store(flash, {10, 11});
    ASSERT_EQ(store.load(params).status, tjc::storage::LoadStatus::no_record);
    const tjc::storage::StoreResult a = store.save(params);
    ASSERT_TRUE(a.ok()) << tjc::storage::to_string(a.status) << " " << tjc::hal::to_string(a.flash);
    EXPECT_EQ(a.bank, tjc::storage::Bank::a);
    params[1].value = 8;
    const tjc::storage::StoreResult b = store.save(params);
    ASSERT_TRUE(b.ok());
    EXPECT_EQ(b.bank, tjc::storage::Bank::b);
    EXPECT_EQ(b.sequence, a.sequence + 1);
  }
  // Bank B's record is in sector 11 at 0x080E'0000 (the record starts with its header).
  EXPECT_NE(hw.word(0x080E'0000), 0xFFFF'FFFFu);
  Store reboot(flash, {10, 11});
  std::array<tjc::storage::ParamEntry, 3> loaded{{{1, 0}, {2, 0}, {9, 0}}};
  const tjc::storage::LoadReport r = reboot.load(loaded);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.bank, tjc::storage::Bank::b);
  EXPECT_EQ(loaded[0].value, 5u);
  EXPECT_EQ(loaded[1].value, 8u);
  EXPECT_EQ(loaded[2].value, 0xDEAD'BEEFu);
}

// IWDG: a new timeout while running, written only once PVU/RVU are clear, then reloaded.
struct IwdgHw {
  FakeBus bus;
  f4::IwdgBlock<FakeReg> w{};
  int update_polls = 0;  // polls of SR until a PR/RLR update is through
  bool unlocked = false;
  IwdgHw() {
    bus.add_block(w, "IWDG");
    bus.on_write(w.KR, [this](uint32_t v) { unlocked = v == f4::iwdg::kKeyUnlock; });
    bus.on_write(w.PR, [this](uint32_t) {
      if (!unlocked) w.PR.value = bus.old_value;  // write protected
      w.SR.value |= f4::iwdg::kSrPvu;
      update_polls = 4;
    });
    bus.on_write(w.RLR, [this](uint32_t) {
      if (!unlocked) w.RLR.value = bus.old_value;
      w.SR.value |= f4::iwdg::kSrRvu;
      update_polls = 4;
    });
    bus.on_read(w.SR, [this] {
      if (update_polls > 0 && --update_polls == 0) w.SR.value = 0;
    });
  }
};

TEST(Stm32Watchdog, SetTimeoutWhileRunning) {
  IwdgHw hw;
  f4::Watchdog<f4::IwdgBlock<FakeReg>> wd(hw.w);
  ASSERT_TRUE(wd.start(0, 799));
  EXPECT_EQ(hw.w.PR.value, 0u);
  EXPECT_EQ(hw.w.RLR.value, 799u);
  hw.bus.clear();
  hw.w.SR.value = f4::iwdg::kSrRvu;  // the start's RLR update still in flight
  hw.update_polls = 3;
  ASSERT_TRUE(wd.set_timeout(5, 4095));
  EXPECT_EQ(hw.w.PR.value, 5u);
  EXPECT_EQ(hw.w.RLR.value, 4095u);
  const std::vector<uint32_t> kr = hw.bus.writes_to("IWDG", 0x00);
  ASSERT_EQ(kr.size(), 3u);
  EXPECT_EQ(kr[0], 0xAAAAu);  // fed first: the update has a whole old period
  EXPECT_EQ(kr[1], 0x5555u);
  EXPECT_EQ(kr[2], 0xAAAAu);  // the new reload value in force from here
  // PR is written only after SR read PVU = RVU = 0, and the reload only after the update.
  const long pr = hw.bus.first_write("IWDG", 0x04);
  const long rlr = hw.bus.first_write("IWDG", 0x08);
  ASSERT_GE(pr, 1);
  const auto& before_pr = hw.bus.log[static_cast<std::size_t>(pr - 1)];
  EXPECT_FALSE(before_pr.write);
  EXPECT_EQ(before_pr.offset, 0x0Cu);
  EXPECT_EQ(before_pr.value, 0u);
  EXPECT_LT(pr, rlr);
  const long last_reload = static_cast<long>(hw.bus.log.size()) - 1;
  const auto& before_reload = hw.bus.log[static_cast<std::size_t>(last_reload - 1)];
  EXPECT_EQ(hw.bus.log.back().value, 0xAAAAu);
  EXPECT_EQ(before_reload.offset, 0x0Cu);  // SR read clear just before the reload
  EXPECT_EQ(before_reload.value, 0u);
  // Back to 100 ms.
  ASSERT_TRUE(wd.set_timeout(0, 799));
  EXPECT_EQ(hw.w.PR.value, 0u);
  EXPECT_EQ(hw.w.RLR.value, 799u);
  // An update that never completes is reported.
  hw.bus.on_read(hw.w.SR, [] {});
  hw.w.SR.value = f4::iwdg::kSrPvu;
  EXPECT_FALSE(wd.set_timeout(5, 4095));
  EXPECT_EQ(hw.w.PR.value, 0u);  // not written while an update is in flight
}

TEST(Stm32Watchdog, NominalTimeouts) {
  using Wd = f4::Watchdog<f4::IwdgBlock<FakeReg>>;
  EXPECT_EQ(Wd::nominal_timeout_ms(0, 799), 100u);
  EXPECT_EQ(Wd::nominal_timeout_ms(5, 4095), 16384u);  // 128 x 4096 / 32 kHz
  EXPECT_EQ(Wd::nominal_timeout_ms(6, 4095), 32768u);  // the longest there is
}

// The option bytes as shipped (OPTCR 0x0FFFAAED: BOR off, read protection level 0, no write
// protection, OPTLOCK): BOR level 3 in the RM0090 3.6.6 order, the rest written back as read, once.
struct OptionHw {
  FakeBus bus;
  f4::FlashBlock<FakeReg> fl{};
  bool unlockable = true;
  uint32_t last_key = 0;
  int busy_polls = 0;
  uint32_t programmed = 0x0FFF'AAEDu;  // the option bytes in flash
  OptionHw() {
    bus.add_block(fl, "FLASH");
    fl.OPTCR.value = programmed;
    bus.on_write(fl.OPTKEYR, [this](uint32_t v) {
      if (unlockable && last_key == f4::flash::kOptKey1 && v == f4::flash::kOptKey2) {
        fl.OPTCR.value &= ~f4::flash::kOptcrOptlock;
      }
      last_key = v;
    });
    bus.on_write(fl.OPTCR, [this](uint32_t v) {
      if ((bus.old_value & f4::flash::kOptcrOptlock) != 0) {
        fl.OPTCR.value = bus.old_value;  // locked: writes are ignored
        return;
      }
      if ((v & f4::flash::kOptcrOptstrt) != 0) {
        programmed = v & ~(f4::flash::kOptcrOptstrt | f4::flash::kOptcrOptlock);
        fl.SR.value |= f4::flash::kSrBsy;
        busy_polls = 4;
        fl.OPTCR.value = v & ~f4::flash::kOptcrOptstrt;
      }
    });
    bus.on_write(fl.SR, [this](uint32_t v) { fl.SR.value = bus.old_value & ~v; });
    bus.on_read(fl.SR, [this] {
      if (busy_polls > 0 && --busy_polls == 0) fl.SR.value &= ~f4::flash::kSrBsy;
    });
  }
};

TEST(Stm32OptionBytes, BrownOutLevelThreeProgrammedOnceInTheManualsOrder) {
  OptionHw h;
  ASSERT_EQ(f4::program_bor_level3(h.fl, 1000), f4::OptionStatus::programmed);
  EXPECT_EQ(h.programmed, 0x0FFF'AAE0u & ~f4::flash::kOptcrOptlock);  // BOR_LEV 00, rest kept
  EXPECT_EQ(h.fl.OPTCR.value & f4::flash::kOptcrBorLevMask, f4::flash::kOptcrBorLevel3);
  EXPECT_TRUE(h.fl.OPTCR.value & f4::flash::kOptcrOptlock) << "locked again";
  EXPECT_EQ(h.fl.OPTCR.value & 0xFFFF'FF00u, 0x0FFF'AA00u) << "RDP and nWRP as they were";
  const long key1 = h.bus.first_write("FLASH", 0x08, ~0u, f4::flash::kOptKey1);
  const long key2 = h.bus.first_write("FLASH", 0x08, ~0u, f4::flash::kOptKey2);
  const long bor = h.bus.first_write("FLASH", 0x14, f4::flash::kOptcrBorLevMask, 0);
  const long strt =
      h.bus.first_write("FLASH", 0x14, f4::flash::kOptcrOptstrt, f4::flash::kOptcrOptstrt);
  const long lock =
      h.bus.first_write("FLASH", 0x14, f4::flash::kOptcrOptlock | f4::flash::kOptcrBorLevMask,
                        f4::flash::kOptcrOptlock);
  ASSERT_GE(key1, 0);
  EXPECT_LT(key1, key2);
  EXPECT_LT(key2, bor);
  EXPECT_LE(bor, strt);
  EXPECT_LT(strt, lock);
  EXPECT_EQ(h.busy_polls, 0) << "waited for BSY";
  // Every later boot: already set, nothing written.
  h.bus.clear();
  EXPECT_EQ(f4::program_bor_level3(h.fl, 1000), f4::OptionStatus::already_set);
  EXPECT_TRUE(h.bus.writes().empty());
}

TEST(Stm32OptionBytes, LockedOrStuckOptionBytesAreReported) {
  OptionHw locked;
  locked.unlockable = false;
  EXPECT_EQ(f4::program_bor_level3(locked.fl, 1000), f4::OptionStatus::locked);
  EXPECT_EQ(
      locked.bus.first_write("FLASH", 0x14, f4::flash::kOptcrOptstrt, f4::flash::kOptcrOptstrt),
      -1);
  OptionHw stuck;
  stuck.fl.SR.value = f4::flash::kSrBsy;
  stuck.bus.on_read(stuck.fl.SR, [] {});  // BSY never clears
  EXPECT_EQ(f4::program_bor_level3(stuck.fl, 100), f4::OptionStatus::busy_timeout);
  EXPECT_EQ(stuck.bus.first_write("FLASH", 0x08), -1) << "not unlocked while busy";
  // QEMU's controller reads 0: BOR_LEV 00 reads as level 3, nothing is written.
  FakeBus bus;
  f4::FlashBlock<FakeReg> zero{};
  EXPECT_EQ(f4::program_bor_level3(zero, 100), f4::OptionStatus::already_set);
  EXPECT_TRUE(bus.writes().empty());
}

}  // namespace
