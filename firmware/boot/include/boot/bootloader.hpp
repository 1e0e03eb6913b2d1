// The bootloader's core, generic over hal::SectorFlash (the F405 driver on the board, FileFlash
// in joint_sil, SimFlash with power cuts in the tests): the application slot, the boot decision
// at reset and the update session behind update_command / update_data (docs/FIRMWARE.md,
// "Firmware update over CAN"). No heap, no exceptions; every call blocks for the flash.
//
// The commit protocol: erase the slot (the header's sector first), program the stream in order
// except its first word (the magic), read it all back for the CRCs and the header checks, then
// program the magic. The boot decision jumps only to a slot whose magic, header and image CRC
// check out, so a power cut at any step leaves the bootloader in control or a complete image.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "boot/image_header.hpp"
#include "hal/flash.hpp"
#include "protocol/protocol.hpp"
#include "storage/crc32.hpp"

namespace tjc::boot {

// Where the application lives: consecutive sectors from first_sector, the header at the start.
struct SlotLayout {
  uint32_t first_sector = 1;
  uint32_t sector_count = 4;
  uint32_t load_address = 0x0800'4200u;  // the vectors, right after the header
  uint32_t max_image_bytes = 96u * 1024u;
  uint32_t board_id = kBoardStm32f405Joint;
  constexpr ImageTarget target() const { return {board_id, load_address, max_image_bytes}; }
};

// The STM32F405 joint: sectors 1-4 (0x08004000, 112 KiB); sector 0 is the bootloader's, 10 and 11
// the parameter banks.
inline constexpr SlotLayout kStm32f405Slot{};

// Maps a byte offset in the slot to a sector and an offset in it; false past the slot's end.
template <hal::SectorFlash Flash>
bool slot_locate(const Flash& flash, const SlotLayout& slot, uint32_t offset, uint32_t& sector,
                 uint32_t& in_sector) {
  for (uint32_t i = 0; i < slot.sector_count; ++i) {
    const uint32_t s = slot.first_sector + i;
    const uint32_t size = flash.sector_size(s);
    if (offset < size) {
      sector = s;
      in_sector = offset;
      return true;
    }
    offset -= size;
  }
  return false;
}

// Bytes the slot can take: header + max image, or less if the sectors are smaller.
template <hal::SectorFlash Flash>
uint32_t slot_capacity(const Flash& flash, const SlotLayout& slot) {
  uint64_t bytes = 0;
  for (uint32_t i = 0; i < slot.sector_count; ++i)
    bytes += flash.sector_size(slot.first_sector + i);
  const uint64_t most = uint64_t{kHeaderBytes} + slot.max_image_bytes;
  return static_cast<uint32_t>(bytes < most ? bytes : most);
}

// Reads slot bytes [offset, offset + out.size()) across sector boundaries.
template <hal::SectorFlash Flash>
hal::FlashStatus slot_read(const Flash& flash, const SlotLayout& slot, uint32_t offset,
                           std::span<uint8_t> out) {
  while (!out.empty()) {
    uint32_t sector = 0;
    uint32_t at = 0;
    if (!slot_locate(flash, slot, offset, sector, at)) return hal::FlashStatus::out_of_range;
    const uint32_t room = flash.sector_size(sector) - at;
    const uint32_t n = out.size() < room ? static_cast<uint32_t>(out.size()) : room;
    const hal::FlashStatus s = flash.read(sector, at, out.first(n));
    if (s != hal::FlashStatus::ok) return s;
    out = out.subspan(n);
    offset += n;
  }
  return hal::FlashStatus::ok;
}

template <hal::SectorFlash Flash>
hal::FlashStatus slot_program(Flash& flash, const SlotLayout& slot, uint32_t offset,
                              uint32_t word) {
  uint32_t sector = 0;
  uint32_t at = 0;
  if (!slot_locate(flash, slot, offset, sector, at)) return hal::FlashStatus::out_of_range;
  return flash.program_word(sector, at, word);
}

// CRC-32 of slot bytes [offset, offset + length), read in 64-byte pieces (no buffer for it all).
template <hal::SectorFlash Flash>
hal::FlashStatus slot_crc(const Flash& flash, const SlotLayout& slot, uint32_t offset,
                          uint32_t length, uint32_t& crc) {
  std::array<uint8_t, 64> chunk{};
  uint32_t state = storage::kCrc32Init;
  while (length > 0) {
    const uint32_t n = length < chunk.size() ? length : static_cast<uint32_t>(chunk.size());
    const hal::FlashStatus s = slot_read(flash, slot, offset, std::span(chunk).first(n));
    if (s != hal::FlashStatus::ok) return s;
    state = storage::crc32_update(state, std::span<const uint8_t>(chunk).first(n));
    offset += n;
    length -= n;
  }
  crc = storage::crc32_final(state);
  return hal::FlashStatus::ok;
}

constexpr protocol::UpdateResult to_update_result(ImageCheck c) {
  switch (c) {
    case ImageCheck::ok:
      return protocol::UpdateResult::ok;
    case ImageCheck::bad_magic:
      return protocol::UpdateResult::no_image;
    case ImageCheck::too_large:
      return protocol::UpdateResult::too_large;
    case ImageCheck::wrong_board:
      return protocol::UpdateResult::wrong_board;
    case ImageCheck::bad_crc:
      return protocol::UpdateResult::bad_crc;
    default:
      break;
  }
  return protocol::UpdateResult::bad_header;
}

struct BootDecision {
  bool jump = false;
  protocol::UpdateResult reason = protocol::UpdateResult::no_image;  // why it stays (ok: jumps)
  ImageHeader header{};  // valid when the header checked out
  uint32_t trial = 0;    // 1..3: the trial boot this is; 0: a confirmed image
};

// At reset: the application if the slot holds a complete image for this board that is confirmed
// or has a trial left (the trial word is programmed here, before the jump), else the bootloader.
// `stay` (the application asked for the bootloader) keeps it in the bootloader whatever the slot.
template <hal::SectorFlash Flash>
BootDecision decide_boot(Flash& flash, const SlotLayout& slot, bool stay) {
  BootDecision d;
  std::array<uint8_t, field::checked_end> h{};
  if (slot_read(flash, slot, 0, h) != hal::FlashStatus::ok) {
    d.reason = protocol::UpdateResult::flash_error;
    return d;
  }
  const ImageCheck c = check_header(h, slot.target(), false);
  if (c != ImageCheck::ok) {
    d.reason = to_update_result(c);
    return d;
  }
  d.header = parse_header(h);
  uint32_t crc = 0;
  if (slot_crc(flash, slot, kHeaderBytes, d.header.image_size, crc) != hal::FlashStatus::ok) {
    d.reason = protocol::UpdateResult::flash_error;
    return d;
  }
  if (crc != d.header.image_crc) {
    d.reason = protocol::UpdateResult::bad_crc;
    return d;
  }
  if (stay) {
    d.reason = protocol::UpdateResult::requested;
    return d;
  }
  if (load_le32(h, field::confirm) != 0xFFFF'FFFFu) {  // confirmed (a partial program counts)
    d.jump = true;
    d.reason = protocol::UpdateResult::ok;
    return d;
  }
  for (uint32_t t = 0; t < field::kTrialWords; ++t) {
    const uint32_t at = field::trial + 4 * t;
    if (load_le32(h, at) != 0xFFFF'FFFFu) continue;  // used (or partly programmed: used)
    if (slot_program(flash, slot, at, 0) != hal::FlashStatus::ok) {
      d.reason = protocol::UpdateResult::flash_error;
      return d;
    }
    d.jump = true;
    d.reason = protocol::UpdateResult::ok;
    d.trial = t + 1;
    return d;
  }
  d.reason = protocol::UpdateResult::trial_failed;
  return d;
}

// The application, once it runs (its first heartbeat sent): ends the trial. True if the slot's
// image is (now) confirmed.
template <hal::SectorFlash Flash>
bool confirm_image(Flash& flash, const SlotLayout& slot) {
  std::array<uint8_t, field::checked_end> h{};
  if (slot_read(flash, slot, 0, h) != hal::FlashStatus::ok) return false;
  if (load_le32(h, field::magic) != kImageMagic) return false;
  if (load_le32(h, field::confirm) != 0xFFFF'FFFFu) return true;
  return slot_program(flash, slot, field::confirm, 0) == hal::FlashStatus::ok;
}

// What the caller does after a request.
enum class BootAction : uint8_t { none, reset, boot };

// The update session: update_command and update_data in, update_status out.
template <hal::SectorFlash Flash>
class UpdateSession {
 public:
  // `idle_reason`: why the bootloader runs (the boot decision's reason, or requested).
  UpdateSession(Flash& flash, const SlotLayout& slot, protocol::UpdateResult idle_reason)
      : flash_(flash), slot_(slot), result_(idle_reason) {}

  // The status now: the answer to op status and the bootloader's heartbeat (value: the board id).
  protocol::UpdateStatus status() const {
    protocol::UpdateStatus s;
    s.state = state_;
    s.result = result_;
    s.next_offset = next_;
    s.value = slot_.board_id;
    return s;
  }
  protocol::BootState state() const { return state_; }
  uint32_t stream_size() const { return size_; }

  BootAction on_command(const protocol::UpdateCommand& c, protocol::UpdateStatus& out) {
    using protocol::UpdateOp;
    using protocol::UpdateResult;
    BootAction action = BootAction::none;
    switch (c.op) {
      case UpdateOp::status:
        break;
      case UpdateOp::reset:
        action = BootAction::reset;
        result_ = UpdateResult::ok;
        break;
      case UpdateOp::enter_bootloader:
        result_ = UpdateResult::ok;  // here already
        break;
      case UpdateOp::erase:
        if (c.value < kHeaderBytes + 4 || c.value > slot_capacity(flash_, slot_)) {
          result_ = UpdateResult::too_large;
          break;
        }
        if (c.value == size_ && next_ == 0 &&
            (state_ == protocol::BootState::erasing || state_ == protocol::BootState::receiving)) {
          break;  // a repeated request (its answer was lost): the erase goes on, not again
        }
        forget(protocol::BootState::erasing, UpdateResult::ok);
        size_ = c.value;
        erased_ = 0;
        break;
      case UpdateOp::verify:
        if (state_ == protocol::BootState::verified && c.value == crc_) {
          result_ = UpdateResult::ok;  // a repeated request: committed already
          break;
        }
        if (state_ != protocol::BootState::receiving || next_ != size_) {
          result_ = UpdateResult::wrong_state;
          break;
        }
        verify(c.value);
        break;
      case UpdateOp::boot:
        if (state_ != protocol::BootState::verified) {
          result_ = UpdateResult::wrong_state;
          break;
        }
        state_ = protocol::BootState::booting;
        result_ = UpdateResult::ok;
        action = BootAction::boot;
        break;
      case UpdateOp::abort:
        forget(protocol::BootState::idle, touched_ ? UpdateResult::no_image : result_);
        break;
    }
    out = status();
    if (c.op == UpdateOp::verify && state_ == protocol::BootState::verified) out.value = crc_;
    return action;
  }

  // One frame of the stream: taken only at next_offset (else dropped, answered out_of_order).
  void on_data(const protocol::UpdateData& d, protocol::UpdateStatus& out) {
    using protocol::UpdateResult;
    if (state_ != protocol::BootState::receiving) {
      out = status();
      out.result = UpdateResult::wrong_state;
      return;
    }
    if (d.offset != next_) {
      out = status();
      out.result = UpdateResult::out_of_order;
      return;
    }
    const uint32_t carried =
        d.fd ? static_cast<uint32_t>(d.data.size()) : protocol::UpdateData::kDataClassicCount;
    const uint32_t left = size_ - next_;
    const uint32_t n = carried < left ? carried : left;
    for (uint32_t i = 0; i < n; ++i) {
      word_ |= uint32_t{d.data[i]} << (8 * fill_);
      ++next_;
      if (++fill_ == 4 && !program_pending()) return fail(out);
    }
    if (next_ == size_ && fill_ > 0) {
      while (fill_ < 4) word_ |= uint32_t{0xFF} << (8 * fill_++);
      if (!program_pending()) return fail(out);
    }
    result_ = UpdateResult::ok;
    out = status();
  }

  // Slow work between frames: the erase, one sector per call (the status goes out between them).
  // True when `out` is to be sent (the erase finished or failed).
  bool poll(protocol::UpdateStatus& out) {
    if (state_ != protocol::BootState::erasing) return false;
    const uint32_t sector = slot_.first_sector + erased_;
    const uint32_t start = covered_before(erased_);
    if (erased_ >= slot_.sector_count || start >= size_) {
      state_ = protocol::BootState::receiving;
      result_ = protocol::UpdateResult::ok;
      out = status();
      return true;
    }
    touched_ = true;
    if (flash_.erase_sector(sector) != hal::FlashStatus::ok) {
      fail(out);
      return true;
    }
    ++erased_;
    return false;
  }

 private:
  uint32_t covered_before(uint32_t sectors) const {
    uint32_t b = 0;
    for (uint32_t i = 0; i < sectors; ++i) b += flash_.sector_size(slot_.first_sector + i);
    return b;
  }

  void forget(protocol::BootState state, protocol::UpdateResult result) {
    state_ = state;
    result_ = result;
    next_ = 0;
    size_ = 0;
    word_ = 0;
    fill_ = 0;
    magic_ = 0xFFFF'FFFFu;
  }

  void fail(protocol::UpdateStatus& out) {
    forget(protocol::BootState::idle, protocol::UpdateResult::flash_error);
    out = status();
  }

  // The completed word ends at next_: programmed, except the magic (kept for the commit).
  bool program_pending() {
    const uint32_t at = next_ - fill_;
    const uint32_t w = word_;
    word_ = 0;
    fill_ = 0;
    if (at == field::magic) {
      magic_ = w;
      return true;
    }
    if (w == 0xFFFF'FFFFu) return true;  // erased already
    return slot_program(flash_, slot_, at, w) == hal::FlashStatus::ok;
  }

  // The stream in flash (its magic as received) against the host's CRC, the header's checks and
  // the image CRC; then the commit: the magic programmed and read back.
  void verify(uint32_t expected_crc) {
    using protocol::UpdateResult;
    std::array<uint8_t, field::checked_end> h{};
    uint32_t image_crc = 0;
    if (slot_read(flash_, slot_, 0, h) != hal::FlashStatus::ok ||
        slot_crc(flash_, slot_, kHeaderBytes, size_ - kHeaderBytes, image_crc) !=
            hal::FlashStatus::ok) {
      return forget(protocol::BootState::idle, UpdateResult::flash_error);
    }
    store_le32(h, field::magic, magic_);
    std::array<uint8_t, 64> rest{};
    uint32_t state = storage::crc32_update(storage::kCrc32Init, h);
    for (uint32_t at = field::checked_end; at < kHeaderBytes; at += rest.size()) {
      const uint32_t n = kHeaderBytes - at < rest.size() ? kHeaderBytes - at : rest.size();
      if (slot_read(flash_, slot_, at, std::span(rest).first(n)) != hal::FlashStatus::ok) {
        return forget(protocol::BootState::idle, UpdateResult::flash_error);
      }
      state = storage::crc32_update(state, std::span<const uint8_t>(rest).first(n));
    }
    // The image part continues the stream's CRC: recompute it over flash in the same pieces.
    if (!continue_crc(state, kHeaderBytes, size_ - kHeaderBytes)) {
      return forget(protocol::BootState::idle, UpdateResult::flash_error);
    }
    crc_ = storage::crc32_final(state);
    if (crc_ != expected_crc) return forget(protocol::BootState::idle, UpdateResult::crc_mismatch);
    const ImageCheck c = check_header(h, slot_.target());
    if (c != ImageCheck::ok) {
      return forget(protocol::BootState::idle,
                    c == ImageCheck::bad_magic ? UpdateResult::bad_header : to_update_result(c));
    }
    const ImageHeader header = parse_header(h);
    if (uint64_t{kHeaderBytes} + header.image_size != size_) {
      return forget(protocol::BootState::idle, UpdateResult::bad_header);
    }
    if (image_crc != header.image_crc) {
      return forget(protocol::BootState::idle, UpdateResult::bad_crc);
    }
    std::array<uint8_t, 4> back{};
    if (slot_program(flash_, slot_, field::magic, magic_) != hal::FlashStatus::ok ||
        slot_read(flash_, slot_, field::magic, back) != hal::FlashStatus::ok ||
        load_le32(back, 0) != kImageMagic) {
      return forget(protocol::BootState::idle, UpdateResult::flash_error);
    }
    const uint32_t size = size_;
    forget(protocol::BootState::verified, UpdateResult::ok);
    size_ = size;
    next_ = size;
  }

  bool continue_crc(uint32_t& state, uint32_t offset, uint32_t length) const {
    std::array<uint8_t, 64> chunk{};
    while (length > 0) {
      const uint32_t n = length < chunk.size() ? length : static_cast<uint32_t>(chunk.size());
      if (slot_read(flash_, slot_, offset, std::span(chunk).first(n)) != hal::FlashStatus::ok) {
        return false;
      }
      state = storage::crc32_update(state, std::span<const uint8_t>(chunk).first(n));
      offset += n;
      length -= n;
    }
    return true;
  }

  Flash& flash_;
  SlotLayout slot_;
  protocol::BootState state_ = protocol::BootState::idle;
  protocol::UpdateResult result_;
  uint32_t size_ = 0;              // the stream's size (erase's value)
  uint32_t next_ = 0;              // bytes taken in order
  uint32_t erased_ = 0;            // slot sectors erased so far
  uint32_t word_ = 0;              // the word being assembled
  uint32_t fill_ = 0;              // its bytes
  uint32_t magic_ = 0xFFFF'FFFFu;  // the stream's first word, programmed at the commit
  uint32_t crc_ = 0;
  bool touched_ = false;  // the slot was erased in this session
};

}  // namespace tjc::boot
