// The simulated flash keeps the STM32F4's rules and loses power the way the header says.
#include <gtest/gtest.h>

#include <array>

#include "sim_hal/sim_flash.hpp"

namespace tjc::sim {
namespace {

using hal::FlashStatus;

uint32_t read_word(const SimFlash& f, uint32_t sector, uint32_t offset) {
  std::array<uint8_t, 4> b{};
  EXPECT_EQ(f.read(sector, offset, b), FlashStatus::ok);
  return uint32_t{b[0]} | (uint32_t{b[1]} << 8) | (uint32_t{b[2]} << 16) | (uint32_t{b[3]} << 24);
}

TEST(SimFlash, StartsErasedAndProgramsClearBitsOnly) {
  SimFlash f({64, 128});
  EXPECT_EQ(f.sector_count(), 2u);
  EXPECT_EQ(f.sector_size(1), 128u);
  EXPECT_EQ(f.sector_size(2), 0u);
  EXPECT_EQ(read_word(f, 1, 124), 0xFFFF'FFFFu);
  EXPECT_EQ(f.program_word(1, 8, 0x1234'5678u), FlashStatus::ok);
  EXPECT_EQ(read_word(f, 1, 8), 0x1234'5678u);
  std::array<uint8_t, 4> b{};
  ASSERT_EQ(f.read(1, 8, b), FlashStatus::ok);
  EXPECT_EQ(b[0], 0x78);  // little-endian
  // Clearing more bits is allowed (F4, no ECC); setting any is not.
  EXPECT_EQ(f.program_word(1, 8, 0x1034'5670u), FlashStatus::ok);
  EXPECT_EQ(read_word(f, 1, 8), 0x1034'5670u);
  EXPECT_EQ(f.program_word(1, 8, 0x1034'5671u), FlashStatus::not_erased);
  EXPECT_EQ(read_word(f, 1, 8), 0x1034'5670u);  // unchanged
  EXPECT_EQ(f.erase_sector(1), FlashStatus::ok);
  EXPECT_EQ(read_word(f, 1, 8), 0xFFFF'FFFFu);
  EXPECT_EQ(f.erase_count(1), 1u);
  EXPECT_EQ(f.erase_count(0), 0u);
}

TEST(SimFlash, RejectsMisalignedAndOutOfRange) {
  SimFlash f({64});
  EXPECT_EQ(f.program_word(0, 2, 0), FlashStatus::misaligned);
  EXPECT_EQ(f.program_word(0, 64, 0), FlashStatus::out_of_range);
  EXPECT_EQ(f.program_word(0, 62, 0), FlashStatus::out_of_range);
  EXPECT_EQ(f.program_word(1, 0, 0), FlashStatus::out_of_range);
  EXPECT_EQ(f.erase_sector(1), FlashStatus::out_of_range);
  std::array<uint8_t, 8> b{};
  EXPECT_EQ(f.read(0, 60, b), FlashStatus::out_of_range);
  EXPECT_EQ(f.read(0, 56, b), FlashStatus::ok);
  EXPECT_EQ(f.operations(), 0u);  // refused calls are not operations
}

TEST(SimFlash, PowerCutBeforeCompletedAndAfter) {
  SimFlash f({64});
  ASSERT_EQ(f.program_word(0, 0, 0xAAAA'AAAAu), FlashStatus::ok);  // operation 0
  f.cut_power_at(1, PowerCutEffect::before);
  EXPECT_EQ(f.program_word(0, 4, 0), FlashStatus::power_lost);
  EXPECT_FALSE(f.powered());
  std::array<uint8_t, 4> b{};
  EXPECT_EQ(f.read(0, 0, b), FlashStatus::power_lost);
  EXPECT_EQ(f.erase_sector(0), FlashStatus::power_lost);  // dead: no effect, not counted
  f.power_on();
  EXPECT_EQ(read_word(f, 0, 4), 0xFFFF'FFFFu);
  EXPECT_EQ(read_word(f, 0, 0), 0xAAAA'AAAAu);
  EXPECT_EQ(f.operations(), 2u);

  f.cut_power_at(2, PowerCutEffect::completed);
  EXPECT_EQ(f.program_word(0, 4, 0x0F0F'0F0Fu), FlashStatus::power_lost);
  f.power_on();
  EXPECT_EQ(read_word(f, 0, 4), 0x0F0F'0F0Fu);

  f.cut_power_at(3, PowerCutEffect::completed);
  EXPECT_EQ(f.erase_sector(0), FlashStatus::power_lost);
  f.power_on();
  EXPECT_EQ(read_word(f, 0, 0), 0xFFFF'FFFFu);
}

TEST(SimFlash, PartialProgramClearsSomeButNotAllBits) {
  for (uint32_t seed = 1; seed < 50; ++seed) {
    SimFlash f({16});
    ASSERT_EQ(f.program_word(0, 0, 0xFFFF'00FFu), FlashStatus::ok);
    f.cut_power_at(1, PowerCutEffect::partial, seed);
    const uint32_t target = 0x0F0F'0000u;
    EXPECT_EQ(f.program_word(0, 0, target), FlashStatus::power_lost);
    f.power_on();
    const uint32_t w = read_word(f, 0, 0);
    EXPECT_NE(w, target) << seed;
    EXPECT_EQ(w & ~0xFFFF'00FFu, 0u) << "a bit went 0 -> 1";
    EXPECT_EQ(w & target, target) << "a bit the program keeps at 1 was cleared";
  }
}

TEST(SimFlash, PartialEraseOnlySetsBitsAndCoversLightToHeavy) {
  std::array<int, 3> seen{};  // fully erased bytes, per density
  for (uint32_t seed = 0; seed < 3; ++seed) {
    SimFlash f({1024});
    for (uint32_t o = 0; o < 1024; o += 4)
      ASSERT_EQ(f.program_word(0, o, 0x0000'0000u), FlashStatus::ok);
    f.cut_power_at(f.operations(), PowerCutEffect::partial, seed);
    EXPECT_EQ(f.erase_sector(0), FlashStatus::power_lost);
    f.power_on();
    for (const uint8_t b : f.raw(0)) seen[seed] += b == 0xFF ? 1 : 0;
  }
  EXPECT_LT(seen[0], 50);  // 1/16 of bits: almost no byte fully erased
  EXPECT_GT(seen[1], 0);   // 1/2: some (1/256 of bytes)
  EXPECT_LT(seen[1], 30);
  EXPECT_GT(seen[2], 300);   // 15/16: many ((15/16)^8 = 60 %)
  EXPECT_LT(seen[2], 1000);  // but not all
}

}  // namespace
}  // namespace tjc::sim
