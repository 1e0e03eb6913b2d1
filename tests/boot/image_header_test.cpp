// The image header and the file checks: what the build writes is accepted; a truncated, an
// oversized, a wrong-board, a wrong-CRC and a random file are each refused with their reason,
// and every single flipped byte of a header is caught.
#include <gtest/gtest.h>

#include <random>

#include "boot_test_support.hpp"
#include "storage/crc32.hpp"
#include "updater.hpp"

namespace tjc::boot {
namespace {

using test::make_image;

const ImageTarget kF405 = kStm32f405Slot.target();

TEST(ImageHeader, WrittenHeaderReadsBackAndChecks) {
  const std::vector<uint8_t> file = make_image(1000, test::kVersion2, 1);
  const ImageHeader h = parse_header(file);
  EXPECT_EQ(h.magic, kImageMagic);
  EXPECT_EQ(h.format_version, kImageFormatVersion);
  EXPECT_EQ(h.header_size, kHeaderBytes);
  EXPECT_EQ(h.image_size, 1000u);
  EXPECT_EQ(h.image_crc, storage::crc32(std::span<const uint8_t>(file).subspan(kHeaderBytes)));
  EXPECT_EQ(h.firmware_version, test::kVersion2);
  EXPECT_EQ(h.spec_hash, protocol::kSpecHash);
  EXPECT_EQ(h.board_id, kBoardStm32f405Joint);
  EXPECT_EQ(h.load_address, 0x0800'4200u);
  EXPECT_EQ(check_image(file, kF405), ImageCheck::ok);
  // The confirm and trial words are erased in the file.
  for (uint32_t o = field::confirm; o < field::checked_end; ++o) EXPECT_EQ(file[o], 0xFF);
}

TEST(ImageHeader, EachBadFileIsRefusedWithItsReason) {
  const std::vector<uint8_t> good = make_image(4000, test::kVersion2, 2);
  std::vector<uint8_t> truncated(good.begin(), good.end() - 1);
  EXPECT_EQ(check_image(truncated, kF405), ImageCheck::truncated);
  std::vector<uint8_t> short_header(good.begin(), good.begin() + 100);
  EXPECT_EQ(check_image(short_header, kF405), ImageCheck::truncated);
  std::vector<uint8_t> oversized = good;
  oversized.push_back(0);
  EXPECT_EQ(check_image(oversized, kF405), ImageCheck::oversized);
  const std::vector<uint8_t> other = make_image(4000, test::kVersion2, 2, kBoardSilJoint);
  EXPECT_EQ(check_image(other, kF405), ImageCheck::wrong_board);
  std::vector<uint8_t> flipped = good;
  flipped[kHeaderBytes + 1234] ^= 0x01;
  EXPECT_EQ(check_image(flipped, kF405), ImageCheck::bad_crc);
  const std::vector<uint8_t> big = make_image(kStm32f405Slot.max_image_bytes + 4, 1, 3);
  EXPECT_EQ(check_image(big, kF405), ImageCheck::too_large);
  const std::vector<uint8_t> elsewhere =
      make_image(4000, test::kVersion2, 2, kBoardStm32f405Joint, 0x0800'0000u);
  EXPECT_EQ(check_image(elsewhere, kF405), ImageCheck::bad_load_address);
  std::vector<uint8_t> random(20000);
  std::mt19937 rng(5);
  for (uint8_t& b : random) b = static_cast<uint8_t>(rng());
  EXPECT_EQ(check_image(random, kF405), ImageCheck::bad_magic);
  std::vector<uint8_t> tried = good;
  tried[field::trial] = 0;
  EXPECT_EQ(check_image(tried, kF405), ImageCheck::bad_trial_words);
}

TEST(ImageHeader, EveryFlippedHeaderByteIsRefused) {
  const std::vector<uint8_t> good = make_image(512, test::kVersion1, 4);
  for (uint32_t i = 0; i < field::checked_end; ++i) {
    std::vector<uint8_t> bad = good;
    bad[i] ^= 0x10;
    EXPECT_NE(check_image(bad, kF405), ImageCheck::ok) << "byte " << i;
  }
}

TEST(ImageHeader, HostCheckNamesTheReason) {
  const std::vector<uint8_t> good = make_image(4000, test::kVersion2, 2);
  ImageHeader h;
  EXPECT_EQ(update::check_file(good, &h), "");
  EXPECT_EQ(h.firmware_version, test::kVersion2);
  std::vector<uint8_t> truncated(good.begin(), good.end() - 10);
  EXPECT_EQ(update::check_file(truncated, nullptr), "truncated (4502 bytes, the header says 4512)");
  std::vector<uint8_t> flipped = good;
  flipped.back() ^= 0x80;
  EXPECT_EQ(update::check_file(flipped, nullptr), "bad_crc (image CRC-32 mismatch)");
  std::vector<uint8_t> longer = good;
  longer.resize(good.size() + 3, 0);
  EXPECT_EQ(update::check_file(longer, nullptr),
            "oversized (bytes past the image the header describes) (4515 bytes, the header says "
            "4512)");
  EXPECT_EQ(update::check_file(std::vector<uint8_t>(600, 0x55), nullptr),
            "bad_magic (not a tjc update image)");
  // The board is the joint's to check: the host's file check takes any board.
  EXPECT_EQ(update::check_file(make_image(100, 1, 1, kBoardSilJoint), nullptr), "");
}

}  // namespace
}  // namespace tjc::boot
