// The update image: a 512-byte header, then the application (its vector table first). The build
// writes it (make_image.py), jointctl reads it (update --inspect), the bootloader checks it in
// flash before it commits an image and before every jump (docs/FIRMWARE.md, "Image header").
// Little-endian words; CRC-32 as storage/crc32.hpp. Plain functions over bytes, no heap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace tjc::boot {

inline constexpr uint32_t kImageMagic = 0x4B4D'4A54u;  // "TJMK"
inline constexpr uint16_t kImageFormatVersion = 1;
inline constexpr uint32_t kHeaderBytes = 512;  // the vectors follow, 512-aligned (VTOR.TBLOFF)

// Board ids: a bootloader runs only images for its own board.
inline constexpr uint32_t kBoardStm32f405Joint = 0x0F40'5001u;
inline constexpr uint32_t kBoardSilJoint = 0x5111'0001u;

// Byte offsets of the header's words.
namespace field {
inline constexpr uint32_t magic = 0;
inline constexpr uint32_t format = 4;  // format version (low half), header size (high half)
inline constexpr uint32_t image_size = 8;
inline constexpr uint32_t image_crc = 12;
inline constexpr uint32_t firmware_version = 16;
inline constexpr uint32_t spec_hash = 20;
inline constexpr uint32_t board_id = 24;
inline constexpr uint32_t load_address = 28;
inline constexpr uint32_t header_crc = 60;  // over bytes 0..59
inline constexpr uint32_t confirm = 64;     // programmed by the application once it runs
inline constexpr uint32_t trial = 68;       // three words, one programmed per trial boot
inline constexpr uint32_t kTrialWords = 3;
inline constexpr uint32_t checked_end = 80;  // bytes 0..79 are what the checks read
}  // namespace field

struct ImageHeader {
  uint32_t magic = 0;
  uint16_t format_version = 0;
  uint16_t header_size = 0;
  uint32_t image_size = 0;
  uint32_t image_crc = 0;
  uint32_t firmware_version = 0;
  uint32_t spec_hash = 0;
  uint32_t board_id = 0;
  uint32_t load_address = 0;
  uint32_t header_crc = 0;
  friend constexpr bool operator==(const ImageHeader&, const ImageHeader&) = default;
};

// Why an image is refused (or ok). The order is the order of the checks.
enum class ImageCheck : uint8_t {
  ok,
  truncated,         // shorter than the header, or than the header says
  bad_magic,         // not an update image
  bad_format,        // another format version or header size
  bad_header_crc,    // the header's CRC-32 does not match
  bad_trial_words,   // confirm or trial words not erased (0xFF) in the file
  too_large,         // the image does not fit the slot
  oversized,         // longer than the header says (trailing bytes)
  bad_load_address,  // linked for another address than the slot's
  wrong_board,       // for another board
  bad_crc,           // the image's CRC-32 does not match the header
};

const char* to_string(ImageCheck c);

// What the image must fit.
struct ImageTarget {
  uint32_t board_id = 0;
  uint32_t load_address = 0;
  uint32_t max_image_bytes = 0;
};

uint32_t load_le32(std::span<const uint8_t> bytes, uint32_t offset);
void store_le32(std::span<uint8_t> bytes, uint32_t offset, uint32_t value);

// The header's fields from its first field::checked_end bytes (at least that many).
ImageHeader parse_header(std::span<const uint8_t> header);

// The header's own checks (magic, format, header CRC, erased trial words, size against the slot,
// load address, board); `header` holds at least field::checked_end bytes. A board id of 0 in the
// target skips the board check (jointctl --inspect before it has asked a joint), a load address
// of 0 the address check (a host does not know the joint's slot). In flash the
// trial words of an image that has been started are programmed: `trial_words_erased` false skips
// that check (the boot decision's).
ImageCheck check_header(std::span<const uint8_t> header, const ImageTarget& target,
                        bool trial_words_erased = true);

// A whole image file: the header's checks, its length exactly kHeaderBytes + image_size, and the
// image's CRC.
ImageCheck check_image(std::span<const uint8_t> file, const ImageTarget& target);

// Writes a header for `image_bytes` into out[0..kHeaderBytes): the given fields, image_size and
// image_crc from the image, magic, format, header CRC; the confirm and trial words and the rest
// erased (0xFF).
void write_header(std::span<uint8_t> out, std::span<const uint8_t> image_bytes,
                  uint32_t firmware_version, uint32_t spec_hash, uint32_t board_id,
                  uint32_t load_address);

}  // namespace tjc::boot
