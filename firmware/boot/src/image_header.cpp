#include "boot/image_header.hpp"

#include "storage/crc32.hpp"

namespace tjc::boot {

const char* to_string(ImageCheck c) {
  switch (c) {
    case ImageCheck::ok:
      return "ok";
    case ImageCheck::truncated:
      return "truncated";
    case ImageCheck::bad_magic:
      return "bad_magic (not a tjc update image)";
    case ImageCheck::bad_format:
      return "bad_format (another image format version)";
    case ImageCheck::bad_header_crc:
      return "bad_header_crc";
    case ImageCheck::bad_trial_words:
      return "bad_trial_words (confirm/trial words not erased)";
    case ImageCheck::too_large:
      return "too_large (does not fit the application slot)";
    case ImageCheck::oversized:
      return "oversized (bytes past the image the header describes)";
    case ImageCheck::bad_load_address:
      return "bad_load_address";
    case ImageCheck::wrong_board:
      return "wrong_board";
    case ImageCheck::bad_crc:
      return "bad_crc (image CRC-32 mismatch)";
  }
  return "unknown";
}

uint32_t load_le32(std::span<const uint8_t> b, uint32_t o) {
  return uint32_t{b[o]} | (uint32_t{b[o + 1]} << 8) | (uint32_t{b[o + 2]} << 16) |
         (uint32_t{b[o + 3]} << 24);
}

void store_le32(std::span<uint8_t> b, uint32_t o, uint32_t v) {
  for (uint32_t i = 0; i < 4; ++i) b[o + i] = static_cast<uint8_t>(v >> (8 * i));
}

ImageHeader parse_header(std::span<const uint8_t> h) {
  ImageHeader r;
  r.magic = load_le32(h, field::magic);
  const uint32_t format = load_le32(h, field::format);
  r.format_version = static_cast<uint16_t>(format & 0xFFFFu);
  r.header_size = static_cast<uint16_t>(format >> 16);
  r.image_size = load_le32(h, field::image_size);
  r.image_crc = load_le32(h, field::image_crc);
  r.firmware_version = load_le32(h, field::firmware_version);
  r.spec_hash = load_le32(h, field::spec_hash);
  r.board_id = load_le32(h, field::board_id);
  r.load_address = load_le32(h, field::load_address);
  r.header_crc = load_le32(h, field::header_crc);
  return r;
}

ImageCheck check_header(std::span<const uint8_t> header, const ImageTarget& target,
                        bool trial_words_erased) {
  if (header.size() < field::checked_end) return ImageCheck::truncated;
  const ImageHeader h = parse_header(header);
  if (h.magic != kImageMagic) return ImageCheck::bad_magic;
  if (h.format_version != kImageFormatVersion || h.header_size != kHeaderBytes) {
    return ImageCheck::bad_format;
  }
  if (storage::crc32(header.first(field::header_crc)) != h.header_crc) {
    return ImageCheck::bad_header_crc;
  }
  for (uint32_t w = 0; trial_words_erased && w <= field::kTrialWords; ++w) {
    if (load_le32(header, field::confirm + 4 * w) != 0xFFFF'FFFFu) {
      return ImageCheck::bad_trial_words;
    }
  }
  if (h.image_size == 0 || h.image_size > target.max_image_bytes) return ImageCheck::too_large;
  if (target.load_address != 0 && h.load_address != target.load_address)
    return ImageCheck::bad_load_address;
  if (target.board_id != 0 && h.board_id != target.board_id) return ImageCheck::wrong_board;
  return ImageCheck::ok;
}

ImageCheck check_image(std::span<const uint8_t> file, const ImageTarget& target) {
  if (file.size() < kHeaderBytes) {
    // A header's worth of bytes that is not one is "not an image", not "truncated".
    if (file.size() >= 4 && load_le32(file, field::magic) != kImageMagic) {
      return ImageCheck::bad_magic;
    }
    return ImageCheck::truncated;
  }
  const ImageCheck c = check_header(file.first(kHeaderBytes), target);
  if (c != ImageCheck::ok) return c;
  const ImageHeader h = parse_header(file);
  const uint64_t expected = uint64_t{kHeaderBytes} + h.image_size;
  if (file.size() < expected) return ImageCheck::truncated;
  if (file.size() > expected) return ImageCheck::oversized;
  if (storage::crc32(file.subspan(kHeaderBytes)) != h.image_crc) return ImageCheck::bad_crc;
  return ImageCheck::ok;
}

void write_header(std::span<uint8_t> out, std::span<const uint8_t> image_bytes,
                  uint32_t firmware_version, uint32_t spec_hash, uint32_t board_id,
                  uint32_t load_address) {
  for (uint32_t i = 0; i < kHeaderBytes; ++i) out[i] = 0xFF;
  for (uint32_t i = 32; i < field::header_crc; ++i) out[i] = 0;  // reserved
  store_le32(out, field::magic, kImageMagic);
  store_le32(out, field::format, kImageFormatVersion | (kHeaderBytes << 16));
  store_le32(out, field::image_size, static_cast<uint32_t>(image_bytes.size()));
  store_le32(out, field::image_crc, storage::crc32(image_bytes));
  store_le32(out, field::firmware_version, firmware_version);
  store_le32(out, field::spec_hash, spec_hash);
  store_le32(out, field::board_id, board_id);
  store_le32(out, field::load_address, load_address);
  store_le32(out, field::header_crc, storage::crc32(out.first(field::header_crc)));
}

}  // namespace tjc::boot
